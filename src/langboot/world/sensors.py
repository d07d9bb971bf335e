"""Continuous sensory descriptors, as the paper's robot measured them (its section IV-A).

For each experiment the robot's vision gives, per object feature and effect, a
continuous descriptor that the perception stage clusters (X-means) into symbols:

=============  ===========================================================  ======
node           descriptor                                                   dims
=============  ===========================================================  ======
Color          hue histogram of the object's pixels, 16 bins over 0-360°     16
Shape          convexity, eccentricity, compactness, roundness, squareness  5
Size           the two axes of the object's bounding box (pixels)           2
ObjVel         slope of the linear regression of the object's displacement  1
               over time (pixels per frame)
ObjHandVel     slope of the regression of the object-hand distance          1
HandVel        slope of the regression of the hand's displacement           1
Contact        duration of the hand-object contact (seconds)                1
=============  ===========================================================  ======

The simulator knows each experiment's true category and draws the descriptor around
that category's nominal value with realistic noise: lighting shifts and background
pixels in the hue histogram, viewpoint changes of the shape descriptors and of the
box's aspect ratio, speed variability and pixel jitter along trajectories that are
then fitted by least squares, as the robot did.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from langboot.data.descriptors import COLUMNS, N_HUE_BINS, PERCEIVED_NODES, Descriptors
from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES

# Nominal values of each category (our own choices, in the descriptors' units).
HUE = {"yellow": 55.0, "green1": 95.0, "green2": 140.0, "blue": 225.0}  # degrees
SHAPE_NOMINAL = {
    "circle": (0.99, 0.15, 0.88, 0.92, 0.72),
    "box": (0.96, 0.35, 0.74, 0.70, 0.93),
}
MAJOR_AXIS = {"small": 28.0, "medium": 42.0, "big": 62.0}  # pixels
ASPECT = {"circle": 0.95, "box": 0.80}
SPEED = {  # pixels per frame
    "ObjVel": {"slow": 0.1, "medium": 1.6, "fast": 4.0},
    "ObjHandVel": {"slow": 0.2, "medium": 1.5, "fast": 3.8},
    "HandVel": {"slow": 0.8, "fast": 2.6},
}
CONTACT = {"short": (0.25, 0.10), "long": (1.6, 0.30)}  # seconds: mean, standard deviation


@dataclass(frozen=True)
class SensorModel:
    """How noisy the robot's vision is.

    Parameters
    ----------
    pixels : int
        Pixels of the segmented object that enter the hue histogram.
    lighting_sd : float
        Standard deviation (degrees) of the hue shift of one experiment's lighting.
    hue_sd : float
        Standard deviation (degrees) of the pixels' hue around the object's hue.
    background : tuple of float
        Range of the fraction of background pixels (uniform hue) in the segmentation.
    shape_sd : float
        Standard deviation of each shape descriptor.
    size_sd : float
        Relative (log-normal) standard deviation of the bounding-box axes.
    speed_sd : float
        Relative (log-normal) standard deviation of the speeds.
    jitter : float
        Pixel noise of the tracked positions.
    frames : int
        Frames of each tracked trajectory.
    """

    pixels: int = 400
    lighting_sd: float = 6.0
    hue_sd: float = 10.0
    background: tuple[float, float] = (0.05, 0.20)
    shape_sd: float = 0.035
    size_sd: float = 0.08
    speed_sd: float = 0.18
    jitter: float = 0.5
    frames: int = 15

    def __post_init__(self) -> None:
        for name in ("pixels", "frames"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 3:
                raise ValueError(f"the parameter {name} of SensorModel must be an integer >= 3; got {value!r} instead")
        for name in ("lighting_sd", "hue_sd", "shape_sd", "size_sd", "speed_sd", "jitter"):
            value = getattr(self, name)
            if not value >= 0:
                raise ValueError(f"the parameter {name} of SensorModel must be >= 0; got {value!r} instead")
        lo, hi = self.background
        if not 0 <= lo <= hi < 1:
            raise ValueError(
                f"the parameter background of SensorModel must be a range within [0, 1); "
                f"got {self.background!r} instead"
            )

    # -- measurements ----------------------------------------------------------------
    def measure(self, records: Sequence[Mapping[str, str]], rng: np.random.Generator) -> Descriptors:
        """Draw the descriptors of experiments whose true values are ``records``."""
        n = len(records)
        feats = {node: np.zeros((n, len(COLUMNS[node]))) for node in PERCEIVED_NODES}
        edges = np.linspace(0.0, 360.0, N_HUE_BINS + 1)
        t = np.arange(self.frames, dtype=float)
        for i, rec in enumerate(records):
            # Colour: hue histogram of the segmented pixels (object pixels + background).
            frac_bg = rng.uniform(*self.background)
            n_bg = int(round(frac_bg * self.pixels))
            hue0 = HUE[rec["Color"]] + rng.normal(0.0, self.lighting_sd)
            hues = np.concatenate([
                rng.normal(hue0, self.hue_sd, self.pixels - n_bg), rng.uniform(0.0, 360.0, n_bg)
            ]) % 360.0
            hist, _ = np.histogram(hues, bins=edges)
            feats["Color"][i] = hist / hist.sum()
            # Shape: region descriptors, changed by the viewpoint.
            feats["Shape"][i] = np.clip(
                np.asarray(SHAPE_NOMINAL[rec["Shape"]]) + rng.normal(0.0, self.shape_sd, 5), 0.0, 1.0
            )
            # Size: bounding-box axes; a box seen from different angles changes aspect.
            major = MAJOR_AXIS[rec["Size"]] * math.exp(rng.normal(0.0, self.size_sd))
            aspect = np.clip(ASPECT[rec["Shape"]] + rng.normal(0.0, 0.05), 0.3, 1.0)
            feats["Size"][i] = (major, major * aspect)
            # Velocities: a trajectory with that mean speed, tracked with pixel jitter,
            # then fitted by a straight line; the descriptor is the fitted slope.
            for node in ("ObjVel", "ObjHandVel", "HandVel"):
                speed = SPEED[node][rec[node]] * math.exp(rng.normal(0.0, self.speed_sd))
                track = speed * t + rng.normal(0.0, self.jitter, self.frames)
                feats[node][i, 0] = np.polyfit(t, track, 1)[0]
            mean, sd = CONTACT[rec["Contact"]]
            feats["Contact"][i, 0] = max(0.0, rng.normal(mean, sd))
        return Descriptors(feats)  # Descriptors keeps read-only copies

    # -- nominal values ---------------------------------------------------------------
    def prototypes(self, node: str) -> np.ndarray:
        """Expected descriptor of each value of ``node`` (noise-free), shape (n_values, d).

        Used only to *name* discovered clusters with the schema's value names, the step
        the paper's authors did by hand (their Table I); cluster discovery never sees it.
        """
        values = PAPER_AFFORDANCE_VALUES[node]
        if node == "Color":
            return np.array([self._expected_histogram(HUE[v]) for v in values])
        if node == "Shape":
            return np.array([SHAPE_NOMINAL[v] for v in values])
        if node == "Size":
            aspect = float(np.mean(list(ASPECT.values())))
            return np.array([(MAJOR_AXIS[v], MAJOR_AXIS[v] * aspect) for v in values])
        if node in SPEED:
            return np.array([[SPEED[node][v]] for v in values])
        if node == "Contact":
            return np.array([[CONTACT[v][0]] for v in values])
        raise ValueError(f"the parameter node must be one of {', '.join(PERCEIVED_NODES)}; got {node!r} instead")

    def prototype_table(self) -> dict[str, np.ndarray]:
        """:meth:`prototypes` of every perceived node (the ``prototypes`` of :func:`langboot.perception.perceive`)."""
        return {node: self.prototypes(node) for node in PERCEIVED_NODES}

    def _expected_histogram(self, hue: float) -> np.ndarray:
        sd = math.hypot(self.lighting_sd, self.hue_sd)
        edges = np.linspace(0.0, 360.0, N_HUE_BINS + 1)
        cdf = np.vectorize(lambda x: 0.5 * (1 + math.erf(x / (sd * math.sqrt(2)))))
        mass = np.zeros(N_HUE_BINS)
        for wrap in (-360.0, 0.0, 360.0):
            c = cdf(edges + wrap - hue)
            mass += np.diff(c)
        bg = float(np.mean(self.background))
        return (1 - bg) * mass / mass.sum() + bg / N_HUE_BINS
