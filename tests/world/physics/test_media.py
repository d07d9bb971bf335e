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


def _gif_frames(path):
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        frames = [(np.asarray(f.convert("RGB")), f.info.get("duration")) for f in ImageSequence.Iterator(im)]
    return np.array([f for f, _ in frames]), [d for _, d in frames]


def _shaded_clip(n=8, h=48, w=64, seed=0):
    """A smooth shading with far more than 256 colours, still, and a square crossing it."""
    yy, xx = np.mgrid[0:h, 0:w]
    base = np.stack([40 + 3 * xx, 60 + 2 * yy + xx, 200 - 2 * yy], axis=-1)
    base = np.clip(base + np.random.default_rng(seed).integers(0, 3, base.shape), 0, 255).astype(np.uint8)
    frames = np.repeat(base[None], n, axis=0)
    for t in range(n):
        if t not in (3, 4):  # frames 3 and 4: nothing moves (the square waits)
            frames[t, 10:18, 4 + 6 * t:12 + 6 * t] = (255, 240, 30)
        else:
            frames[t, 10:18, 4 + 6 * 2:12 + 6 * 2] = (255, 240, 30)
    return frames


def test_gif_frames_keep_even_durations_even_when_identical(tmp_path):
    clip = _shaded_clip()
    assert (clip[3] == clip[2]).all() and (clip[4] == clip[3]).all()
    frames, durations = _gif_frames(write_animation(clip, tmp_path / "a.gif", frame_dt=0.04))
    assert len(frames) == len(clip)  # identical frames are not merged into one longer frame
    assert durations == [40] * len(clip)


def test_gif_durations_follow_the_simulated_time():
    from langboot.world.physics.media import gif_durations

    assert gif_durations(4, 0.04) == [40, 40, 40, 40]
    d = gif_durations(20, 0.035)  # not a whole number of hundredths: the clip's clock stays right
    assert sum(d) == 700 and set(d) == {30, 40}
    with pytest.raises(ValueError, match="frame_dt of gif_bytes must be at least 0.02 s"):
        write_animation(_shaded_clip(), "x.gif", frame_dt=0.01)


def test_gif_pixels_that_do_not_change_keep_their_colour(tmp_path):
    """One palette for the clip: the still shading is quantized the same in every frame
    (a palette per frame re-quantizes it differently as the square moves: flicker)."""
    clip = _shaded_clip()
    frames, _ = _gif_frames(write_animation(clip, tmp_path / "a.gif", frame_dt=0.04))
    for t in range(len(clip) - 1):
        still = (clip[t + 1] == clip[t]).all(axis=-1)
        assert (frames[t + 1][still] == frames[t][still]).all(), t
    assert np.abs(frames.astype(int) - clip).mean() < 6  # and the palette fits the clip


def test_a_real_clip_is_stable_where_nothing_moves(tmp_path, camera_world):
    from langboot.world.physics.objects import PhysicalObject
    from langboot.world.physics.world import Placement

    ep = camera_world.run("touch", [Placement(PhysicalObject("blue", "box", "big"))],
                          rng=np.random.default_rng(0), video=True)
    raw = ep.video.astype(int)
    frames, durations = _gif_frames(write_animation(ep.video, tmp_path / "t.gif", frame_dt=ep.video_dt))
    assert len(frames) == len(raw) and set(durations) == {round(1000 * ep.video_dt)} == {40}
    changed_raw = (np.abs(np.diff(raw, axis=0)).max(axis=-1) > 0).reshape(len(raw) - 1, -1).mean(axis=1)
    changed_gif = (np.abs(np.diff(frames.astype(int), axis=0)).max(axis=-1) > 0).reshape(len(raw) - 1, -1).mean(1)
    held = changed_raw < 0.001  # the hand rests on the box: hardly a pixel changes
    assert held.sum() >= 10
    assert changed_gif[held].max() < 0.001
    for t in range(len(raw) - 1):  # a pixel the camera saw unchanged keeps its colour in the GIF
        same = (raw[t + 1] == raw[t]).all(axis=-1)
        assert (frames[t + 1][same] == frames[t][same]).all(), t
