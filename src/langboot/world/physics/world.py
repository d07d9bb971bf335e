"""The physics world: objects on the table, an action executed, the robot's senses recorded.

:class:`PhysicsWorld` owns one compiled scene (:mod:`~langboot.world.physics.scene`) and
the camera's renderers. :meth:`PhysicsWorld.run` puts objects on the table, lets them
settle, takes a still picture (colour image + segmentation), executes one action
(:mod:`~langboot.world.physics.controllers`) and returns an :class:`Episode`: what the
robot sensed (tracking frames of the object's segmentation mask, the hand's position
from its joints, both projected into the image, the fingers' touch sensors) and, kept
apart, the simulator's true state (object positions, finger-object contacts) from which
the effect statistics and the world's truth are computed
(:mod:`~langboot.world.physics.outcome`). Perception never sees the true state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from langboot.world.physics.controllers import (
    ACTIONS,
    FINGERS_OPEN,
    Waypoint,
    plan,
    sample_parameters,
)
from langboot.world.physics.errors import RenderingUnavailableError, SceneError
from langboot.world.physics.objects import PhysicalObject
from langboot.world.physics.scene import SceneModel, import_mujoco, load_scene

#: Control period: the controllers set the actuators every 5 physics steps (10 ms).
CONTROL_STEPS = 5
#: Physics steps (0.2 s) in which objects settle on the table before an action.
SETTLE_STEPS = 100
#: Table region where objects may be put (x range, y range), metres.
TABLE_AREA = ((-0.3, 0.3), (-0.05, 0.25))
#: Where the experimenter puts the object of a single-object experiment.
CENTRE = (0.0, 0.10)


@dataclass(frozen=True)
class Placement:
    """An object on the table: centre (x, y) in metres and rotation about the vertical (rad)."""

    obj: PhysicalObject
    x: float = CENTRE[0]
    y: float = CENTRE[1]
    yaw: float = 0.0


@dataclass(frozen=True)
class CameraSettings:
    """The robot's camera: a still picture at ``still`` (height, width) and tracking frames
    at ``track`` resolution every ``frame_every`` control periods; video frames (when
    asked for) at ``video`` resolution every ``video_every`` control periods."""

    still: tuple[int, int] = (240, 320)
    track: tuple[int, int] = (60, 80)
    frame_every: int = 10
    video: tuple[int, int] = (240, 320)
    video_every: int = 4
    #: Sensor noise of the colour image (standard deviation, of 255).
    pixel_noise: float = 3.0
    #: The segmenter's imperfection: the exact mask is blurred by this many pixels (of the
    #: still; tracking frames scale it), disturbed per pixel, and cut at a random level
    #: in 0.4-0.6, so object outlines grow, shrink and fray a little, as real segmentation does.
    segmentation_blur: float = 1.2
    segmentation_noise: float = 0.15
    #: Noise of the depth image (standard deviation per pixel, metres), as a depth camera's.
    depth_noise: float = 0.002


@dataclass(frozen=True, eq=False)
class Episode:
    """One executed action: what the robot sensed and (apart) the simulator's truth.

    Attributes
    ----------
    action : str
    target : PhysicalObject
    params : dict
        The action's drawn parameters.
    frame_dt : float
        Seconds between tracking frames.
    hand_pos : ndarray of shape (n_frames, 3)
        The hand's position from its joints (robot state), per frame.
    hand_pixels : ndarray of shape (n_frames, 2)
        The hand's position projected into the tracking image (column, row).
    masks : ndarray of shape (n_frames, h, w), bool, or None
        Segmentation mask of the target in each tracking frame (None without camera).
    still_image : ndarray of shape (H, W, 3), uint8, or None
        The scene before the action.
    still_mask : ndarray of shape (H, W), bool, or None
        The target's pixels in the still image.
    touch : ndarray of shape (n_ticks, 2)
        Both fingers' touch sensors (N) every control period of the observed segments.
    touch_dt : float
        Seconds between touch readings.
    true_object_pos : ndarray of shape (n_frames, 3)
        Simulator truth: the target's centre per frame.
    true_contact : ndarray of shape (n_ticks,), bool
        Simulator truth: a finger touches the target, per control period.
    video : ndarray of shape (n, H, W, 3), uint8, or None
        Colour frames of the whole action, when asked for.
    still_depth : ndarray of shape (H, W), float, or None
        The depth image (metres along the optical axis) taken with the still picture.
    still_focal : float
        The camera's focal length in pixels at the still's resolution (its calibration).
    track_depth : ndarray of shape (n_frames, h, w), float, or None
        The depth camera's image (metres along the optical axis, with its noise) with each
        tracking frame.
    track_focal : float
        The camera's focal length in pixels at the tracking frames' resolution.
    camera_position : ndarray of shape (3,), or None
        Where the camera is (world frame, metres): the robot's head pose, known from its
        own kinematics (the head does not move).
    camera_rotation : ndarray of shape (3, 3), or None
        The camera's orientation: its columns are the camera's x (right), y (up) and z
        (backwards: it looks along -z) axes in the world frame.
    """

    action: str
    target: PhysicalObject
    params: dict
    frame_dt: float
    hand_pos: np.ndarray
    hand_pixels: np.ndarray
    masks: np.ndarray | None
    still_image: np.ndarray | None
    still_mask: np.ndarray | None
    touch: np.ndarray
    touch_dt: float
    true_object_pos: np.ndarray
    true_contact: np.ndarray
    true_start_pos: np.ndarray
    video: np.ndarray | None = None
    video_dt: float = 0.0
    placements: tuple[Placement, ...] = field(default=())
    #: Physics steps simulated (settling included).
    steps: int = 0
    still_depth: np.ndarray | None = None
    still_focal: float = 0.0
    track_depth: np.ndarray | None = None
    track_focal: float = 0.0
    camera_position: np.ndarray | None = None
    camera_rotation: np.ndarray | None = None


def _quat_z(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


class PhysicsWorld:
    """A MuJoCo tabletop with the robot, its camera and touch sensors.

    Parameters
    ----------
    scene : path-like, optional
        MJCF file of the table and robot (default: langboot's own scene).
    camera : bool
        Render the robot's camera (needs OpenGL: EGL or OSMesa). Without it episodes
        have no images; the hand's trajectory and the touch sensors still work.
    camera_settings : CameraSettings, optional
    noise : float
        Scales every random perturbation: action parameters, object placement, mass,
        friction and lighting (0: the nominal world, 1: the default).

    Raises
    ------
    SceneError
        When the scene cannot be loaded.
    RenderingUnavailableError
        When ``camera`` is asked for and no OpenGL context can be made (the message says
        how to enable EGL and what works without the camera).
    """

    def __init__(self, scene: str | Path | None = None, *, camera: bool = True,
                 camera_settings: CameraSettings | None = None, noise: float = 1.0) -> None:
        self._mj = import_mujoco()
        if not noise >= 0:
            raise ValueError(f"the parameter noise of PhysicsWorld must be >= 0; got {noise!r} instead")
        self.noise = float(noise)
        self.scene: SceneModel = load_scene(scene)
        self.model = self.scene.model
        self.data = self._mj.MjData(self.model)
        self.camera = bool(camera)
        self.camera_settings = camera_settings or CameraSettings()
        mj = self._mj
        m = self.model
        self._act = {n: mj.mj_name2id(m, mj.mjtObj.mjOBJ_ACTUATOR, n)
                     for n in ("hand_x", "hand_y", "hand_z", "finger_left", "finger_right")}
        self._jnt = {n: int(m.jnt_qposadr[mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, n)])
                     for n in ("hand_x", "hand_y", "hand_z", "finger_left", "finger_right")}
        self._touch_adr = [int(m.sensor_adr[mj.mj_name2id(m, mj.mjtObj.mjOBJ_SENSOR, n)])
                           for n in ("touch_left", "touch_right")]
        fingers = (mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "finger_left"),
                   mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "finger_right"))
        self._is_finger = np.isin(m.geom_bodyid, fingers)
        self._hand_body = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "hand")
        self._cam = mj.mj_name2id(m, mj.mjtObj.mjOBJ_CAMERA, "eye")
        self._grip_act_range = m.actuator_forcerange[self._act["finger_right"]].copy()
        mj.mj_resetData(m, self.data)
        mj.mj_forward(m, self.data)
        self.home = self.data.xpos[self._hand_body].copy()
        self._view: Any = None
        if self.camera:
            self._camera_view()  # fail now, not in the middle of a run

    # -- rendering ---------------------------------------------------------------------
    def _camera_view(self):
        """The one offscreen camera every image is rendered with (one OpenGL and one MuJoCo
        render context for the still, the tracking frames and the video:
        :mod:`langboot.world.physics.camera`)."""
        if self._view is None:
            from langboot.world.physics.camera import OffscreenCamera

            cs = self.camera_settings
            largest = (max(cs.still[0], cs.track[0], cs.video[0]), max(cs.still[1], cs.track[1], cs.video[1]))
            try:
                self._view = OffscreenCamera(self._mj, self.model, self._cam, largest,
                                             plain_model=self.scene.untextured)
            except Exception as exc:  # no GL context: EGL/OSMesa missing or broken
                raise RenderingUnavailableError(f"{type(exc).__name__}: {exc}") from None
        return self._view

    def render(self, shape: tuple[int, int] | None = None, *, segmentation: bool = False,
               depth: bool = False) -> np.ndarray:
        """The camera's view now: (h, w, 3) uint8; with ``segmentation`` the geom id of
        each pixel, (h, w) int (-1 for background); with ``depth`` each pixel's depth along
        the camera's optical axis, (h, w) float metres (what a depth camera measures)."""
        if not self.camera:
            raise RenderingUnavailableError("the world was made with camera=False")
        if segmentation and depth:
            raise ValueError("render either segmentation or depth, not both")
        view = self._camera_view()
        view.update(self.data)
        if segmentation:  # shadows and reflections do not change which geom a pixel shows
            view.scene.flags[self._mj.mjtRndFlag.mjRND_SHADOW] = False
            view.scene.flags[self._mj.mjtRndFlag.mjRND_REFLECTION] = False
        img = view.render(self.camera_settings.still if shape is None else shape,
                          "segmentation" if segmentation else "depth" if depth else "rgb")
        if depth:
            return np.asarray(img, dtype=float)
        if segmentation:
            ids = img[:, :, 0].astype(np.int64)
            ids[img[:, :, 1] != int(self._mj.mjtObj.mjOBJ_GEOM)] = -1
            return ids
        return img

    def render_segmentation_and_depth(self, shape: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``render(shape, segmentation=True)`` and ``render(shape, depth=True)`` from one
        drawing of the scene (the same two images: the segmentation pass's depth buffer is
        the depth pass's)."""
        if not self.camera:
            raise RenderingUnavailableError("the world was made with camera=False")
        view = self._camera_view()
        view.update(self.data)
        view.scene.flags[self._mj.mjtRndFlag.mjRND_SHADOW] = False
        view.scene.flags[self._mj.mjtRndFlag.mjRND_REFLECTION] = False
        seg, depth = view.render_segmentation_and_depth(self.camera_settings.still if shape is None else shape)
        ids = seg[:, :, 0].astype(np.int64)
        ids[seg[:, :, 1] != int(self._mj.mjtObj.mjOBJ_GEOM)] = -1
        return ids, np.asarray(depth, dtype=float)

    def _noisy_image(self, img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        sd = self.camera_settings.pixel_noise * self.noise
        if sd <= 0:
            return img
        return np.clip(img + rng.normal(0.0, sd, img.shape), 0, 255).astype(np.uint8)

    def _segment(self, exact: np.ndarray, rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
        from langboot.world.physics._filters import gaussian_filter

        cs = self.camera_settings
        blur = cs.segmentation_blur * scale * self.noise
        if blur <= 0:
            return exact
        soft = gaussian_filter(exact.astype(float), blur) + rng.normal(0.0, cs.segmentation_noise * self.noise,
                                                                        exact.shape)
        return soft > rng.uniform(0.4, 0.6)

    def focal_length(self, shape: tuple[int, int]) -> float:
        """The camera's focal length in pixels for an image of ``shape`` (h, w): its
        intrinsic calibration (square pixels, principal point at the image centre)."""
        return (shape[0] / 2) / math.tan(math.radians(float(self.model.cam_fovy[self._cam])) / 2)

    def project(self, points: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        """Pixel coordinates (column, row) of world points in an image of ``shape`` (h, w)."""
        h, w = shape
        pos = self.data.cam_xpos[self._cam]
        rot = self.data.cam_xmat[self._cam].reshape(3, 3)
        pc = (np.atleast_2d(points) - pos) @ rot  # camera frame: x right, y up, looking along -z
        f = self.focal_length(shape)
        depth = np.maximum(-pc[:, 2], 1e-6)
        return np.column_stack([w / 2 + f * pc[:, 0] / depth, h / 2 - f * pc[:, 1] / depth])

    def close(self) -> None:
        """Release the camera's render and OpenGL contexts."""
        if self._view is not None:
            self._view.close()
            self._view = None

    # -- set-up --------------------------------------------------------------------------
    def reset(self, placements: Sequence[Placement], rng: np.random.Generator) -> None:
        """Put the objects on the table (all others parked), perturb their mass and
        friction and the lighting, move the robot home and let everything settle."""
        mj, m, d = self._mj, self.model, self.data
        if len(placements) == 0:
            raise SceneError("a scene needs at least one object on the table; got none")
        kinds = [p.obj for p in placements]
        if len(set(kinds)) != len(kinds):
            raise SceneError(f"each kind of object can be on the table once; got {', '.join(map(str, kinds))}")
        (x0, x1), (y0, y1) = TABLE_AREA
        for p in placements:
            if not (x0 <= p.x <= x1 and y0 <= p.y <= y1):
                raise SceneError(f"the {p.obj} at ({p.x:.3f}, {p.y:.3f}) is outside the table area "
                                 f"x {x0}..{x1}, y {y0}..{y1}")
        sc = self.scene
        mj.mj_resetData(m, d)
        for obj in sc.objects:
            # Parked objects float where they are, touching nothing (no contacts to solve).
            d.qpos[sc.qpos_adr[obj]:sc.qpos_adr[obj] + 7] = sc.parked[obj]
            m.body_gravcomp[sc.body_ids[obj]] = 1.0
            m.geom_contype[sc.geom_ids[obj]] = 0
            m.geom_conaffinity[sc.geom_ids[obj]] = 0
            m.body_mass[sc.body_ids[obj]] = sc.nominal_mass[obj]
            m.body_inertia[sc.body_ids[obj]] = sc.nominal_inertia[obj]
            m.geom_friction[sc.geom_ids[obj]] = sc.nominal_friction[obj]
        for p in placements:
            obj = p.obj
            adr = sc.qpos_adr[obj]
            d.qpos[adr:adr + 3] = (p.x, p.y, obj.half_height + 0.0005)
            d.qpos[adr + 3:adr + 7] = _quat_z(p.yaw)
            m.body_gravcomp[sc.body_ids[obj]] = 0.0
            m.geom_contype[sc.geom_ids[obj]] = 1
            m.geom_conaffinity[sc.geom_ids[obj]] = 1
            scale = math.exp(0.08 * self.noise * rng.standard_normal())
            m.body_mass[sc.body_ids[obj]] = sc.nominal_mass[obj] * scale
            m.body_inertia[sc.body_ids[obj]] = sc.nominal_inertia[obj] * scale
            m.geom_friction[sc.geom_ids[obj], 0] = sc.nominal_friction[obj][0] * math.exp(
                0.08 * self.noise * rng.standard_normal())
        # Lighting changes from one experiment to the next: intensity and a slight tint.
        tint = np.exp(self.noise * np.concatenate([rng.normal(0, 0.12, 1), rng.normal(0, 0.04, 2)]))
        m.light_diffuse[:] = np.clip(sc.nominal_light * tint[[0, 0, 0]] * np.r_[1.0, tint[1], tint[2]], 0, 1)
        d.qpos[self._jnt["finger_left"]] = -FINGERS_OPEN
        d.qpos[self._jnt["finger_right"]] = FINGERS_OPEN
        self._set_ctrl(self.home, FINGERS_OPEN)
        mj.mj_forward(m, d)
        mj.mj_step(m, d, nstep=SETTLE_STEPS)  # objects settle on the table

    def _set_ctrl(self, hand_target: np.ndarray, fingers: float) -> None:
        c = self.data.ctrl
        rel = np.asarray(hand_target) - self.home
        c[self._act["hand_x"]], c[self._act["hand_y"]], c[self._act["hand_z"]] = rel
        c[self._act["finger_left"]] = -fingers
        c[self._act["finger_right"]] = fingers

    def object_position(self, obj: PhysicalObject) -> np.ndarray:
        """The simulator's true centre of ``obj`` (x, y, z)."""
        return self.data.xpos[self.scene.body_ids[obj]].copy()

    def hand_position(self) -> np.ndarray:
        """The hand's position (robot state)."""
        return self.data.xpos[self._hand_body].copy()

    def finger_openings(self) -> np.ndarray:
        """How far each finger (left, right) stands from the hand's centre line (m), from
        its joint: :data:`~langboot.world.physics.controllers.FINGERS_OPEN` when open."""
        d = self.data
        return np.abs([d.qpos[self._jnt["finger_left"]], d.qpos[self._jnt["finger_right"]]]).astype(float)

    def touch_readings(self) -> np.ndarray:
        """The two fingers' touch sensors (left, right), N."""
        return np.array([self.data.sensordata[a] for a in self._touch_adr], dtype=float)

    def proprioception(self) -> np.ndarray:
        """What the robot senses of its own body now, shape (7,): the hand's position
        (x, y, z, m), the finger openings (left, right, m) and the touch sensors (left,
        right, N)."""
        return np.concatenate([self.hand_position(), self.finger_openings(), self.touch_readings()])

    # -- one action ------------------------------------------------------------------------
    def run(self, action: str, placements: Sequence[Placement], target: int = 0, *,
            rng: np.random.Generator, params: dict | None = None, video: bool = False,
            colour: bool = True) -> Episode:
        """Execute ``action`` on ``placements[target]`` and record the senses.

        Parameters
        ----------
        action : {"grasp", "tap", "touch"}
        placements : sequence of Placement
            The objects on the table.
        target : int
            Index of the object acted on.
        rng : numpy.random.Generator
            Draws everything random of this episode.
        params : dict, optional
            Action parameters (default: drawn by
            :func:`~langboot.world.physics.controllers.sample_parameters`).
        video : bool
            Also record colour frames of the whole action (needs the camera).
        colour : bool
            Take the colour still (``Episode.still_image``); False: only its segmentation
            and depth (what perceiving an effect needs). The random draws of the still's
            pixel noise are made either way, so the episode is the same.
        """
        if action not in ACTIONS:
            raise ValueError(f"the parameter action must be one of {', '.join(ACTIONS)}; got {action!r} instead")
        if len(placements) == 0:
            raise SceneError("a scene needs at least one object on the table; got none")
        if not 0 <= target < len(placements):
            raise SceneError(f"the target index {target} is not one of the {len(placements)} objects on the table")
        if video and not self.camera:
            raise RenderingUnavailableError("a video needs the camera; the world was made with camera=False")
        mj, m, d = self._mj, self.model, self.data
        self.reset(placements, rng)
        obj = placements[target].obj
        gid = self.scene.geom_ids[obj]
        cs = self.camera_settings
        still_image = still_mask = still_depth = None
        if self.camera:
            if colour:
                still_image = self._noisy_image(self.render(cs.still), rng)
            elif cs.pixel_noise * self.noise > 0:
                rng.normal(0.0, cs.pixel_noise * self.noise, (*cs.still, 3))  # the same stream as with the image
            ids, still_depth = self.render_segmentation_and_depth(cs.still)
            still_mask = self._segment(ids == gid, rng)
            if cs.depth_noise * self.noise > 0:  # its own stream: the draws after it stay the same
                still_depth = still_depth + rng.spawn(1)[0].normal(0.0, cs.depth_noise * self.noise,
                                                                   still_depth.shape)
        if params is None:
            params = sample_parameters(action, rng, noise=self.noise)
        # The robot's estimate of the object's position and size (a few mm off).
        est = self.object_position(obj)[:2] + rng.normal(0.0, 0.002 * self.noise, 2)
        est_half = obj.half_height * math.exp(rng.normal(0.0, 0.03 * self.noise))
        width = obj.extent / 2 if obj.shape == "circle" else obj.extent / 2 * (
            abs(math.cos(placements[target].yaw)) + abs(math.sin(placements[target].yaw)))
        force = float(params.get("grip_force", self._grip_act_range[1]))
        for name in ("finger_left", "finger_right"):
            m.actuator_forcerange[self._act[name]] = (-force, force)
        waypoints = plan(action, est, est_half, width, params, self.home)

        dt = m.opt.timestep * CONTROL_STEPS
        hand: list = []
        masks: list = []
        depths: list = []
        # The depth camera's noise has its own stream: every other draw stays the same.
        depth_rng = rng.spawn(1)[0] if self.camera else None
        depth_sd = cs.depth_noise * self.noise
        obj_pos: list = []
        touch: list = []
        contact: list = []
        frames: list = []
        start_pos = self.object_position(obj)
        tick = 0
        target_pos = self.home.copy()
        fingers_now = FINGERS_OPEN

        def record(wp: Waypoint) -> None:
            nonlocal tick
            if wp.act:
                t = d.sensordata
                touch.append((t[self._touch_adr[0]], t[self._touch_adr[1]]))
                contact.append(self._touching(gid))
                if tick % cs.frame_every == 0:
                    hand.append(self.hand_position())
                    obj_pos.append(self.object_position(obj))
                    if self.camera:
                        ids, z = self.render_segmentation_and_depth(cs.track)
                        masks.append(self._segment(ids == gid, rng, scale=cs.track[0] / cs.still[0]))
                        if depth_sd > 0 and depth_rng is not None:
                            z = z + depth_rng.normal(0.0, depth_sd, z.shape)
                        depths.append(z)
                tick += 1
            if video and (len(frames) == 0 or self._video_tick % cs.video_every == 0):
                frames.append(self.render(cs.video))
            self._video_tick += 1

        self._video_tick = 0
        steps = SETTLE_STEPS
        for wp in waypoints:
            goal = np.asarray(wp.target, dtype=float)
            dist = float(np.linalg.norm(goal - target_pos))
            # A smooth move keeps ``speed`` as its mean speed.
            n = max(1, math.ceil(dist / max(wp.speed, 1e-6) / dt))
            start = target_pos.copy()
            f0 = fingers_now
            touched = False
            for k in range(1, n + 1):
                s = k / n
                if wp.profile == "smooth":  # minimum jerk: zero velocity and acceleration at both ends
                    s = s**3 * (10 - 15 * s + 6 * s**2)
                target_pos = start + s * (goal - start)
                fingers_now = f0 + min(1.0, 3 * s) * (wp.fingers - f0)
                self._set_ctrl(target_pos, fingers_now)
                mj.mj_step(m, d, nstep=CONTROL_STEPS)
                steps += CONTROL_STEPS
                record(wp)
                if wp.until_touch is not None and sum(d.sensordata[a] for a in self._touch_adr) > wp.until_touch:
                    touched = True
                    break
            if touched:
                target_pos = self.hand_position() - np.array([0.0, 0.0, wp.press])
            fingers_now = wp.fingers
            self._set_ctrl(target_pos, fingers_now)
            for _ in range(int(round(wp.hold / dt))):
                mj.mj_step(m, d, nstep=CONTROL_STEPS)
                steps += CONTROL_STEPS
                record(wp)
        shape = cs.track
        hand_arr = np.asarray(hand).reshape(-1, 3)
        return Episode(
            action=action, target=obj, params=dict(params), frame_dt=dt * cs.frame_every,
            hand_pos=hand_arr,
            hand_pixels=self.project(hand_arr, shape) if len(hand_arr) else np.zeros((0, 2)),
            masks=np.asarray(masks, dtype=bool) if self.camera else None,
            still_image=still_image, still_mask=still_mask,
            touch=np.asarray(touch, dtype=float).reshape(-1, 2), touch_dt=dt,
            true_object_pos=np.asarray(obj_pos).reshape(-1, 3), true_contact=np.asarray(contact, dtype=bool),
            true_start_pos=start_pos,
            video=np.asarray(frames, dtype=np.uint8) if video else None,
            video_dt=dt * cs.video_every,
            placements=tuple(placements),
            steps=steps,
            still_depth=still_depth, still_focal=self.focal_length(cs.still),
            track_depth=np.asarray(depths, dtype=float).reshape(-1, *shape) if self.camera else None,
            track_focal=self.focal_length(shape),
            camera_position=self.data.cam_xpos[self._cam].copy(),
            camera_rotation=self.data.cam_xmat[self._cam].reshape(3, 3).copy(),
        )

    def _touching(self, gid: int) -> bool:
        d = self.data
        if d.ncon == 0:
            return False
        g = d.contact.geom[: d.ncon]
        f = self._is_finger
        return bool((((g[:, 0] == gid) & f[g[:, 1]]) | ((g[:, 1] == gid) & f[g[:, 0]])).any())
