"""The physics world as Gymnasium environments, for users' own agents.

Two environments share the tabletop, the observation and the action:

``langboot/Tabletop-v0`` (:class:`TabletopEnv`)
    A contextual bandit: :meth:`~TabletopEnv.reset` puts ``n_objects`` random objects on
    the table; one :meth:`~TabletopEnv.step` executes one action on one object and ends
    the episode (``terminated``). The reward is 1 when the effect ``goal`` (e.g.
    ``"rolls"``) happened to the object acted on.
``langboot/TabletopInstruction-v0`` (:class:`TabletopInstructionEnv`)
    Verbal requests: each episode is one table and ``n_requests`` instructions generated
    from the lexicon (:func:`random_instruction`), given one at a time as text in the
    observation. The reward of a step is 1 when the object acted on fits the
    instruction's words, the action its verb (if it has one) and the effect that really
    happened (:func:`~langboot.world.physics.outcome.outcome`) is one the instruction's
    effect words ask for (:func:`parse_instruction`). The episode ends (``terminated``)
    after the last request; it is never truncated. Which requests are possible comes
    from the ``rules`` it is given (the measured physics: the registration in
    :mod:`langboot.experiments.gym_agents`).

After every action the experimenter puts the objects back where they were; perturbed
masses, frictions and lighting are drawn anew for each action (``np_random``).

Observation (``Dict``)
    ``image``: the head camera, ``(h, w, 3)`` uint8.
    ``proprio``: :meth:`~langboot.world.physics.world.PhysicsWorld.proprioception`: the
    hand's position (x, y, z, m), the finger openings (left, right, m) and the two touch
    sensors (N), float64 ``(7,)``.
    Instruction environment only: ``instruction`` (``Text``, the lexicon's characters;
    empty after the last request) and ``objects``: ``MultiDiscrete``, one row (colour,
    shape, size) per object on the table, indices into
    :data:`~langboot.world.rules.COLORS`, :data:`~langboot.world.rules.SHAPES` and
    :data:`~langboot.world.rules.SIZES` (what the robot's object perception reports).
Action (``Dict``)
    ``action``: ``Discrete(3)`` ({actions}); ``object``: ``Discrete(n_objects)``;
    ``params``: ``Box(-3, 3, ({n_params},))``, each action parameter in standard deviations
    from its nominal value (:data:`~langboot.world.physics.controllers.PARAMETERS`). An
    action reads the leading entries, in this order, and ignores the rest:

{param_table}
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from langboot.data import tokenize
from langboot.data.lexicon import (
    COLOR_WORDS,
    CONCEPTS,
    EFFECT_PHRASES,
    INFLECTIONS,
    NOUNS,
    SIZE_WORDS,
    VERBS,
    WORD_ACTION,
    WORD_COLORS,
    WORD_EFFECTS,
    WORD_SHAPE,
    WORD_SIZES,
    is_usual,
)
from langboot.data.vocabulary import PAPER_VOCABULARY
from langboot.world.physics.controllers import ACTIONS, PARAMETERS, parameters_at
from langboot.world.physics.errors import PhysicsUnavailableError
from langboot.world.physics.objects import ALL_OBJECTS, PhysicalObject
from langboot.world.physics.outcome import outcome
from langboot.world.physics.world import CameraSettings, PhysicsWorld, Placement
from langboot.world.rules import COLORS, POSSIBLE, SHAPES, SIZES, WorldRules

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised without the extra
    raise PhysicsUnavailableError("the gymnasium package") from exc

#: Slots of the objects on the table (x, y), metres.
SLOTS = ((-0.15, 0.05), (0.15, 0.05), (0.0, 0.2), (-0.2, 0.2), (0.2, 0.2))
#: The parameters each action reads from ``params``, in order.
PARAM_NAMES: Mapping[str, tuple[str, ...]] = {a: tuple(PARAMETERS[a]) for a in ACTIONS}
#: Length of ``params``: the most parameters any action has.
N_PARAMS = max(len(p) for p in PARAM_NAMES.values())
GOALS = CONCEPTS

__doc__ = (__doc__ or "").format(
    actions=", ".join(f"{i}: {a}" for i, a in enumerate(ACTIONS)), n_params=N_PARAMS,
    param_table="\n".join(f"    - {a}: " + ", ".join(f"{i} {n}" for i, n in enumerate(PARAM_NAMES[a]))
                          for a in ACTIONS))


def _env_error(env: str, what: str, expected: str, got) -> ValueError:
    return ValueError(f"the {what} of {env} must be {expected}; got {got!r} instead")


class _TabletopBase(gym.Env):
    """What both environments share: the world, the spaces of the action and the observation."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, n_objects: int, image_shape: tuple[int, int], render_mode: str | None, scene) -> None:
        name = type(self).__name__
        if not (isinstance(n_objects, int | np.integer) and 1 <= n_objects <= len(SLOTS)):
            raise _env_error(name, "parameter n_objects", f"an integer in 1..{len(SLOTS)}", n_objects)
        if render_mode not in (None, "rgb_array"):
            raise _env_error(name, "parameter render_mode", "'rgb_array' or None", render_mode)
        if len(image_shape) != 2 or min(image_shape) < 1:
            raise _env_error(name, "parameter image_shape", "(height, width) in pixels", image_shape)
        self.n_objects = int(n_objects)
        self.render_mode = render_mode
        self.image_shape: tuple[int, int] = (int(image_shape[0]), int(image_shape[1]))
        self.world = PhysicsWorld(scene, camera=True, camera_settings=CameraSettings(track=(30, 40)))
        h, w = self.image_shape
        self._proprio_space = spaces.Box(np.array([-1.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0]),
                                         np.array([1.0, 1.0, 1.5, 0.1, 0.1, 1e4, 1e4]), dtype=np.float64)
        self._obs_spaces: dict[str, spaces.Space] = {
            "image": spaces.Box(0, 255, (h, w, 3), dtype=np.uint8),
            "proprio": self._proprio_space,
        }
        self.action_space = spaces.Dict({
            "action": spaces.Discrete(len(ACTIONS)),
            "object": spaces.Discrete(self.n_objects),
            "params": spaces.Box(-3.0, 3.0, (N_PARAMS,), dtype=np.float64),
        })
        self._placements: tuple[Placement, ...] = ()

    def _new_table(self) -> None:
        rng = self.np_random
        kinds = rng.choice(len(ALL_OBJECTS), size=self.n_objects, replace=False)
        self._placements = tuple(
            Placement(ALL_OBJECTS[int(k)], x + rng.normal(0, 0.01), y + rng.normal(0, 0.01), float(rng.normal(0, 0.25)))
            for k, (x, y) in zip(kinds, SLOTS, strict=False)
        )
        self.world.reset(self._placements, rng)

    @property
    def table(self) -> tuple[PhysicalObject, ...]:
        """The objects on the table, in the order of the ``object`` index (empty before reset)."""
        return tuple(p.obj for p in self._placements)

    def _sensed(self) -> dict:
        proprio = np.clip(self.world.proprioception(), self._proprio_space.low, self._proprio_space.high)
        return {"image": self.world.render(self.image_shape), "proprio": proprio}

    def _decode(self, action: Mapping) -> tuple[str, int, dict[str, float]]:
        """The action's name, the object index and the parameters in physical units."""
        name = type(self).__name__
        if not self._placements:
            raise RuntimeError(f"call reset() before step() on {name}")
        try:
            a_idx, target, z = action["action"], action["object"], action["params"]
        except (KeyError, TypeError):
            raise _env_error(name, "action", "a dict with keys 'action', 'object' and 'params'", action) from None
        if not (np.ndim(a_idx) == 0 and float(a_idx) == int(a_idx) and 0 <= int(a_idx) < len(ACTIONS)):
            raise _env_error(name, "action index action['action']",
                             f"an integer in 0..{len(ACTIONS) - 1} ({', '.join(ACTIONS)})", a_idx)
        if not (np.ndim(target) == 0 and float(target) == int(target) and 0 <= int(target) < self.n_objects):
            raise _env_error(name, "object index action['object']",
                             f"an integer in 0..{self.n_objects - 1} (the {self.n_objects} objects on the table)",
                             target)
        z = np.asarray(z, dtype=float)
        if z.shape != (N_PARAMS,) or not np.isfinite(z).all():
            raise _env_error(name, "parameters action['params']", f"{N_PARAMS} finite numbers", z.tolist())
        a = ACTIONS[int(a_idx)]
        return a, int(target), parameters_at(a, np.clip(z, -3.0, 3.0))

    def _execute(self, action: Mapping) -> tuple[str, int, dict]:
        a, target, params = self._decode(action)
        ep = self.world.run(a, self._placements, target, rng=self.np_random, params=params)
        out = outcome(ep)
        info = {"event": out.event, "effect": out.concept, "travel": out.travel, "rise": out.rise,
                "contact": out.contact, "object": str(self._placements[target].obj), "action": a}
        return a, target, info

    def render(self):
        """The camera image (``rgb_array`` mode), else ``None``."""
        if self.render_mode == "rgb_array":
            return self.world.render()
        return None

    def close(self) -> None:
        """Release the physics world."""
        self.world.close()


class TabletopEnv(_TabletopBase):
    """One scene and one action per episode (see the module docstring).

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

    def __init__(self, n_objects: int = 3, goal: str = "rolls", image_shape: tuple[int, int] = (60, 80),
                 render_mode: str | None = None, scene=None) -> None:
        if goal not in GOALS:
            raise _env_error("TabletopEnv", "parameter goal", "one of " + ", ".join(GOALS), goal)
        super().__init__(n_objects, image_shape, render_mode, scene)
        self.goal = goal
        self.observation_space = spaces.Dict(self._obs_spaces)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Put ``n_objects`` random objects on the table; returns (observation, info)."""
        super().reset(seed=seed)
        self._new_table()
        return self._sensed(), {"objects": [str(o) for o in self.table]}

    def step(self, action: Mapping):
        """Do ``action`` in the physics world; returns the Gymnasium 5-tuple (always terminated).

        Raises
        ------
        RuntimeError
            Before :meth:`reset`.
        ValueError
            When the action index, the object index or the parameters are out of range.
        """
        _, _, info = self._execute(action)
        reward = 1.0 if info["effect"] == self.goal else 0.0
        return self._sensed(), reward, True, False, info


# -- verbal requests -------------------------------------------------------------------

#: Characters of the instructions: those of the vocabulary's words and the space.
CHARSET: str = "".join(sorted(set("".join(PAPER_VOCABULARY)) | {" "}))


@dataclass(frozen=True)
class Request:
    """What an instruction asks for, read from its words (:func:`parse_instruction`).

    Each field holds the node values the words allow (every value when no word names
    the node).
    """

    text: str
    actions: frozenset[str]
    colors: frozenset[str]
    shapes: frozenset[str]
    sizes: frozenset[str]
    concepts: frozenset[str]

    def fits(self, action: str, obj: PhysicalObject) -> bool:
        """Whether acting with ``action`` on ``obj`` is what the words say (effect aside)."""
        return (action in self.actions and obj.color in self.colors and obj.shape in self.shapes
                and obj.size in self.sizes)

    def satisfied(self, action: str, obj: PhysicalObject, effect: str) -> bool:
        """Whether ``action`` on ``obj`` with the effect ``effect`` fulfils the request."""
        return self.fits(action, obj) and effect in self.concepts

    def possible(self, table: Sequence[PhysicalObject], rules: WorldRules) -> bool:
        """Whether some object on ``table`` and some allowed action make a requested effect
        possible under ``rules`` (:meth:`~langboot.world.rules.WorldRules.possible`)."""
        return any(self.fits(a, o) and rules.possible(a, o.shape, o.size, c)
                   for o in table for a in ACTIONS for c in self.concepts)


def parse_instruction(text: str) -> Request:
    """The request of an instruction: the values its verb, object and effect words allow.

    Words of one node together allow each of their values ("green" both greens); a node
    no word names allows every value (medium objects have no size word); an instruction
    without effect words asks for no effect.

    Examples
    --------
    >>> r = parse_instruction("taps the green ball and the ball rolls")
    >>> sorted(r.actions), sorted(r.colors), sorted(r.shapes), sorted(r.concepts)
    (['tap'], ['green1', 'green2'], ['circle'], ['rolls'])
    """
    words = tokenize(text)

    def allowed(table: Mapping, every: Sequence[str]) -> frozenset[str]:
        found: set[str] = set()
        for w in words:
            if w in table:
                v = table[w]
                found |= {v} if isinstance(v, str) else set(v)
        return frozenset(found) if found else frozenset(every)

    concepts: set[str] = set()
    for w in words:
        concepts |= WORD_EFFECTS.get(w, frozenset())
    return Request(text, allowed(WORD_ACTION, ACTIONS), allowed(WORD_COLORS, COLORS), allowed(WORD_SHAPE, SHAPES),
                   allowed(WORD_SIZES, SIZES), frozenset(concepts))


def possible_requests(table: Sequence[PhysicalObject], rules: WorldRules) -> list[tuple[int, str, str]]:
    """Every (object index, action, effect concept) on ``table`` that ``rules`` make possible
    (:meth:`~langboot.world.rules.WorldRules.possible`, one query per action, shape and size)."""
    probs: dict[tuple[str, str, str], Mapping[str, float]] = {}
    out: list[tuple[int, str, str]] = []
    for i, o in enumerate(table):
        for a in ACTIONS:
            key = (a, o.shape, o.size)
            if key not in probs:
                probs[key] = rules.concept_probabilities(*key)
            out.extend((i, a, c) for c in CONCEPTS if probs[key][c] > POSSIBLE)
    return out


def random_instruction(table: Sequence[PhysicalObject], rules: WorldRules, rng: np.random.Generator) -> str:
    """A possible request on ``table``, in the words of the lexicon.

    The effect concept is drawn uniformly among those possible on the table, then an
    (object, action) that makes it possible; the object is named by one of its nouns,
    with its colour and size words each said half of the time (medium has no word);
    half of the instructions also name the action, in the describer's grammar
    ("pushes the yellow ball and the ball rolls"), the others only the effect ("the
    yellow ball rolls"). The effect is said by one of its phrases ("moves" asks for
    rising, rolling or sliding).

    Under any :class:`~langboot.world.rules.WorldRules` something is possible on a
    table: each (action, shape, size) brings one of the five concepts with probability
    at least 1/5, above :data:`~langboot.world.rules.POSSIBLE`.
    """
    cells = possible_requests(table, rules)
    concepts = sorted({c for _, _, c in cells}, key=CONCEPTS.index)
    concept = concepts[int(rng.integers(len(concepts)))]
    options = [(i, a) for i, a, c in cells if c == concept]
    i, action = options[int(rng.integers(len(options)))]
    obj = table[i]
    nouns = NOUNS[obj.shape]
    noun = nouns[int(rng.integers(len(nouns)))]
    adjectives = []
    size_word = SIZE_WORDS[obj.size]
    if size_word is not None and rng.random() < 0.5:
        adjectives.append(size_word)
    if rng.random() < 0.5:
        adjectives.append(COLOR_WORDS[obj.color])
    phrases = EFFECT_PHRASES[concept]
    phrase = " ".join(phrases[int(rng.integers(len(phrases)))])
    description = " ".join(["the", *adjectives, noun])
    if rng.random() < 0.5:
        verbs = VERBS[action]
        verb = INFLECTIONS[verbs[int(rng.integers(len(verbs)))]].present
        conj = "and" if is_usual(action, concept) else "but"
        return f"{verb} {description} {conj} the {noun} {phrase}"
    return f"{description} {phrase}"


def _longest_instruction() -> int:
    def longest(words) -> int:
        return max(len(w) for w in words)

    verb = longest(f.present for f in INFLECTIONS.values())
    size = longest(w for w in SIZE_WORDS.values() if w)
    color = longest(COLOR_WORDS.values())
    noun = longest(n for ns in NOUNS.values() for n in ns)
    phrase = longest(" ".join(p) for ps in EFFECT_PHRASES.values() for p in ps)
    return len(f"{'x' * verb} the {'x' * size} {'x' * color} {'x' * noun} but the {'x' * noun} {'x' * phrase}")


#: The longest instruction :func:`random_instruction` can say.
MAX_INSTRUCTION_LENGTH = _longest_instruction()


class TabletopInstructionEnv(_TabletopBase):
    """Several verbal requests on one table per episode (see the module docstring).

    Parameters
    ----------
    rules : WorldRules
        Which effects each action can have on each shape and size: requests are drawn
        among the possible ones (:func:`random_instruction`). For the physics world the
        measured ones: :func:`langboot.experiments.physics.physics_rules`.
    n_objects : int
        Objects on the table (1-5), drawn without repetition from the 24 kinds.
    n_requests : int
        Instructions per episode.
    image_shape : (h, w)
        Camera resolution of the observation.
    render_mode : {"rgb_array", None}
    scene : path-like, optional
        An MJCF scene file.
    """

    def __init__(self, rules: WorldRules, n_objects: int = 3, n_requests: int = 5,
                 image_shape: tuple[int, int] = (60, 80), render_mode: str | None = None, scene=None) -> None:
        if not isinstance(rules, WorldRules):
            raise _env_error("TabletopInstructionEnv", "parameter rules", "a WorldRules", rules)
        if not (isinstance(n_requests, int | np.integer) and n_requests >= 1):
            raise _env_error("TabletopInstructionEnv", "parameter n_requests", "an integer >= 1", n_requests)
        super().__init__(n_objects, image_shape, render_mode, scene)
        self.rules = rules
        self.n_requests = int(n_requests)
        self.observation_space = spaces.Dict({
            **self._obs_spaces,
            "instruction": spaces.Text(MAX_INSTRUCTION_LENGTH, min_length=0, charset=CHARSET),
            "objects": spaces.MultiDiscrete(np.tile([len(COLORS), len(SHAPES), len(SIZES)], (self.n_objects, 1))),
        })
        self._requests: tuple[str, ...] = ()
        self._k = 0

    @property
    def request(self) -> Request | None:
        """The request to fulfil now (None before reset and after the last one)."""
        if not self._requests or self._k >= len(self._requests):
            return None
        return parse_instruction(self._requests[self._k])

    def _observe(self) -> dict:
        obs = self._sensed()
        obs["instruction"] = self._requests[self._k] if self._k < len(self._requests) else ""
        obs["objects"] = np.array([[COLORS.index(o.color), SHAPES.index(o.shape), SIZES.index(o.size)]
                                   for o in self.table], dtype=np.int64)
        return obs

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A new table and ``n_requests`` requests; returns (observation, info)."""
        super().reset(seed=seed)
        self._new_table()
        table = self.table
        self._requests = tuple(random_instruction(table, self.rules, self.np_random) for _ in range(self.n_requests))
        self._k = 0
        return self._observe(), {"objects": [str(o) for o in table], "request": 0}

    def step(self, action: Mapping):
        """Act on the current request; returns the Gymnasium 5-tuple.

        ``info`` holds what happened (``event``, ``effect``, ...), the instruction and
        ``fits`` (the action and object fit the words, whatever the effect).

        Raises
        ------
        RuntimeError
            Before :meth:`reset` or after the last request.
        ValueError
            When the action index, the object index or the parameters are out of range.
        """
        if self._placements and self._k >= len(self._requests):
            raise RuntimeError("the episode has ended (every request was acted on): call reset()")
        a, target, info = self._execute(action)
        req = parse_instruction(self._requests[self._k]) if self._requests else None
        assert req is not None
        obj = self._placements[target].obj
        reward = 1.0 if req.satisfied(a, obj, info["effect"]) else 0.0
        info.update(instruction=req.text, requested=sorted(req.concepts), fits=req.fits(a, obj), request=self._k)
        self._k += 1
        # The experimenter puts the objects back for the next request.
        self.world.reset(self._placements, self.np_random)
        terminated = self._k == len(self._requests)
        return self._observe(), reward, terminated, False, info


#: ``gymnasium.make("langboot/Tabletop-v0")`` after importing this module (no time limit:
#: the episode ends by itself, ``terminated``, after its one action).
ENV_ID = "langboot/Tabletop-v0"
if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="langboot.world.physics.gym_env:TabletopEnv")
