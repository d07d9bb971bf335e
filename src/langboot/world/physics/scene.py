"""The MuJoCo model: the tabletop of ``scene.xml`` plus one body of every object kind.

Every kind of object (:data:`~langboot.world.physics.objects.ALL_OBJECTS`) is added once
to the robot's scene, each a free body with its own geom, mass and friction. Objects not
in use lie *parked* on the floor behind the robot, out of its camera's view; putting an
object on the table only sets its free joint. One compiled model (and one renderer)
thus serves every experiment, which is what makes thousands of experiments cheap.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from langboot.world.physics.errors import PhysicsUnavailableError, SceneError
from langboot.world.physics.objects import ALL_OBJECTS, PhysicalObject

#: The scene shipped with langboot.
DEFAULT_SCENE = Path(__file__).with_name("scene.xml")

#: Bodies and sensors a scene file must define (the controllers drive them).
REQUIRED = {
    "joint": ("hand_x", "hand_y", "hand_z", "finger_left", "finger_right"),
    "actuator": ("hand_x", "hand_y", "hand_z", "finger_left", "finger_right"),
    "sensor": ("touch_left", "touch_right"),
    "camera": ("eye",),
    "body": ("hand", "finger_left", "finger_right"),
}


def import_mujoco():
    """The ``mujoco`` module, with headless EGL rendering unless the user chose otherwise."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco
    except ImportError:
        raise PhysicsUnavailableError("the mujoco package") from None
    return mujoco


def body_name(obj: PhysicalObject) -> str:
    """The MuJoCo body name of an object kind."""
    return f"obj_{obj.color}_{obj.shape}_{obj.size}"


@dataclass(frozen=True, eq=False)
class SceneModel:
    """A compiled scene and the indices the world needs.

    Attributes
    ----------
    model : mujoco.MjModel
    untextured : mujoco.MjModel or None
        The same model compiled without its textures (None when it has none): what the
        camera's segmentation drawings are set up from, since they sample no texture
        (:mod:`langboot.world.physics.camera`).
    path : Path
        The scene file.
    objects : tuple of PhysicalObject
        Object kinds, in body order.
    body_ids, geom_ids, qpos_adr, dof_adr : dict of PhysicalObject -> int
    parked : dict of PhysicalObject -> ndarray of shape (7,)
        Free-joint pose of each object when not in use.
    """

    model: Any
    path: Path
    objects: tuple[PhysicalObject, ...]
    body_ids: dict
    geom_ids: dict
    qpos_adr: dict
    dof_adr: dict
    parked: dict
    nominal_mass: dict
    nominal_inertia: dict
    nominal_friction: dict
    nominal_light: np.ndarray
    untextured: Any = None


def load_scene(path: str | Path | None = None) -> SceneModel:
    """Compile a scene file with every object kind added.

    Parameters
    ----------
    path : path-like, optional
        An MJCF file defining the table and the robot (default: langboot's own,
        :data:`DEFAULT_SCENE`); it must define the names of :data:`REQUIRED`.

    Raises
    ------
    SceneError
        When the file does not exist, does not parse or compile (with MuJoCo's message,
        which names the line), or lacks one of the required names.
    """
    mujoco = import_mujoco()
    path = DEFAULT_SCENE if path is None else Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: scene file not found")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        raise SceneError(f"{path}: the MJCF model fails to load: {exc}") from None
    parked = {}
    for i, obj in enumerate(ALL_OBJECTS):
        # Behind the robot on the floor, in a grid; far from the camera's view.
        px, py = -1.2 + 0.3 * (i % 8), -1.6 - 0.3 * (i // 8)
        pz = -0.74 + obj.half_height + 0.001
        body = spec.worldbody.add_body(name=body_name(obj), pos=[px, py, pz])
        body.add_freejoint(name=body_name(obj))
        kw = dict(name=body_name(obj), rgba=list(obj.rgba), mass=obj.mass, solref=[0.004, 1.0])
        if obj.shape == "circle":
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[obj.extent / 2, 0, 0], condim=6,
                          friction=[obj.friction, 0.005, obj.rolling_friction], **kw)
        else:
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[obj.extent / 2] * 3, condim=4,
                          friction=[obj.friction, 0.005, 0.0001], **kw)
        parked[obj] = np.array([px, py, pz, 1.0, 0.0, 0.0, 0.0])
    try:
        model = spec.compile()
    except Exception as exc:
        raise SceneError(f"{path}: the MJCF model fails to compile: {exc}") from None
    untextured = None
    if model.ntex:  # the same model without its textures (the camera's segmentation set-up)
        for texture in list(spec.textures):
            spec.delete(texture)
        for material in spec.materials:
            material.textures = [""] * len(material.textures)
        untextured = spec.compile()
    kinds = {"joint": mujoco.mjtObj.mjOBJ_JOINT, "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
             "sensor": mujoco.mjtObj.mjOBJ_SENSOR, "camera": mujoco.mjtObj.mjOBJ_CAMERA,
             "body": mujoco.mjtObj.mjOBJ_BODY}
    for kind, names in REQUIRED.items():
        for name in names:
            if mujoco.mj_name2id(model, kinds[kind], name) < 0:
                raise SceneError(f"{path}: the scene must define a {kind} named {name!r} (the robot's controllers "
                                 f"and sensors use it)")
    body_ids, geom_ids, qadr, dadr, mass, inertia, friction = {}, {}, {}, {}, {}, {}, {}
    for obj in ALL_OBJECTS:
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body_name(obj))
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, body_name(obj))
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, body_name(obj))
        body_ids[obj], geom_ids[obj] = b, g
        qadr[obj], dadr[obj] = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
        mass[obj] = float(model.body_mass[b])
        inertia[obj] = model.body_inertia[b].copy()
        friction[obj] = model.geom_friction[g].copy()
    return SceneModel(model, path, ALL_OBJECTS, body_ids, geom_ids, qadr, dadr, parked, mass, inertia, friction,
                      model.light_diffuse.copy(), untextured)
