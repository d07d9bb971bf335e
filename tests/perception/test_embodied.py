"""The embodied robot's effect descriptors on hand-made arrays: a depth camera looking
straight down at a square object that is lifted, slid or left where it was."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.data.descriptors import COLUMNS, EMBODIED_COLUMNS, Descriptors, read_descriptors, write_descriptors
from langboot.perception.vision import (
    LIFTED,
    Camera,
    VisionError,
    describe,
    height_gain,
    load_duration,
    net_displacement,
    object_positions,
)

pytest.importorskip("skimage")

H, W, F = 60, 80, 100.0  # tracking frames and focal length (pixels)
CAMERA_HEIGHT = 1.0  # metres above the table
#: Looking straight down: camera x = world x, camera y = world y, it looks along -z.
DOWN = Camera(np.array([0.0, 0.0, CAMERA_HEIGHT]), np.eye(3), F)


def _frames(heights, shifts, top=0.05, half=6, rng=None):
    """Masks and depth images of a square object's top face (``top`` m above the table
    when resting) ``heights[i]`` m higher and ``shifts[i]`` pixels to the right in frame i;
    the table elsewhere. Optional depth noise (2 mm) and a frayed mask edge."""
    n = len(heights)
    masks = np.zeros((n, H, W), bool)
    depth = np.full((n, H, W), CAMERA_HEIGHT)
    for i, (h, s) in enumerate(zip(heights, shifts, strict=True)):
        r0, c0 = H // 2 - half, W // 2 - half + int(s)
        masks[i, r0:r0 + 2 * half, c0:c0 + 2 * half] = True
        depth[i][masks[i]] = CAMERA_HEIGHT - top - h
        if rng is not None:
            edge = rng.random((H, W)) < 0.3
            masks[i, r0 - 1, c0:c0 + 2 * half] = edge[r0 - 1, c0:c0 + 2 * half]  # background pixels in the mask
    if rng is not None:
        depth += rng.normal(0.0, 0.002, depth.shape)
    return masks, depth


def test_back_projection_inverts_the_pinhole_camera():
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.2, 0.2, 20), rng.uniform(-0.2, 0.2, 20), rng.uniform(0.0, 0.3, 20)])
    pc = (pts - DOWN.position) @ DOWN.rotation
    depth = -pc[:, 2]
    cols = W / 2 + F * pc[:, 0] / depth - 0.5
    rows = H / 2 - F * pc[:, 1] / depth - 0.5
    np.testing.assert_allclose(DOWN.back_project((H, W), rows, cols, depth), pts, atol=1e-12)


def test_a_lifted_object_gains_height_a_resting_one_does_not():
    rng = np.random.default_rng(1)
    lift = np.r_[np.zeros(5), np.linspace(0.0, 0.10, 6), np.full(5, 0.10)]
    up = object_positions(*_frames(lift, np.zeros(16), rng=rng), DOWN)
    rest = object_positions(*_frames(np.zeros(16), np.zeros(16), rng=rng), DOWN)
    assert np.nanmax(height_gain(up)) == pytest.approx(0.10, abs=0.003)
    assert np.nanmax(height_gain(rest)) < 0.002
    # the top face's height above the table, seen from a metre away
    assert np.nanmedian(rest[:, 2]) == pytest.approx(0.05, abs=0.002)
    assert net_displacement(up) <= (CAMERA_HEIGHT - 0.15) / F  # lifted straight up: under a pixel over the table


def test_displacement_over_the_table_from_the_masks_and_depth():
    rng = np.random.default_rng(2)
    shifts = np.r_[np.zeros(5), np.arange(1, 7) * 2, np.full(5, 12)]  # 12 pixels to the right
    masks, depth = _frames(np.zeros(16), shifts, rng=rng)
    pos = object_positions(masks, depth, DOWN)
    pixel = (CAMERA_HEIGHT - 0.05) / F  # a pixel at depth z covers z / f metres
    # within a pixel: the frayed edge moves the median by up to half a pixel at each end
    assert net_displacement(pos) == pytest.approx(12 * pixel, abs=pixel)
    still = object_positions(*_frames(np.zeros(16), np.zeros(16), rng=rng), DOWN)
    assert net_displacement(still) <= pixel  # the median's resolution: a pixel
    assert np.nanmax(height_gain(pos)) < 0.002  # slid, not lifted


def test_frames_without_the_object_are_not_seen():
    masks, depth = _frames(np.zeros(4), np.zeros(4))
    masks[1] = False
    pos = object_positions(masks, depth, DOWN)
    assert np.isnan(pos[1]).all() and not np.isnan(pos[[0, 2, 3]]).any()
    assert np.isnan(height_gain(pos)[1])
    assert net_displacement(np.full((5, 3), np.nan)) == 0.0


def test_load_bearing_contact_counts_touch_while_the_object_is_off_the_table():
    dt, every = 0.01, 10
    heights = np.r_[np.zeros(4), np.full(4, 0.08)]  # lifted from frame 4 (tick 40)
    touch = np.zeros((80, 2))
    touch[20:, :] = 1.0  # gripped from tick 20
    # ticks 35..79 interpolate above LIFTED (frame 3 at tick 30 -> frame 4 at tick 40)
    above = np.interp(np.arange(80), np.arange(8) * every, heights) > LIFTED
    assert load_duration(touch, dt, heights, every) == pytest.approx(above[20:].sum() * dt)
    assert load_duration(touch, dt, np.zeros(8), every) == 0.0  # a missed grasp: touched, never lifted
    assert load_duration(np.zeros((80, 2)), dt, heights, every) == 0.0  # lifted by nothing it felt
    with pytest.raises(VisionError, match="frame_every"):
        load_duration(touch, dt, heights, 0)


def _describe_inputs(heights, shifts):
    masks, depth = _frames(heights, shifts)
    n = len(heights)
    still = np.zeros((H, W, 3), np.uint8)
    still[..., 1] = 200
    mask = masks[0]
    hand = np.column_stack([np.full(n, 40.0), np.linspace(10.0, 30.0, n)])
    touch = np.zeros((n * 10, 2))
    touch[20:] = 1.0
    return still, mask, masks, hand, touch, depth


def test_describe_gives_the_embodied_layout_with_depth_frames():
    heights = np.r_[np.zeros(3), np.full(5, 0.1)]
    still, mask, masks, hand, touch, depth = _describe_inputs(heights, np.zeros(8))
    paper = describe(still, mask, masks, hand, touch, 0.01)
    emb = describe(still, mask, masks, hand, touch, 0.01, track_depth=depth, camera=DOWN, frame_every=10)
    for node in COLUMNS:
        assert paper[node].shape == (len(COLUMNS[node]),)
        assert emb[node].shape == (len(EMBODIED_COLUMNS[node]),)
        np.testing.assert_array_equal(emb[node][:len(COLUMNS[node])], paper[node])  # the paper's columns first
    assert emb["ObjVel"][2] == pytest.approx(0.1, abs=0.002)
    assert emb["Contact"][1] > 0.3 and emb["Contact"][1] <= emb["Contact"][0]
    with pytest.raises(VisionError, match="together"):
        describe(still, mask, masks, hand, touch, 0.01, track_depth=depth)


def test_descriptors_keep_their_layout_through_files(tmp_path):
    rng = np.random.default_rng(3)
    feats = {n: rng.random((4, len(c))) for n, c in EMBODIED_COLUMNS.items()}
    d = Descriptors(feats)
    assert d.columns("Contact") == ("contact_duration", "load_duration")
    write_descriptors(d, ["1", "2", "3", "4"], tmp_path / "d.txt")
    ids, back = read_descriptors(tmp_path / "d.txt")
    assert ids == ("1", "2", "3", "4") and back.header == d.header
    np.testing.assert_allclose(back.matrix(), d.matrix(), rtol=1e-5)
    paper = d.in_layout("paper")
    assert paper.matrix().shape == (4, 27)
    np.testing.assert_array_equal(paper["ObjVel"], feats["ObjVel"][:, :1])
    with pytest.raises(ValueError, match="do not begin"):
        paper.in_layout("embodied")
    with pytest.raises(ValueError, match="2 or 1 columns|1 or 2 columns|must have"):
        Descriptors({**feats, "Contact": rng.random((4, 5))})
