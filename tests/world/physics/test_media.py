"""Stills and animations written as real files (imageio: Pillow for GIF, ffmpeg for MP4)."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.world.physics.media import write_animation, write_still

iio = pytest.importorskip("imageio.v3")


@pytest.fixture
def frames():
    f = np.zeros((6, 48, 64, 3), dtype=np.uint8)
    for t in range(6):  # a white square moving right
        f[t, 20:28, 5 + 8 * t:13 + 8 * t] = 255
    return f


def test_gif_and_mp4_round_trip(tmp_path, frames):
    gif = write_animation(frames, tmp_path / "a.gif", frame_dt=0.04)
    back = iio.imread(gif, index=None)
    assert back.shape[0] == 6 and back.shape[1:3] == (48, 64)
    assert back[3, 24, 5 + 8 * 3 + 4, 0] > 200 and back[3, 24, 2, 0] < 50  # the square moved
    mp4 = write_animation(frames, tmp_path / "a.mp4", frame_dt=0.04)
    assert mp4.read_bytes()[4:8] == b"ftyp"
    assert iio.imread(mp4, index=None).shape[0] == 6


def test_still_and_bad_names(tmp_path, frames):
    png = write_still(frames[0], tmp_path / "s.png")
    np.testing.assert_array_equal(iio.imread(png), frames[0])
    with pytest.raises(ValueError, match="must end in .gif or .mp4"):
        write_animation(frames, tmp_path / "a.avi", frame_dt=0.04)
    with pytest.raises(ValueError, match="shape"):
        write_animation(frames[0], tmp_path / "a.gif", frame_dt=0.04)
