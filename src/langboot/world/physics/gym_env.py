"""The physics world as a Gymnasium environment, for users' own agents.

One episode = one scene and one action (a contextual bandit): :meth:`TabletopEnv.reset`
puts ``n_objects`` random objects on the table and returns the camera image and the
robot's proprioception; :meth:`TabletopEnv.step` executes one of the three actions on one
of the objects, with the action's parameters, and ends the episode. The reward is 1 when
the effect the environment asks for (``goal``, e.g. ``"rolls"``) happened to the object
acted on, else 0; ``info`` holds what happened.

Observation (``Dict``)
    ``image``: the head camera, ``(h, w, 3)`` uint8.
    ``proprio``: hand position (x, y, z, m), finger openings (left, right, m) and the two
    touch sensors (N), float64 ``(7,)``.
Action (``Dict``)
    ``action``: ``Discrete(3)`` (grasp, tap, touch); ``object``: ``Discrete(n_objects)``;
    ``params``: ``Box(-3, 3, (7,))``, each action parameter in standard deviations from
    its nominal value (:data:`~langboot.world.physics.controllers.PARAMETERS`, in their
    order; an action uses as many leading entries as it has parameters).
"""

from __future__ import annotations

import numpy as np

from langboot.world.physics.controllers import _MIN, ACTIONS, PARAMETERS
from langboot.world.physics.errors import PhysicsUnavailableError
from langboot.world.physics.objects import ALL_OBJECTS
from langboot.world.physics.outcome import outcome
from langboot.world.physics.world import CameraSettings, PhysicsWorld, Placement

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised without the extra
    raise PhysicsUnavailableError("the gymnasium package") from exc

#: Slots of the objects on the table (x, y), metres.
SLOTS = ((-0.15, 0.05), (0.15, 0.05), (0.0, 0.2), (-0.2, 0.2), (0.2, 0.2))
N_PARAMS = max(len(p) for p in PARAMETERS.values())
GOALS = ("still", "rises", "falls", "rolls", "slides")


class TabletopEnv(gym.Env):
    """Gymnasium environment of the MuJoCo tabletop (see the module docstring).

    Parameters
    ----------
    n_objects : int
        Objects on the table (1-5), drawn without repetition from the 24 kinds.
    goal : str
        The effect rewarded: still, rises, falls, rolls or slides.
    image_shape : (h, w)
        Camera resolution of the observation.
    render_mode : {"rgb_array", None}
    scene : path-like, optional
        An MJCF scene file.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, n_objects: int = 3, goal: str = "rolls", image_shape: tuple[int, int] = (60, 80),
                 render_mode: str | None = None, scene=None) -> None:
        if not 1 <= n_objects <= len(SLOTS):
            raise ValueError(f"the parameter n_objects of TabletopEnv must be in 1..{len(SLOTS)}; got {n_objects!r}")
        if goal not in GOALS:
            raise ValueError(f"the parameter goal of TabletopEnv must be one of {', '.join(GOALS)}; got {goal!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"the parameter render_mode of TabletopEnv must be 'rgb_array' or None; "
                             f"got {render_mode!r}")
        self.n_objects = n_objects
        self.goal = goal
        self.render_mode = render_mode
        self.image_shape: tuple[int, int] = (int(image_shape[0]), int(image_shape[1]))
        self.world = PhysicsWorld(scene, camera=True, camera_settings=CameraSettings(track=(30, 40)))
        h, w = self.image_shape
        self._proprio_space = spaces.Box(np.array([-1.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0]),
                                         np.array([1.0, 1.0, 1.5, 0.1, 0.1, 1e4, 1e4]), dtype=np.float64)
        self.observation_space = spaces.Dict({
            "image": spaces.Box(0, 255, (h, w, 3), dtype=np.uint8),
            "proprio": self._proprio_space,
        })
        self.action_space = spaces.Dict({
            "action": spaces.Discrete(len(ACTIONS)),
            "object": spaces.Discrete(n_objects),
            "params": spaces.Box(-3.0, 3.0, (N_PARAMS,), dtype=np.float64),
        })
        self._placements: tuple[Placement, ...] = ()

    def _observation(self) -> dict:
        w = self.world
        d = w.data
        fingers = [d.qpos[w._jnt["finger_left"]], d.qpos[w._jnt["finger_right"]]]
        touch = [d.sensordata[a] for a in w._touch_adr]
        proprio = np.concatenate([w.hand_position(), np.abs(fingers), touch]).astype(np.float64)
        box = self._proprio_space
        proprio = np.clip(proprio, box.low, box.high)
        return {"image": w.render(self.image_shape), "proprio": proprio}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Put ``n_objects`` random objects on the table; returns (observation, info)."""
        super().reset(seed=seed)
        rng = self.np_random
        kinds = rng.choice(len(ALL_OBJECTS), size=self.n_objects, replace=False)
        self._placements = tuple(
            Placement(ALL_OBJECTS[int(k)], x + rng.normal(0, 0.01), y + rng.normal(0, 0.01), float(rng.normal(0, 0.25)))
            for k, (x, y) in zip(kinds, SLOTS, strict=False)
        )
        self.world.reset(self._placements, rng)
        return self._observation(), {"objects": [str(p.obj) for p in self._placements]}

    def step(self, action: dict):
        """Do ``action`` (an action and an object index) in the physics world; returns the Gymnasium 5-tuple.

        Raises
        ------
        RuntimeError
            Before :meth:`reset`.
        """
        if not self._placements:
            raise RuntimeError("call reset() before step()")
        a = ACTIONS[int(action["action"])]
        target = int(action["object"])
        z = np.clip(np.asarray(action["params"], dtype=float), -3.0, 3.0)
        params = {}
        for i, (name, (mean, sd)) in enumerate(PARAMETERS[a].items()):
            params[name] = max(mean + sd * float(z[i]), _MIN.get(name, -np.inf))
        ep = self.world.run(a, self._placements, target, rng=self.np_random, params=params)
        out = outcome(ep)
        reward = 1.0 if out.concept == self.goal else 0.0
        info = {"event": out.event, "effect": out.concept, "travel": out.travel, "rise": out.rise,
                "contact": out.contact, "object": str(self._placements[target].obj), "action": a}
        return self._observation(), reward, True, False, info

    def render(self):
        """The camera image (``rgb_array`` mode), else ``None``."""
        if self.render_mode == "rgb_array":
            return self.world.render()
        return None

    def close(self) -> None:
        """Release the physics world."""
        self.world.close()


#: ``gymnasium.make("langboot/Tabletop-v0")`` after importing this module.
ENV_ID = "langboot/Tabletop-v0"
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="langboot.world.physics.gym_env:TabletopEnv", max_episode_steps=1)
