"""The physics world's scene, episodes and bad input."""

from __future__ import annotations

import contextlib
import subprocess
import sys

import numpy as np
import pytest

from langboot.errors import LangbootError
from langboot.world.physics import PhysicalObject, SceneError, UnknownObjectError
from langboot.world.physics.world import Placement


def test_objects_have_their_own_mass_and_friction():
    from langboot.world.physics import ALL_OBJECTS

    assert len(ALL_OBJECTS) == 24
    masses = {str(o): o.mass for o in ALL_OBJECTS}
    assert len(set(masses.values())) == 24
    assert len({o.friction for o in ALL_OBJECTS}) == 4
    small, big = PhysicalObject("yellow", "circle", "small"), PhysicalObject("yellow", "circle", "big")
    assert big.mass == pytest.approx(small.mass * (100 / 40) ** 3)


def test_a_physical_object_is_a_world_object():
    from langboot.world.rules import WorldObject

    o = PhysicalObject("green2", "box", "small")
    assert isinstance(o, WorldObject)
    assert o.features() == WorldObject("green2", "box", "small").features() == {
        "Color": "green2", "Shape": "box", "Size": "small"}
    assert str(o) == str(WorldObject("green2", "box", "small")) == "small green2 box"
    with pytest.raises(ValueError, match="the parameter size of PhysicalObject must be one of small, medium, big"):
        PhysicalObject("green2", "box", "huge")


def test_parse_objects_and_unknown_ones():
    assert PhysicalObject.parse("small yellow ball") == PhysicalObject("yellow", "circle", "small")
    assert PhysicalObject.parse("cube big green2") == PhysicalObject("green2", "box", "big")
    with pytest.raises(UnknownObjectError, match="unknown word 'yelow'.*did you mean 'yellow'"):
        PhysicalObject.parse("small yelow ball")
    with pytest.raises(UnknownObjectError, match="does not name its size"):
        PhysicalObject.parse("yellow ball")
    assert issubclass(UnknownObjectError, LangbootError)


def test_a_scene_needs_objects(physics_world):
    with pytest.raises(SceneError, match="at least one object"):
        physics_world.run("tap", [], rng=np.random.default_rng(0))
    obj = PhysicalObject("blue", "box", "small")
    with pytest.raises(SceneError, match="once"):
        physics_world.reset([Placement(obj), Placement(obj, 0.1)], np.random.default_rng(0))
    with pytest.raises(SceneError, match="outside the table"):
        physics_world.reset([Placement(obj, 2.0)], np.random.default_rng(0))


def test_mjcf_that_fails_to_load(tmp_path, physics_world):
    from langboot.world.physics.scene import load_scene

    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco>\n  <worldbody>\n    <geom type='sphere'\n</mujoco>\n")
    with pytest.raises(SceneError, match=r"bad\.xml: the MJCF model fails to load"):
        load_scene(bad)
    norobot = tmp_path / "norobot.xml"
    norobot.write_text("<mujoco><worldbody><geom type='plane' size='1 1 0.1'/></worldbody></mujoco>")
    with pytest.raises(SceneError, match="must define a joint named 'hand_x'"):
        load_scene(norobot)
    with pytest.raises(SceneError, match="not found"):
        load_scene(tmp_path / "missing.xml")


def test_an_episode_records_the_senses(camera_world):
    from langboot.world.physics.outcome import outcome

    obj = PhysicalObject("green1", "circle", "medium")
    ep = camera_world.run("touch", [Placement(obj)], rng=np.random.default_rng(0), video=True)
    n = len(ep.hand_pos)
    assert n > 5 and ep.masks.shape[0] == n and ep.hand_pixels.shape == (n, 2)
    assert ep.still_image.dtype == np.uint8 and ep.still_mask.sum() > 100
    assert ep.touch.shape[1] == 2 and ep.touch.max() > 0.1  # the fingers felt the object
    assert ep.video.ndim == 4 and ep.video.shape[-1] == 3
    # the object is seen where the simulator has it: its mask's centre is the projection of its centre
    proj = camera_world.project(ep.true_object_pos[:1], camera_world.camera_settings.track)[0]
    rows, cols = np.nonzero(ep.masks[0])
    assert np.hypot(cols.mean() - proj[0], rows.mean() - proj[1]) < 2.0
    out = outcome(ep)
    assert out.event == "rest" and out.readings["Contact"] == "long"


def test_the_robot_sees_an_objects_size_in_metres_wherever_it_is(camera_world):
    from langboot.perception.vision import metric_size, size_descriptors

    ball = PhysicalObject("blue", "circle", "big")  # 100 mm across
    px, m = [], []
    for y in (-0.04, 0.24):  # the front and the back of the table
        ep = camera_world.run("touch", [Placement(ball, 0.0, y)], rng=np.random.default_rng(1))
        px.append(size_descriptors(ep.still_mask)[0])
        m.append(metric_size(ep.still_mask, ep.still_depth, ep.still_focal)[0])
    print(f"\nbig ball, front / back of the table: {px[0]:.0f} / {px[1]:.0f} pixels, "
          f"{1000 * m[0]:.1f} / {1000 * m[1]:.1f} mm")
    assert px[0] > 1.08 * px[1]  # farther away it looks smaller ...
    assert m[0] == pytest.approx(m[1], rel=0.03)  # ... but it is as big
    assert m[0] == pytest.approx(0.100, rel=0.1)


def test_the_same_seed_gives_the_same_episode(physics_world):
    obj = PhysicalObject("yellow", "box", "small")
    a = physics_world.run("tap", [Placement(obj)], rng=np.random.default_rng(5))
    b = physics_world.run("tap", [Placement(obj)], rng=np.random.default_rng(5))
    np.testing.assert_array_equal(a.true_object_pos, b.true_object_pos)
    c = physics_world.run("tap", [Placement(obj)], rng=np.random.default_rng(6))
    assert a.params != c.params


def test_rendering_unavailable_says_how_to_enable_egl():
    # No display and the GLX backend: no GL context can be made, the error says what to do.
    code = ("import os; os.environ.pop('DISPLAY', None); os.environ['MUJOCO_GL']='glx'\n"
            "from langboot.world.physics.world import PhysicsWorld\n"
            "from langboot.world.physics.errors import RenderingUnavailableError\n"
            "try:\n    PhysicsWorld(camera=True)\nexcept RenderingUnavailableError as e:\n    print('ERR', e)\n"
            "w = PhysicsWorld(camera=False); print('NOCAM OK', w.camera)\n")
    env = {k: v for k, v in __import__("os").environ.items() if k != "DISPLAY"}
    env["MUJOCO_GL"] = "glx"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    out = p.stdout + p.stderr
    assert "ERR the robot's camera cannot render here" in out, out
    assert "MUJOCO_GL=egl" in out and "libegl1" in out and "camera=False" in out
    assert "NOCAM OK False" in out


def _renderer_images(world, shape, renderer=None):
    """colour, depth and segmentation ids of ``world`` now, by mujoco.Renderer (``renderer``,
    one of ``shape``, or a new one)."""
    import mujoco

    if renderer is None:
        with mujoco.Renderer(world.model, *shape) as r:
            return _renderer_images(world, shape, r)
    r = renderer
    cam = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_CAMERA, "eye")
    r.update_scene(world.data, camera=cam)
    rgb = r.render()
    r.enable_depth_rendering()
    depth = r.render()
    r.disable_depth_rendering()
    r.enable_segmentation_rendering()
    r.update_scene(world.data, camera=cam)
    r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
    r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
    seg = r.render()
    r.disable_segmentation_rendering()
    ids = seg[:, :, 0].astype(np.int64)
    ids[seg[:, :, 1] != int(mujoco.mjtObj.mjOBJ_GEOM)] = -1
    return rgb, depth, ids


def test_segmentation_and_depth_first_then_colour_as_mujocos_renderer():
    # A world that is first asked for segmentation and depth only makes its render context
    # without the shadow map; the first colour image remakes it with the map. Every image
    # is still mujoco.Renderer's.
    from langboot.world.physics.world import PhysicsWorld

    with contextlib.closing(PhysicsWorld(camera=True)) as world:
        world.reset([Placement(PhysicalObject("blue", "box", "big"), 0.1, 0.1)], np.random.default_rng(4))
        shape = world.camera_settings.track
        rgb, depth, ids = _renderer_images(world, shape)
        seg2, depth2 = world.render_segmentation_and_depth(shape)
        assert set(world._view._contexts) == {"plain"}  # no shadow map nor multisampling was made for these
        np.testing.assert_array_equal(seg2, ids)
        np.testing.assert_array_equal(depth2, depth)
        np.testing.assert_array_equal(world.render(shape), rgb)
        assert set(world._view._contexts) == {"plain", "full"}
        # and segmentation is drawn with the plain one again, after the colour image
        np.testing.assert_array_equal(world.render_segmentation_and_depth(shape)[0], ids)


@pytest.mark.parametrize("textures", ["the scene's own", "a skybox and a checked floor as well"])
def test_the_plain_context_segments_random_tables_as_mujocos_multisampled_renderer(textures, tmp_path):
    # Segmentation and depth are drawn with a plain render context (no shadow map, no
    # multisampling, set up from the scene compiled without its textures), colour with the
    # full one, turn about; on random tables, with the hand moved and the objects in
    # motion, every image is mujoco.Renderer's pixel for pixel, although its context is
    # multisampled and has every texture.
    import mujoco

    from langboot.world.physics import ALL_OBJECTS
    from langboot.world.physics.scene import DEFAULT_SCENE
    from langboot.world.physics.world import PhysicsWorld

    scene = DEFAULT_SCENE
    if textures != "the scene's own":
        scene = tmp_path / "scene.xml"
        scene.write_text(DEFAULT_SCENE.read_text().replace("<asset>", """<asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="64" height="64"/>
    <texture name="checks" type="2d" builtin="checker" rgb1="0.2 0.2 0.2" rgb2="0.6 0.6 0.6" width="64" height="64"/>
""").replace('<material name="floor" rgba="0.25 0.25 0.27 1"/>',
             '<material name="floor" texture="checks" texrepeat="8 8" rgba="0.25 0.25 0.27 1"/>'))
    rng = np.random.default_rng(20261218)
    with contextlib.closing(PhysicsWorld(scene, camera=True)) as world:
        m = world.model
        assert m.vis.quality.offsamples > 0 and m.vis.quality.shadowsize > 0  # the reference uses both
        assert m.ntex == (1 if scene == DEFAULT_SCENE else 3) and world.scene.untextured.ntex == 0
        shapes = (world.camera_settings.track, world.camera_settings.still)
        renderers = {shape: mujoco.Renderer(m, *shape) for shape in shapes}
        compared = 0
        try:
            for _ in range(8):
                kinds = rng.choice(len(ALL_OBJECTS), size=int(rng.integers(1, 3)), replace=False)
                # the table is x -0.3..0.3, y -0.05..0.25; two objects stand on either side
                world.reset([Placement(ALL_OBJECTS[int(k)], float(rng.uniform(-0.25, -0.05) + 0.3 * i),
                                       float(rng.uniform(0.0, 0.2)), float(rng.uniform(0, 3)))
                             for i, k in enumerate(kinds)], rng)
                world.data.qpos[world._jnt["hand_x"]] += rng.uniform(-0.1, 0.1)
                world.data.qpos[world._jnt["hand_z"]] += rng.uniform(-0.2, 0.0)
                for _ in range(int(rng.integers(0, 60))):
                    mujoco.mj_step(m, world.data)
                mujoco.mj_forward(m, world.data)
                for shape, r in renderers.items():
                    rgb, depth, ids = _renderer_images(world, shape, r)
                    np.testing.assert_array_equal(world.render(shape), rgb)  # colour: the full context
                    got_ids, got_depth = world.render_segmentation_and_depth(shape)
                    np.testing.assert_array_equal(got_ids, ids)
                    np.testing.assert_array_equal(got_depth, depth)
                    compared += 1
        finally:
            for r in renderers.values():
                r.close()
        assert compared == 16 and set(world._view._contexts) == {"plain", "full"}


def test_one_camera_renders_every_size_as_mujocos_renderer_does(camera_world):
    # The world keeps one OpenGL and one MuJoCo render context for all its image sizes;
    # its colour, depth and segmentation images are mujoco.Renderer's, pixel for pixel.

    obj = PhysicalObject("yellow", "circle", "small")
    camera_world.reset([Placement(obj, 0.0, 0.0), Placement(PhysicalObject("green1", "box", "medium"), 0.2, 0.0)],
                       np.random.default_rng(3))
    for shape in (camera_world.camera_settings.track, camera_world.camera_settings.still):
        rgb, depth, ids = _renderer_images(camera_world, shape)
        np.testing.assert_array_equal(camera_world.render(shape), rgb)
        np.testing.assert_array_equal(camera_world.render(shape, depth=True), depth)
        np.testing.assert_array_equal(camera_world.render(shape, segmentation=True), ids)
        assert len(np.unique(ids)) >= 3  # background, table and objects: a real segmentation
        # one drawing for both: the same segmentation and the same depth
        both = camera_world.render_segmentation_and_depth(shape)
        np.testing.assert_array_equal(both[0], ids)
        np.testing.assert_array_equal(both[1], depth)
