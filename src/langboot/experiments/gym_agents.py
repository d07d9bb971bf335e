"""Agents on the verbal-request environment, and their scores.

Importing this module registers ``langboot/TabletopInstruction-v0``:
:class:`~langboot.world.physics.gym_env.TabletopInstructionEnv` on the physics world's
measured effects (:func:`~langboot.experiments.physics.physics_rules`; the world package
cannot read them itself, it sits below experiments), so
``gymnasium.make("langboot.experiments.gym_agents:langboot/TabletopInstruction-v0")``
works without importing anything first.

Two agents, which differ only in how they choose (action, object):

* :class:`RandomAgent`: uniformly at random;
* :class:`ModelAgent`: the paper's method, the most probable pair under the learned
  model given the words and the objects on the table (eq. 2,
  :func:`langboot.tasks.follow_instruction`); a request the model finds impossible on
  the table (every pair has probability 0) gets a random choice, counted in
  ``refused``.

Both execute the chosen action with parameters drawn as the robot's own execution
varies (standard normal deviations, :data:`~langboot.world.physics.controllers.PARAMETERS`).
:func:`gym_scores` plays both on the same tables and requests (the same reset seeds).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from langboot.world.physics.controllers import ACTIONS
from langboot.world.rules import COLORS, SHAPES, SIZES

if TYPE_CHECKING:
    from langboot.bn.model import WordAffordanceModel

#: The verbal-request environment's id.
INSTRUCTION_ENV_ID = "langboot/TabletopInstruction-v0"


def make_instruction_env(**kwargs):
    """:class:`~langboot.world.physics.gym_env.TabletopInstructionEnv` on the measured physics
    (``kwargs`` go to the environment; ``rules`` defaults to :func:`physics_rules`)."""
    from langboot.experiments.physics import physics_rules
    from langboot.world.physics.gym_env import TabletopInstructionEnv

    kwargs.setdefault("rules", physics_rules())
    return TabletopInstructionEnv(**kwargs)


def _register() -> None:
    import gymnasium as gym

    import langboot.world.physics.gym_env  # noqa: F401  (registers Tabletop-v0 beside it)

    if INSTRUCTION_ENV_ID not in gym.registry:
        gym.register(id=INSTRUCTION_ENV_ID, entry_point="langboot.experiments.gym_agents:make_instruction_env")


def _params(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.clip(rng.standard_normal(n), -3.0, 3.0)


@dataclass
class RandomAgent:
    """Chooses the action and the object uniformly at random."""

    rng: np.random.Generator
    name: str = "random"
    refused: int = 0

    def act(self, observation: Mapping, action_space) -> dict:
        """The action for one observation of the environment."""
        n_objects = int(action_space["object"].n)
        return {"action": int(self.rng.integers(len(ACTIONS))), "object": int(self.rng.integers(n_objects)),
                "params": _params(self.rng, action_space["params"].shape[0])}


@dataclass
class ModelAgent:
    """Chooses with the learned model (paper eq. 2), see the module docstring.

    Parameters
    ----------
    model : WordAffordanceModel
        Fitted.
    rng : numpy.random.Generator
        Draws the execution parameters (and the choice when the model refuses).
    """

    model: WordAffordanceModel
    rng: np.random.Generator
    name: str = "learned model"
    refused: int = 0

    def act(self, observation: Mapping, action_space) -> dict:
        """The action for one observation of the environment."""
        from langboot.tasks import TableObject, follow_instruction

        table = [TableObject.from_mapping({"Color": COLORS[c], "Shape": SHAPES[s], "Size": SIZES[z]})
                 for c, s, z in np.asarray(observation["objects"])]
        r = follow_instruction(self.model, table, observation["instruction"])
        best = r.best
        params = _params(self.rng, action_space["params"].shape[0])
        if best is None:
            self.refused += 1
            return {"action": int(self.rng.integers(len(ACTIONS))), "object": int(self.rng.integers(len(table))),
                    "params": params}
        return {"action": ACTIONS.index(best.action), "object": best.object_index, "params": params}


@dataclass(frozen=True)
class AgentScore:
    """One agent's rewards.

    Attributes
    ----------
    agent : str
    rewards : ndarray of shape (n_episodes, n_requests)
    fits : ndarray of shape (n_episodes, n_requests), bool
        The chosen action and object fitted the words (whatever the effect).
    refused : int
        Requests the model found impossible (answered at random).
    """

    __json_properties__ = (("mean_reward", "mean"), "ci95", "fits_share", "episodes", "requests")

    agent: str
    rewards: np.ndarray = field(metadata={"json": False})
    fits: np.ndarray = field(metadata={"json": False})
    refused: int

    @property
    def fits_share(self) -> float:
        """The share of requests whose chosen action and object fitted the words."""
        return float(self.fits.mean())

    @property
    def episodes(self) -> int:
        """Episodes played."""
        return int(self.rewards.shape[0])

    @property
    def requests(self) -> int:
        """Requests answered in all."""
        return int(self.rewards.size)

    @property
    def episode_means(self) -> np.ndarray:
        """Mean reward of each episode, shape (n_episodes,)."""
        return self.rewards.mean(axis=1)

    @property
    def mean(self) -> float:
        """Mean reward per request."""
        return float(self.rewards.mean())

    @property
    def ci95(self) -> float:
        """Half width of the 95% confidence interval of :attr:`mean` (Student t over episodes)."""
        return _half_width(self.episode_means)



def _half_width(x: np.ndarray) -> float:
    from scipy.stats import t

    n = len(x)
    if n < 2:
        return math.nan
    return float(t.ppf(0.975, n - 1) * x.std(ddof=1) / math.sqrt(n))


@dataclass(frozen=True)
class GymScores:
    """Both agents on the same episodes (:func:`gym_scores`)."""

    __json_properties__ = ("env", ("difference", "paired_difference"), "per_seed")

    scores: tuple[AgentScore, ...] = field(metadata={"json": "agents"})
    seeds: tuple[int, ...]
    episodes_per_seed: int
    n_objects: int
    n_requests: int

    @property
    def env(self) -> str:
        """The Gymnasium id of the environment the agents were scored in."""
        return INSTRUCTION_ENV_ID

    @property
    def paired_difference(self) -> dict[str, float]:
        """:meth:`difference` as ``{"mean": ..., "ci95": ...}``."""
        diff, hw = self.difference()
        return {"mean": diff, "ci95": hw}

    def difference(self) -> tuple[float, float]:
        """Mean reward of the second agent minus the first, and the 95% half width of
        the paired difference (the agents faced the same tables and requests)."""
        a, b = self.scores[0], self.scores[1]
        d = b.episode_means - a.episode_means
        return float(d.mean()), _half_width(d)

    def per_seed(self) -> dict[str, dict[str, float]]:
        """Mean reward of each agent on each seed's episodes."""
        n = self.episodes_per_seed
        return {str(s): {a.agent: float(a.rewards[j * n:(j + 1) * n].mean()) for a in self.scores}
                for j, s in enumerate(self.seeds)}


def play(env, agent, reset_seeds: Sequence[int], *, progress: Callable[[], None] | None = None) -> AgentScore:
    """Run ``agent`` on one episode of ``env`` per reset seed."""
    rewards, fits = [], []
    for s in reset_seeds:
        obs, _ = env.reset(seed=int(s))
        row, fit_row = [], []
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(agent.act(obs, env.action_space))
            row.append(reward)
            fit_row.append(bool(info["fits"]))
            done = terminated or truncated
            if progress:
                progress()
        rewards.append(row)
        fits.append(fit_row)
    return AgentScore(agent.name, np.asarray(rewards, dtype=float), np.asarray(fits, dtype=bool), agent.refused)


def gym_scores(model: WordAffordanceModel, *, episodes: int = 20, seeds: Sequence[int] = (0,), n_objects: int = 3,
               n_requests: int = 5, image_shape: tuple[int, int] = (30, 40),
               progress: Callable[[], None] | None = None) -> GymScores:
    """The random agent and the learned model's agent on ``episodes`` episodes per seed.

    Episode ``e`` of seed ``s`` resets the environment with a seed drawn from
    ``SeedSequence(s)``; both agents play the same episodes (same tables and
    requests; the physics' own perturbations follow the actions chosen). Each agent's
    execution parameters come from its own stream of the same seed.

    Parameters
    ----------
    model : WordAffordanceModel
    episodes : int
        Episodes per seed.
    seeds : sequence of int
    n_objects, n_requests : int
        Of the environment.
    image_shape : (h, w)
        The observation's camera image (the agents do not look at it: small is fast).
    progress : callable, optional
        Called after every step.
    """
    if episodes < 1:
        raise ValueError(f"the parameter episodes of gym_scores must be >= 1; got {episodes!r} instead")
    if len(seeds) == 0:
        raise ValueError("the parameter seeds of gym_scores must name at least one seed; got none")
    reset_seeds: list[int] = []
    streams: list[tuple[np.random.SeedSequence, np.random.SeedSequence]] = []
    for s in seeds:
        sq_reset, sq_random, sq_model = np.random.SeedSequence(int(s)).spawn(3)
        reset_seeds.extend(int(x) for x in sq_reset.generate_state(episodes))
        streams.append((sq_random, sq_model))
    env = make_instruction_env(n_objects=n_objects, n_requests=n_requests, image_shape=image_shape)
    try:
        scores = []
        for k, make in enumerate((lambda rng: RandomAgent(rng), lambda rng: ModelAgent(model, rng))):
            parts = []
            for j in range(len(seeds)):
                agent = make(np.random.default_rng(streams[j][k]))
                parts.append(play(env, agent, reset_seeds[j * episodes:(j + 1) * episodes], progress=progress))
            scores.append(AgentScore(parts[0].agent, np.concatenate([p.rewards for p in parts]),
                                     np.concatenate([p.fits for p in parts]), sum(p.refused for p in parts)))
    finally:
        env.close()
    return GymScores(tuple(scores), tuple(int(s) for s in seeds), episodes, n_objects, n_requests)


_register()
