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
from pathlib import Path
from types import MappingProxyType

import numpy as np

from langboot._io import atomic_write
from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES
from langboot.errors import DataFormatError

#: The perceived nodes, in schema order (Action is a motor command, not perceived).
PERCEIVED_NODES: tuple[str, ...] = ("Color", "Shape", "Size", "ObjVel", "ObjHandVel", "HandVel", "Contact")

N_HUE_BINS = 16
SHAPE_DESCRIPTORS: tuple[str, ...] = ("convexity", "eccentricity", "compactness", "roundness", "squareness")

COLUMNS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "Color": tuple(f"hue{i:02d}" for i in range(N_HUE_BINS)),
    "Shape": SHAPE_DESCRIPTORS,
    "Size": ("major_axis", "minor_axis"),
    "ObjVel": ("object_slope",),
    "ObjHandVel": ("object_hand_slope",),
    "HandVel": ("hand_slope",),
    "Contact": ("contact_duration",),
})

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
        return Descriptors({k: _readonly(v) for k, v in feats.items()})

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


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Descriptors:
    """Continuous descriptors of experiments, one matrix per perceived node.

    Parameters
    ----------
    features : mapping of node -> ndarray of shape (n_experiments, n_columns)
        For the columns of each node see :data:`COLUMNS`.
    """

    features: Mapping[str, np.ndarray]

    def __post_init__(self) -> None:
        feats = {}
        n = None
        for node in PERCEIVED_NODES:
            if node not in self.features:
                raise ValueError(f"descriptors of node {node!r} are missing")
            a = _readonly(self.features[node])
            if a.ndim != 2 or a.shape[1] != len(COLUMNS[node]):
                raise ValueError(
                    f"descriptors of node {node!r} must have shape (n, {len(COLUMNS[node])}); got {a.shape}"
                )
            if n is not None and a.shape[0] != n:
                raise ValueError(f"descriptors of node {node!r} have {a.shape[0]} rows, others {n}")
            n = a.shape[0]
            feats[node] = a
        object.__setattr__(self, "features", MappingProxyType(feats))

    def __len__(self) -> int:
        return self.features[PERCEIVED_NODES[0]].shape[0]

    def __getitem__(self, node: str) -> np.ndarray:
        return self.features[node]

    @property
    def header(self) -> tuple[str, ...]:
        return tuple(f"{node}.{c}" for node in PERCEIVED_NODES for c in COLUMNS[node])

    def matrix(self) -> np.ndarray:
        """All descriptors side by side, shape (n_experiments, 27), columns :attr:`header`."""
        return np.hstack([self.features[node] for node in PERCEIVED_NODES])


def write_descriptors(descriptors: Descriptors, ids: Sequence[str], path: str | Path) -> None:
    """Write descriptors as a tab-separated table: ``Exp`` then one column per descriptor."""
    if len(ids) != len(descriptors):
        raise ValueError(f"got {len(ids)} ids for {len(descriptors)} experiments")
    m = descriptors.matrix()
    with atomic_write(path) as fh:
        fh.write("\t".join(("Exp",) + descriptors.header) + "\n")
        for eid, row in zip(ids, m, strict=True):
            fh.write("\t".join([eid] + [f"{x:.6g}" for x in row]) + "\n")


def read_descriptors(path: str | Path) -> tuple[tuple[str, ...], Descriptors]:
    """Read a table written by :func:`write_descriptors`; returns (ids, descriptors)."""
    from langboot import limits
    from langboot._io import read_input_text

    path = Path(path)
    lines = read_input_text(path, what="descriptors file").splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise DataFormatError("file is empty", path=path)
    expected = ("Exp",) + tuple(f"{n}.{c}" for n in PERCEIVED_NODES for c in COLUMNS[n])
    header = tuple(lines[0].split("\t"))
    if header != expected:
        raise DataFormatError(f"header must be {' '.join(expected[:3])} ...; got {' '.join(header[:3])} ...",
                              path=path, line=1)
    limits.check("max_table_size", (len(lines) - 1) * len(expected), "cells of the table (rows x columns)", path=path)
    ids, rows = [], []
    for n, line in enumerate(lines[1:], start=2):
        f = line.split("\t")
        if len(f) != len(expected):
            raise DataFormatError(f"{len(f)} columns, expected {len(expected)}", path=path, line=n)
        row = []
        for j, x in enumerate(f[1:], start=2):
            try:
                v = float(x)
            except ValueError:
                shown = repr(x) if len(x) <= 40 else repr(x[:40]) + f"... ({len(x)} characters)"
                raise DataFormatError(f"not a number: {shown}", path=path, line=n, column=j) from None
            if not np.isfinite(v):
                raise DataFormatError(f"not a finite number: {x!r}", path=path, line=n, column=j)
            row.append(v)
        rows.append(row)
        ids.append(f[0])
    m = np.asarray(rows, dtype=float).reshape(len(rows), len(expected) - 1)
    feats, j = {}, 0
    for node in PERCEIVED_NODES:
        d = len(COLUMNS[node])
        feats[node] = m[:, j:j + d]
        j += d
    return tuple(ids), Descriptors(feats)
