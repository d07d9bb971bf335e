"""The physics world's blur is scipy.ndimage.gaussian_filter's, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.world.physics._filters import gaussian_filter, gaussian_kernel


@pytest.mark.parametrize("sigma", [1.2, 0.3, 0.6, 2.5, 0.05])  # 1.2 and 0.3: the still's and the tracking frames'
def test_the_blur_is_scipys(sigma):
    from scipy import ndimage

    rng = np.random.default_rng(int(sigma * 100))
    for _ in range(40):
        h, w = rng.integers(12, 90, 2)
        a = (rng.random((h, w)) < rng.random()).astype(float)
        np.testing.assert_array_equal(gaussian_filter(a, sigma), ndimage.gaussian_filter(a, sigma))


def test_the_kernel_is_normalised_and_cut_at_four_sigma():
    k = gaussian_kernel(1.2)
    assert len(k) == 2 * int(4 * 1.2 + 0.5) + 1 and k.sum() == pytest.approx(1.0)
    assert np.array_equal(k, k[::-1]) and k.argmax() == len(k) // 2
    np.testing.assert_array_equal(gaussian_filter(np.ones((3, 3)), 0.0), np.ones((3, 3)))
