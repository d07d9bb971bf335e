"""A Gaussian blur in numpy, the same numbers as ``scipy.ndimage.gaussian_filter``.

The physics world blurs every segmentation mask it renders (the camera's frayed object
outlines). ``scipy.ndimage`` takes about 0.3 s to import (it loads ``scipy.special`` and
``scipy.linalg``), more than the rest of a ``langboot act`` run's vision; this blur is the
one it needs, computed as scipy computes it (the kernel ``exp(-x^2 / 2 sigma^2)`` cut at
4 sigma and normalised; each axis in turn; the edges mirrored, scipy's ``"reflect"``; each
output the centre weight times the centre plus, from the outermost pair inwards, each
pair's sum times its weight, as scipy's symmetric correlation adds them), so its output
is scipy's bit for bit (``tests/world/physics/test_filters.py`` compares them).
"""

from __future__ import annotations

import numpy as np


def gaussian_kernel(sigma: float, truncate: float = 4.0) -> np.ndarray:
    """The normalised 1-D kernel, of radius ``int(truncate * sigma + 0.5)``."""
    radius = int(truncate * float(sigma) + 0.5)
    x = np.arange(-radius, radius + 1)
    phi = np.exp(-0.5 / (sigma * sigma) * x ** 2)
    return phi / phi.sum()


def _blur_axis(a: np.ndarray, w: np.ndarray, axis: int) -> np.ndarray:
    r = len(w) // 2
    if r == 0:
        return a * w[0]
    pad = [(0, 0)] * a.ndim
    pad[axis] = (r, r)
    p = np.pad(a, pad, mode="symmetric")  # scipy's "reflect": d c b a | a b c d | d c b a
    n = a.shape[axis]

    def part(offset: int) -> np.ndarray:
        return np.take(p, np.arange(r + offset, r + offset + n), axis=axis)

    out = a * w[r]
    for j in range(r, 0, -1):  # the outermost pair first, as scipy adds them
        out = out + (part(-j) + part(j)) * w[r - j]
    return out


def gaussian_filter(a: np.ndarray, sigma: float, truncate: float = 4.0) -> np.ndarray:
    """``scipy.ndimage.gaussian_filter(a, sigma, truncate=truncate)`` of a float array (the
    same sigma on every axis, mode "reflect")."""
    a = np.asarray(a, dtype=np.float64)
    if sigma <= 1e-15:
        return a.copy()
    w = gaussian_kernel(sigma, truncate)
    for axis in range(a.ndim):
        a = _blur_axis(a, w, axis)
    return a
