"""Vision descriptors on hand-made arrays (no simulator)."""

from __future__ import annotations

import colorsys

import numpy as np
import pytest

from langboot.perception.vision import (
    VisionError,
    contact_duration,
    describe,
    hue_histogram,
    metric_size,
    path_slope,
    shape_descriptors,
    size_descriptors,
    track,
)

pytest.importorskip("skimage")


def _disc(r=15, n=41):
    yy, xx = np.mgrid[:n, :n] - n // 2
    return xx**2 + yy**2 <= r**2


def _square(half=12, n=41, angle=0.0):
    yy, xx = np.mgrid[:n, :n] - n // 2
    u = xx * np.cos(angle) + yy * np.sin(angle)
    v = -xx * np.sin(angle) + yy * np.cos(angle)
    return (np.abs(u) <= half) & (np.abs(v) <= half)


def test_hue_histogram_puts_an_objects_hue_in_its_bin():
    img = np.zeros((20, 20, 3), dtype=np.uint8)
    img[:] = np.array(colorsys.hsv_to_rgb(100 / 360, 0.8, 0.8)) * 255
    mask = np.zeros((20, 20), bool)
    mask[5:15, 5:15] = True
    h = hue_histogram(img, mask)
    assert h.shape == (16,) and h.sum() == pytest.approx(1.0)
    assert h.argmax() == int(100 // 22.5) and h.max() == pytest.approx(1.0)


def test_shape_descriptors_tell_a_disc_from_a_square():
    disc, square = shape_descriptors(_disc()), shape_descriptors(_square(angle=0.3))
    convexity, eccentricity, compactness, roundness, squareness = range(5)
    assert disc[roundness] > square[roundness]
    assert square[squareness] > disc[squareness]
    assert disc[compactness] > square[compactness]
    assert disc[eccentricity] < 0.2 and square[eccentricity] < 0.2
    assert disc[convexity] > 0.9 and square[convexity] > 0.9


def test_size_descriptors_are_the_enclosing_rectangles_sides():
    mask = np.zeros((30, 40), bool)
    mask[5:15, 3:28] = True
    assert size_descriptors(mask) == pytest.approx((25.0, 10.0))
    # rotation does not change them (within a pixel)
    assert size_descriptors(_square(half=10, angle=0.5)) == pytest.approx((21.0, 21.0), abs=1.0)


def test_metric_size_does_not_depend_on_the_distance():
    # the same 8 cm disc seen at 0.8 m and at 1.6 m: half the pixels across, the same metres
    f = 400.0
    near, far = _disc(r=20, n=61), _disc(r=10, n=61)  # 41 and 21 pixels across
    m_near = metric_size(near, np.full(near.shape, 0.8), f)
    m_far = metric_size(far, np.full(far.shape, 1.6), f)
    assert size_descriptors(near)[0] > 1.9 * size_descriptors(far)[0]
    assert m_near == pytest.approx(m_far, rel=0.1)
    # long side = pixels x depth / f; the disc of the same area is the disc itself
    assert m_near[0] == pytest.approx(size_descriptors(near)[0] * 0.8 / f)
    assert m_near[1] == pytest.approx(2 * np.sqrt(near.sum() / np.pi) * 0.8 / f)
    # a disc's two measures agree; an elongated silhouette's area-equivalent diameter is shorter
    bar = np.zeros((41, 41), bool)
    bar[15:25, 5:35] = True
    b = metric_size(bar, np.full(bar.shape, 1.0), f)
    assert m_near[1] == pytest.approx(m_near[0], rel=0.05) and b[1] < 0.7 * b[0]
    with pytest.raises(VisionError, match="does not match"):
        metric_size(near, np.ones((3, 3)), f)
    with pytest.raises(VisionError, match="focal length"):
        metric_size(near, np.ones(near.shape), 0.0)
    with pytest.raises(VisionError, match="no valid depth"):
        metric_size(near, np.full(near.shape, np.nan), f)


def test_tracking_and_slopes():
    masks = np.zeros((6, 20, 30), bool)
    for t in range(6):
        masks[t, 8:12, 2 + 3 * t:6 + 3 * t] = True
    masks[5, 0, 29] = True  # a speck of segmentation noise: the largest region is tracked
    p = track(masks)
    assert p[:, 0] == pytest.approx(3.5 + 3 * np.arange(6))
    assert path_slope(p) == pytest.approx(3.0)
    gone = p.copy()
    gone[2] = np.nan  # out of view in one frame: left out
    assert path_slope(gone) == pytest.approx(3.0)
    assert path_slope(np.zeros((5, 2))) == 0.0


def test_contact_duration_counts_readings_over_threshold():
    touch = np.array([[0, 0], [0.2, 0], [0, 0.3], [0.01, 0.01], [1, 1]])
    assert contact_duration(touch, 0.01) == pytest.approx(0.03)


def test_empty_mask_is_a_clear_error():
    with pytest.raises(VisionError, match="not in view"):
        shape_descriptors(np.zeros((5, 5), bool))
    with pytest.raises(VisionError, match="does not match"):
        describe(np.zeros((5, 5, 3), np.uint8), np.ones((5, 5), bool), np.ones((3, 4, 4), bool), np.zeros((2, 2)),
                 np.zeros((3, 2)), 0.01)


def test_largest_component_is_scipys_largest_label():
    # The numpy labelling keeps act free of scipy.ndimage; it must find SciPy's region,
    # ties included (SciPy's labels follow row-major order).
    from scipy import ndimage

    from langboot.perception.vision import largest_component

    rng = np.random.default_rng(0)
    for _ in range(300):
        h, w = rng.integers(1, 40, 2)
        m = rng.random((h, w)) < rng.random()
        rows, cols = largest_component(m)
        lab, n = ndimage.label(m)
        if n == 0:
            assert len(rows) == 0
            continue
        want = np.nonzero(lab == 1 + int(np.bincount(lab.ravel())[1:].argmax()))
        np.testing.assert_array_equal(rows, want[0])
        np.testing.assert_array_equal(cols, want[1])
    # two regions of one pixel each: the first in row-major order
    assert [a.tolist() for a in largest_component(np.eye(2, dtype=bool))] == [[0], [0]]
