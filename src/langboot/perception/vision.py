"""The robot's vision: descriptors from camera images, masks, tracks and touch readings.

Works on arrays only (any camera, any simulator): an RGB image with the object's
segmentation mask gives its colour, shape and size; masks over frames give its
trajectory; the hand's trajectory comes from the robot's own state and the contact
duration from the fingers' touch sensors. The descriptors are those the paper's robot
used (its section IV-A), in the layout of :data:`COLUMNS`, ready for X-means:

=============  ==============================================================  =====
node           descriptor                                                      dims
=============  ==============================================================  =====
Color          histogram of the hue of the object's pixels, 16 bins, 0-360 deg   16
Shape          convexity (area / convex hull area), eccentricity (of the         5
               ellipse with the same second moments), compactness (4 pi A /
               P^2), roundness (4 A / (pi major axis^2)), squareness (A / area
               of the smallest enclosing rectangle)
Size           with a depth image: the object's extent in metres at its          2
               distance, from the depth camera and the focal length (the long
               side of the smallest enclosing rectangle, scaled by the median
               depth of the object's pixels, and the diameter of the disc with
               the metric area of its silhouette, each pixel counting
               (depth / focal length)^2 m^2); without one, the sides of the
               smallest enclosing rectangle in pixels (long first)
ObjVel         slope of the least-squares line of the path length the object     1
               travelled, over frames (pixels per frame)
ObjHandVel     the same for the object's position relative to the hand's         1
HandVel        the same for the hand's position                                  1
Contact        seconds the touch sensors felt more than a threshold              1
=============  ==============================================================  =====

Region measurements are scikit-image's (``skimage.measure.regionprops``).

Why metric size: in pixels, an object's size depends on how far it is from the camera
(a ball at the back of the table looks smaller than the same ball at the front) and on
its pose and shape (a cube seen from above shows its top and front faces: a silhouette
longer than it is wide, whose short side is much shorter than a ball's of the same
size class). The long side and the area-equivalent diameter in metres depend on neither
much: they measure the object, not its picture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from langboot.data.descriptors import COLUMNS, EMBODIED_COLUMNS, N_HUE_BINS, SHAPE_DESCRIPTORS
from langboot.errors import LangbootError

__all__ = ["COLUMNS", "EMBODIED_COLUMNS", "LIFTED", "N_HUE_BINS", "SHAPE_DESCRIPTORS", "Camera", "VisionError",
           "contact_duration", "describe", "height_gain", "hue_histogram", "load_duration", "metric_size",
           "net_displacement", "object_positions", "path_slope", "shape_descriptors", "size_descriptors", "track"]

#: Height (metres) above where it rested at which an object is off the table: far above
#: the depth camera's noise on an object's median (under a millimetre) and far below any
#: lift (the world calls a grasp a lift from 5 cm). A physical choice, not fitted to data.
LIFTED = 0.01

class VisionError(LangbootError, ValueError):
    """The image holds nothing to measure (an empty mask, mismatched shapes)."""


def _check_mask(mask: np.ndarray, what: str = "mask") -> np.ndarray:
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise VisionError(f"the {what} must be a 2-D boolean array; got shape {mask.shape}")
    if not mask.any():
        raise VisionError(f"the {what} holds no pixel of the object: it is not in view")
    return mask


def hue_histogram(image: np.ndarray, mask: np.ndarray, bins: int = N_HUE_BINS) -> np.ndarray:
    """Normalised histogram of the hue (degrees) of the masked pixels, shape (bins,).

    Parameters
    ----------
    image : ndarray of shape (h, w, 3)
        RGB, uint8 or floats in [0, 1].
    mask : ndarray of shape (h, w), bool
    """
    from skimage.color import rgb2hsv

    image = np.asarray(image)
    mask = _check_mask(mask)
    if image.shape[:2] != mask.shape or image.ndim != 3 or image.shape[2] < 3:
        raise VisionError(f"image of shape {image.shape} does not match mask of shape {mask.shape}")
    rgb = image[..., :3].astype(float)
    if image.dtype == np.uint8:
        rgb /= 255.0
    hue = rgb2hsv(rgb[mask][None])[0, :, 0] * 360.0  # only the object's pixels
    hist, _ = np.histogram(hue, bins=bins, range=(0.0, 360.0))
    return hist / hist.sum()


def _largest_region(mask: np.ndarray):
    from skimage.measure import label, regionprops

    regions = regionprops(label(mask, connectivity=2))
    return max(regions, key=lambda r: r.area)


def min_area_rectangle(points: np.ndarray, steps: int = 90) -> tuple[float, float]:
    """Sides (long, short) of the smallest rectangle enclosing ``points`` (n, 2).

    Rotations over a quarter turn in ``steps`` steps (pixel-level precision needs no
    more); pixels count as unit squares, hence the + 1.
    """
    pts = np.asarray(points, dtype=float)
    best = (np.inf, 0.0, 0.0)
    for a in np.linspace(0.0, np.pi / 2, steps, endpoint=False):
        c, s = np.cos(a), np.sin(a)
        u = pts @ np.array([c, s])
        v = pts @ np.array([-s, c])
        w, h = np.ptp(u) + 1.0, np.ptp(v) + 1.0
        if w * h < best[0]:
            best = (w * h, max(w, h), min(w, h))
    return best[1], best[2]


def shape_descriptors(mask: np.ndarray) -> np.ndarray:
    """Convexity, eccentricity, compactness, roundness, squareness of the largest region."""
    mask = _check_mask(mask)
    r = _largest_region(mask)
    area = float(r.area)
    perimeter = max(float(r.perimeter), 1.0)
    major = max(float(r.axis_major_length), 1.0)
    long_side, short_side = min_area_rectangle(r.coords)
    return np.array([
        area / float(r.area_convex),
        float(r.eccentricity),
        min(1.0, 4 * np.pi * area / perimeter**2),
        min(1.0, 4 * area / (np.pi * major**2)),
        min(1.0, area / (long_side * short_side)),
    ])


def size_descriptors(mask: np.ndarray) -> np.ndarray:
    """Sides of the smallest rectangle enclosing the largest region, long first (pixels)."""
    mask = _check_mask(mask)
    return np.array(min_area_rectangle(_largest_region(mask).coords))


def metric_size(mask: np.ndarray, depth: np.ndarray, focal_length: float) -> np.ndarray:
    """The object's extent in metres from its mask, a depth image and the camera's focal length.

    A pixel at depth z (metres along the optical axis) covers z / f metres of a plane
    facing the camera at that depth (pinhole camera, ``focal_length`` f in pixels).

    Parameters
    ----------
    mask : ndarray of shape (h, w), bool
    depth : ndarray of shape (h, w), float
        Metres along the optical axis (a depth camera's image, registered to the mask).
    focal_length : float
        Pixels.

    Returns
    -------
    ndarray of shape (2,)
        The long side of the smallest rectangle enclosing the largest region, scaled by
        the median depth of its pixels, and the diameter of the disc with the region's
        metric area (the sum of (z / f)^2 over its pixels), both in metres.
    """
    mask = _check_mask(mask)
    depth = np.asarray(depth, dtype=float)
    if depth.shape != mask.shape:
        raise VisionError(f"depth image of shape {depth.shape} does not match mask of shape {mask.shape}")
    if not focal_length > 0:
        raise VisionError(f"the focal length must be a positive number of pixels; got {focal_length!r}")
    r = _largest_region(mask)
    z = depth[r.coords[:, 0], r.coords[:, 1]]
    z = z[np.isfinite(z) & (z > 0)]
    if len(z) == 0:
        raise VisionError("the depth image has no valid depth on the object's pixels")
    scale = z / float(focal_length)
    long_side, _ = min_area_rectangle(r.coords)
    area = float(np.sum(scale**2)) * len(r.coords) / len(z)  # pixels without depth count at the mean
    return np.array([long_side * float(np.median(scale)), math.sqrt(4.0 * area / math.pi)])


def largest_component(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the largest 4-connected region of a 2-D mask (empty when the
    mask is); of equal regions, the one met first in row-major order.

    The same region as the largest label of ``scipy.ndimage.label(mask)`` (whose labels
    follow row-major order), in numpy: each pixel takes the smallest row-major index
    among its 4-neighbours' until nothing changes, so a region's label is the index of
    its first pixel (``tests/perception/test_vision.py`` compares it with SciPy's).

    Examples
    --------
    >>> rows, cols = largest_component(np.array([[1, 0, 1], [0, 0, 1], [1, 0, 1]], bool))
    >>> rows.tolist(), cols.tolist()
    ([0, 1, 2], [2, 2, 2])
    """
    m = np.asarray(mask, dtype=bool)
    if m.ndim != 2:
        raise VisionError(f"the mask must be a 2-D boolean array; got shape {m.shape}")
    if not m.any():
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    big = m.size
    lab = np.where(m, np.arange(big).reshape(m.shape), big)
    while True:
        p = np.pad(lab, 1, constant_values=big)
        new = np.minimum.reduce([lab, p[:-2, 1:-1], p[2:, 1:-1], p[1:-1, :-2], p[1:-1, 2:]])
        new = np.where(m, new, big)
        # jump: each pixel takes its label's label (paths shorten fast), never below a region's own minimum
        new = np.where(m, new.ravel()[np.minimum(new, big - 1)].reshape(m.shape), big)
        if np.array_equal(new, lab):
            break
        lab = new
    labels, counts = np.unique(lab[m], return_counts=True)
    rows, cols = np.nonzero(lab == labels[int(counts.argmax())])
    return rows, cols


def track(masks: np.ndarray) -> np.ndarray:
    """Centroid (column, row) of the object in each frame, shape (n_frames, 2); NaN where
    the object is out of view. Each frame's largest connected region is tracked, so
    specks of segmentation noise elsewhere do not move it."""
    masks = np.asarray(masks, dtype=bool)
    if masks.ndim != 3:
        raise VisionError(f"the masks must have shape (n_frames, h, w); got {masks.shape}")
    out = np.full((masks.shape[0], 2), np.nan)
    for i, m in enumerate(masks):
        rows, cols = largest_component(m)
        if len(rows) == 0:
            continue
        out[i] = (cols.mean(), rows.mean())
    return out


def path_slope(positions: np.ndarray) -> float:
    """Slope (per frame) of the least-squares line of the path length travelled so far.

    The paper's robot took the slope of a regression on the trajectory; on the path
    length it is the mean speed, and it stays meaningful for a hand that strikes and
    comes back. Frames with NaN (not seen) are left out; fewer than two seen frames give 0.
    """
    p = np.asarray(positions, dtype=float)
    seen = ~np.isnan(p).any(axis=1)
    if seen.sum() < 2:
        return 0.0
    t = np.flatnonzero(seen).astype(float)
    q = p[seen]
    path = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    return float(np.polyfit(t - t[0], path, 1)[0])


def contact_duration(touch: np.ndarray, dt: float, threshold: float = 0.05) -> float:
    """Seconds during which the touch sensors (n_ticks, n_sensors) felt more than ``threshold`` N."""
    t = np.asarray(touch, dtype=float)
    if t.ndim == 1:
        t = t[:, None]
    return float((t.sum(axis=1) > threshold).sum() * dt)


@dataclass(frozen=True)
class Camera:
    """A calibrated depth camera: where it is and its intrinsics (pinhole, square pixels,
    principal point at the image centre).

    Attributes
    ----------
    position : ndarray of shape (3,)
        The camera's centre in the world frame (metres).
    rotation : ndarray of shape (3, 3)
        Its columns are the camera's x (right), y (up) and z axes in the world frame; the
        camera looks along -z.
    focal_length : float
        Pixels, at the resolution of the images it is used with.
    """

    position: np.ndarray
    rotation: np.ndarray
    focal_length: float

    def __post_init__(self) -> None:
        pos = np.asarray(self.position, dtype=float).reshape(-1)
        rot = np.asarray(self.rotation, dtype=float)
        if pos.shape != (3,) or rot.shape != (3, 3):
            raise VisionError(f"a camera needs a position of shape (3,) and a rotation of shape (3, 3); got "
                              f"{pos.shape} and {rot.shape}")
        if not self.focal_length > 0:
            raise VisionError(f"the focal length must be a positive number of pixels; got {self.focal_length!r}")
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "rotation", rot)

    def back_project(self, shape: tuple[int, int], rows: np.ndarray, cols: np.ndarray,
                     depth: np.ndarray) -> np.ndarray:
        """World points, shape (n, 3), of the pixels (``rows``, ``cols``: indices) of an
        image of ``shape`` (h, w) at ``depth`` (metres along the optical axis); a pixel's
        centre is at its index + 0.5."""
        h, w = shape
        f = float(self.focal_length)
        z = np.asarray(depth, dtype=float)
        x = (np.asarray(cols, dtype=float) + 0.5 - w / 2) * z / f
        y = (h / 2 - (np.asarray(rows, dtype=float) + 0.5)) * z / f
        return self.position + np.column_stack([x, y, -z]) @ self.rotation.T


def object_positions(masks: np.ndarray, depths: np.ndarray, camera: Camera) -> np.ndarray:
    """The object's position in the world (x, y, z) in each frame, from its masks and the
    depth images; shape (n_frames, 3), NaN where it is out of view.

    Each frame's largest connected region of the mask is back-projected with its depth
    (a pinhole camera whose pose and focal length the robot knows), and the position is
    the per-coordinate median of those points: the visible surface moves as the object
    does, and the median ignores the few pixels of a frayed mask that fall on the table
    or the hand behind.
    """
    masks = np.asarray(masks, dtype=bool)
    depths = np.asarray(depths, dtype=float)
    if masks.ndim != 3:
        raise VisionError(f"the masks must have shape (n_frames, h, w); got {masks.shape}")
    if depths.shape != masks.shape:
        raise VisionError(f"depth images of shape {depths.shape} do not match masks of shape {masks.shape}")
    out = np.full((masks.shape[0], 3), np.nan)
    for i, (m, z) in enumerate(zip(masks, depths, strict=True)):
        rows, cols = largest_component(m)
        if len(rows) == 0:
            continue
        d = z[rows, cols]
        ok = np.isfinite(d) & (d > 0)
        if not ok.any():
            continue
        pts = camera.back_project(m.shape, rows[ok], cols[ok], d[ok])
        out[i] = np.median(pts, axis=0)
    return out


def _seen(positions: np.ndarray) -> np.ndarray:
    p = np.asarray(positions, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise VisionError(f"positions must have shape (n_frames, 3); got {p.shape}")
    return p[~np.isnan(p).any(axis=1)]


def _smoothed(values: np.ndarray) -> np.ndarray:
    """Running median over 3 frames (ends kept): one bad frame does not make a peak."""
    v = np.asarray(values, dtype=float)
    if len(v) < 3:
        return v
    mid = np.median(np.stack([v[:-2], v[1:-1], v[2:]]), axis=0)
    return np.concatenate([v[:1], mid, v[-1:]])


def net_displacement(positions: np.ndarray) -> float:
    """Metres the object moved over the table: the horizontal distance between where it
    was first and last seen (from :func:`object_positions`); 0 when it was seen in fewer
    than two frames. Each end is the median of its first (last) three seen frames."""
    q = _seen(positions)
    if len(q) < 2:
        return 0.0
    k = min(3, len(q) // 2) or 1
    return float(np.linalg.norm(np.median(q[-k:, :2], axis=0) - np.median(q[:k, :2], axis=0)))


def height_gain(positions: np.ndarray) -> np.ndarray:
    """The object's height above where it was first seen, per frame (metres; NaN where
    not seen), smoothed by a running median over 3 seen frames."""
    p = np.asarray(positions, dtype=float)
    _seen(p)
    seen = ~np.isnan(p).any(axis=1)
    out = np.full(len(p), np.nan)
    if not seen.any():
        return out
    z = p[seen, 2]
    start = float(np.median(z[:3]))
    out[seen] = _smoothed(z - start)
    return out


def load_duration(touch: np.ndarray, dt: float, heights: np.ndarray, frame_every: int,
                  threshold: float = 0.05, lifted: float = LIFTED) -> float:
    """Seconds the touch sensors felt the object while it was off the table: the hand
    bore its weight.

    Parameters
    ----------
    touch : ndarray of shape (n_ticks, n_sensors)
        Touch sensor readings (N), every ``dt`` seconds.
    dt : float
    heights : ndarray of shape (n_frames,)
        The object's height above where it rested (:func:`height_gain`), one frame every
        ``frame_every`` touch readings (frame ``i`` at reading ``i * frame_every``); NaN
        where not seen. Between frames the height is interpolated; an object never seen
        was never seen lifted.
    frame_every : int
    threshold : float
        Newtons, as :func:`contact_duration`.
    lifted : float
        Metres above its rest at which an object is off the table (:data:`LIFTED`).
    """
    t = np.asarray(touch, dtype=float)
    if t.ndim == 1:
        t = t[:, None]
    h = np.asarray(heights, dtype=float)
    if isinstance(frame_every, bool) or not isinstance(frame_every, int | np.integer) or frame_every < 1:
        raise VisionError(f"frame_every must be a positive integer; got {frame_every!r}")
    seen = ~np.isnan(h)
    if not seen.any() or len(t) == 0:
        return 0.0
    ticks = np.arange(len(t), dtype=float)
    at = np.interp(ticks, np.flatnonzero(seen).astype(float) * frame_every, h[seen])
    return float(((t.sum(axis=1) > threshold) & (at > lifted)).sum() * dt)


def describe(
    image: np.ndarray,
    mask: np.ndarray,
    masks: np.ndarray,
    hand_pixels: np.ndarray,
    touch: np.ndarray,
    touch_dt: float,
    *,
    depth: np.ndarray | None = None,
    focal_length: float | None = None,
    track_depth: np.ndarray | None = None,
    camera: Camera | None = None,
    frame_every: int | None = None,
    effects_only: bool = False,
) -> dict[str, np.ndarray]:
    """Every descriptor of one experiment (see the module docstring).

    Parameters
    ----------
    image : ndarray of shape (H, W, 3)
        The still picture before the action.
    mask : ndarray of shape (H, W), bool
        The object's pixels in it.
    masks : ndarray of shape (n_frames, h, w), bool
        The object's mask in each tracking frame.
    hand_pixels : ndarray of shape (n_frames, 2)
        The hand's position in the tracking frames (from the robot's state).
    touch : ndarray of shape (n_ticks, n_sensors)
        Touch sensor readings (N).
    touch_dt : float
        Seconds between touch readings.
    depth : ndarray of shape (H, W), optional
        The depth image taken with the still (metres); with ``focal_length`` the size
        is measured in metres (:func:`metric_size`), otherwise in pixels.
    focal_length : float, optional
        The camera's focal length in pixels at the still's resolution.
    track_depth : ndarray of shape (n_frames, h, w), optional
        The depth image with each tracking frame (metres). With ``camera`` and
        ``frame_every`` the effect descriptors are the embodied robot's
        (:data:`EMBODIED_COLUMNS`): the object's net displacement and height gain join its
        speed, the seconds of load-bearing contact join the seconds of contact.
    camera : Camera, optional
        The depth camera's pose and focal length at the tracking frames' resolution.
    frame_every : int, optional
        Touch readings per tracking frame (frame ``i`` was taken with reading
        ``i * frame_every``).
    effects_only : bool
        Only the effect nodes' descriptors (what perceiving an effect needs; the object's
        colour, shape and size descriptors, which need scikit-image, are left out). The
        still's mask is still checked: an object not in view raises as before.

    Returns
    -------
    dict of node -> ndarray of shape (len(COLUMNS[node]),)
        Or of shape (len(EMBODIED_COLUMNS[node]),) with ``track_depth``.
    """
    obj = track(masks)
    hand = np.asarray(hand_pixels, dtype=float)
    if hand.shape != obj.shape:
        raise VisionError(f"hand track of shape {hand.shape} does not match object track of shape {obj.shape}")
    given = [x is not None for x in (track_depth, camera, frame_every)]
    if any(given) and not all(given):
        raise VisionError("the embodied descriptors need track_depth, camera and frame_every together; got only "
                          + ", ".join(n for n, g in zip(("track_depth", "camera", "frame_every"), given,
                                                        strict=True) if g))
    if effects_only:
        _check_mask(mask)
        out = {}
    else:
        out = {
            "Color": hue_histogram(image, mask),
            "Shape": shape_descriptors(mask),
            "Size": size_descriptors(mask) if depth is None or focal_length is None
            else metric_size(mask, depth, focal_length),
        }
    out |= {
        "ObjVel": np.array([path_slope(obj)]),
        "ObjHandVel": np.array([path_slope(obj - hand)]),
        "HandVel": np.array([path_slope(hand)]),
        "Contact": np.array([contact_duration(touch, touch_dt)]),
    }
    if track_depth is not None and camera is not None and frame_every is not None:
        pos = object_positions(masks, track_depth, camera)
        heights = height_gain(pos)
        gain = float(np.nanmax(heights)) if (~np.isnan(heights)).any() else 0.0
        out["ObjVel"] = np.array([out["ObjVel"][0], net_displacement(pos), max(0.0, gain)])
        out["Contact"] = np.array([out["Contact"][0], load_duration(touch, touch_dt, heights, frame_every)])
    return out
