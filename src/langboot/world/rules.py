"""The simulated world's rules: what each action does to each kind of object.

These rules were written after studying the 254 manipulation experiments of the
paper's robot (the authors' ``config/affdata.txt``); they restate, in our own terms
and with our own probabilities, the regularities those experiments show. No data of
the authors is stored here.

What the robot sees after an action is summarised by four effect variables (paper
Table I): the object's velocity (``ObjVel``), the object's velocity relative to the
hand (``ObjHandVel``), the hand's velocity (``HandVel``) and the duration of the
hand-object contact (``Contact``). Each experiment ends in one *event*:

=========  ======  =====================================================================
event      action  what happens, and what the robot measures
=========  ======  =====================================================================
lift       grasp   the hand closes on the object and lifts it: the object moves with the
                   hand (object velocity medium, small velocity relative to the hand),
                   long contact. Works on small and medium balls, often on boxes, never
                   on big balls (they do not fit the hand).
drop       grasp   the object is lifted but slips out and falls: object velocity medium,
                   object and hand part (relative velocity medium or slow), short contact.
miss       grasp   the hand closes on nothing: the object stays (slow), the hand moves
                   away from it (relative medium), short contact.
roll_fast  tap     a ball is hit and rolls away fast (fast, relative fast).
roll       tap     a ball rolls off slowly (medium, relative mostly medium).
slide      tap     a box slides (medium, moving little relative to the pushing hand).
stay       tap     the object does not move (slow, slow): big boxes are too heavy to push
                   and a big ball often just wobbles.
rest       touch   touching leaves any object still, with long contact.
=========  ======  =====================================================================

The hand moves fast when grasping (it reaches, closes and lifts) and slowly when
tapping or touching. On top of the events, every effect reading is replaced, with a
small probability (``reading_noise``), by another value of its variable: a sensor
glitch, so that some descriptions contradict what the action usually does and the
data holds the kind of ambiguity real perception has.

The verbal *effect concept* of an experiment (what a describer says happened) is a
function of the action, the shape and the effect readings, :func:`effect_concept`;
:data:`USUAL_EFFECT` says which concepts each action usually brings (anything else is
reported with "but", docs/method.md#descriptions).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from langboot.data.lexicon import CONCEPTS, effect_concept
from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES

ACTIONS: tuple[str, ...] = PAPER_AFFORDANCE_VALUES["Action"]
COLORS: tuple[str, ...] = PAPER_AFFORDANCE_VALUES["Color"]
SHAPES: tuple[str, ...] = PAPER_AFFORDANCE_VALUES["Shape"]
SIZES: tuple[str, ...] = PAPER_AFFORDANCE_VALUES["Size"]
EFFECT_NODES: tuple[str, ...] = ("ObjVel", "ObjHandVel", "HandVel", "Contact")
EFFECT_VALUES: dict[str, tuple[str, ...]] = {n: PAPER_AFFORDANCE_VALUES[n] for n in EFFECT_NODES}

def _frozen(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


@dataclass(frozen=True)
class Event:
    """One way an experiment can end: the action and the distribution of its readings.

    Parameters
    ----------
    name : str
        Short name (``"lift"``, ``"roll_fast"``, ...).
    action : str
        The action that can end in this event.
    readings : mapping of effect node -> mapping of value -> probability
        The distribution of each effect variable in this event (independent given the
        event); probabilities of each node sum to 1.
    """

    name: str
    action: str
    readings: Mapping[str, Mapping[str, float]]

    def __post_init__(self) -> None:
        readings = {}
        for node in EFFECT_NODES:
            dist = dict(self.readings[node])
            unknown = set(dist) - set(EFFECT_VALUES[node])
            if unknown:
                raise ValueError(f"event {self.name!r}: unknown values {sorted(unknown)} of {node}")
            if not np.isclose(sum(dist.values()), 1.0):
                raise ValueError(f"event {self.name!r}: probabilities of {node} sum to {sum(dist.values())}")
            readings[node] = _frozen(dist)
        object.__setattr__(self, "readings", _frozen(readings))

    def distribution(self, node: str) -> np.ndarray:
        """Probabilities of the values of ``node`` (in schema order), shape (n_values,)."""
        return np.array([self.readings[node].get(v, 0.0) for v in EFFECT_VALUES[node]])


def _event(name: str, action: str, obj_vel: dict, obj_hand_vel: dict, hand_vel: str, contact: str) -> Event:
    return Event(name, action, {
        "ObjVel": obj_vel, "ObjHandVel": obj_hand_vel, "HandVel": {hand_vel: 1.0}, "Contact": {contact: 1.0},
    })


EVENTS: Mapping[str, Event] = _frozen({e.name: e for e in (
    _event("lift", "grasp", {"medium": 0.9, "fast": 0.05, "slow": 0.05}, {"slow": 0.85, "medium": 0.15},
           "fast", "long"),
    _event("drop", "grasp", {"medium": 1.0}, {"medium": 0.5, "slow": 0.5}, "fast", "short"),
    _event("miss", "grasp", {"slow": 1.0}, {"medium": 1.0}, "fast", "short"),
    _event("roll_fast", "tap", {"fast": 1.0}, {"fast": 0.85, "medium": 0.15}, "slow", "short"),
    _event("roll", "tap", {"medium": 1.0}, {"medium": 0.6, "slow": 0.3, "fast": 0.1}, "slow", "short"),
    _event("slide", "tap", {"medium": 1.0}, {"slow": 0.9, "medium": 0.1}, "slow", "short"),
    _event("stay", "tap", {"slow": 1.0}, {"slow": 1.0}, "slow", "short"),
    _event("rest", "touch", {"slow": 1.0}, {"slow": 1.0}, "slow", "long"),
)})

#: P(event | action, shape, size). Keys: (action, shape, size) -> {event: probability}.
EVENT_PROBABILITIES: Mapping[tuple[str, str, str], Mapping[str, float]] = _frozen({
    # Grasping: balls of small and medium size fit the hand; a big ball never does
    # (the fingers slip: it stays or is lifted a bit and falls). Boxes are harder to
    # hold the bigger they are.
    ("grasp", "circle", "small"): {"lift": 0.85, "miss": 0.10, "drop": 0.05},
    ("grasp", "circle", "medium"): {"lift": 0.95, "miss": 0.02, "drop": 0.03},
    ("grasp", "circle", "big"): {"lift": 0.0, "miss": 0.45, "drop": 0.55},
    ("grasp", "box", "small"): {"lift": 0.70, "miss": 0.20, "drop": 0.10},
    ("grasp", "box", "medium"): {"lift": 0.45, "miss": 0.35, "drop": 0.20},
    ("grasp", "box", "big"): {"lift": 0.30, "miss": 0.40, "drop": 0.30},
    # Tapping: balls roll (small and medium ones often fast), boxes slide; big boxes
    # are too heavy to move and big balls often just wobble.
    ("tap", "circle", "small"): {"roll_fast": 0.55, "roll": 0.40, "stay": 0.05},
    ("tap", "circle", "medium"): {"roll_fast": 0.50, "roll": 0.30, "stay": 0.20},
    ("tap", "circle", "big"): {"roll_fast": 0.10, "roll": 0.40, "stay": 0.50},
    ("tap", "box", "small"): {"slide": 0.60, "stay": 0.40},
    ("tap", "box", "medium"): {"slide": 0.55, "stay": 0.45},
    ("tap", "box", "big"): {"slide": 0.0, "stay": 1.0},
    # Touching never moves anything.
    **{("touch", shape, size): {"rest": 1.0} for shape in SHAPES for size in SIZES},
})

#: An effect is *possible* for (action, shape, size) when its probability under the
#: rules (without sensor glitches) exceeds this; used for the instructions' ground truth.
POSSIBLE = 0.05


@dataclass(frozen=True)
class WorldObject:
    """An object the robot can act on."""

    color: str
    shape: str
    size: str

    def __post_init__(self) -> None:
        for name, value, known in (("color", self.color, COLORS), ("shape", self.shape, SHAPES),
                                   ("size", self.size, SIZES)):
            if value not in known:
                raise ValueError(
                    f"the parameter {name} of {type(self).__name__} must be one of {', '.join(known)}; "
                    f"got {value!r} instead"
                )

    def features(self) -> dict[str, str]:
        """The object's features F_o as ``{"Color": ..., "Shape": ..., "Size": ...}``."""
        return {"Color": self.color, "Shape": self.shape, "Size": self.size}

    def __str__(self) -> str:
        return f"{self.size} {self.color} {'ball' if self.shape == 'circle' else 'box'}"


#: The default set of objects on the robot's table (our own choice: every colour, both
#: shapes and all sizes occur, not every combination).
DEFAULT_OBJECTS: tuple[WorldObject, ...] = tuple(WorldObject(*o) for o in (
    ("yellow", "circle", "small"), ("yellow", "circle", "medium"), ("yellow", "circle", "big"),
    ("yellow", "box", "big"),
    ("green2", "circle", "small"), ("green2", "circle", "medium"), ("green2", "box", "small"),
    ("green2", "box", "medium"), ("green2", "box", "big"),
    ("green1", "box", "small"), ("green1", "box", "medium"), ("green1", "circle", "medium"),
    ("blue", "circle", "medium"), ("blue", "box", "small"),
))

#: How often the experimenter has the robot grasp, tap or touch.
DEFAULT_ACTION_PROBABILITIES: Mapping[str, float] = _frozen({"grasp": 0.42, "tap": 0.42, "touch": 0.16})


@dataclass(frozen=True)
class WorldRules:
    """The rules of one simulated world (defaults: the rules documented above).

    Parameters
    ----------
    objects : tuple of WorldObject
        The objects the experimenter puts in front of the robot (uniformly chosen).
    action_probabilities : mapping
        Probability of each action in an experiment.
    reading_noise : float
        Probability that each effect reading is replaced by another value of its
        variable, uniformly chosen (a sensor glitch).
    event_probabilities_table : mapping, optional
        P(event | action, shape, size) keyed by (action, shape, size); default
        :data:`EVENT_PROBABILITIES`.
    """

    objects: tuple[WorldObject, ...] = DEFAULT_OBJECTS
    action_probabilities: Mapping[str, float] = field(default_factory=lambda: DEFAULT_ACTION_PROBABILITIES)
    reading_noise: float = 0.02
    event_probabilities_table: Mapping[tuple[str, str, str], Mapping[str, float]] = field(
        default_factory=lambda: EVENT_PROBABILITIES
    )

    def __post_init__(self) -> None:
        table = {tuple(k): dict(v) for k, v in self.event_probabilities_table.items()}
        for a in ACTIONS:
            for s in SHAPES:
                for z in SIZES:
                    probs = table.get((a, s, z))
                    if probs is None:
                        raise ValueError(
                            f"the parameter event_probabilities_table of WorldRules must cover every "
                            f"(action, shape, size); ({a!r}, {s!r}, {z!r}) is missing"
                        )
                    bad = [e for e in probs if e not in EVENTS or EVENTS[e].action != a]
                    if bad or not np.isclose(sum(probs.values()), 1.0) or min(probs.values()) < 0:
                        raise ValueError(
                            f"the parameter event_probabilities_table of WorldRules must give, for "
                            f"({a!r}, {s!r}, {z!r}), probabilities of events of {a!r} summing to 1; "
                            f"got {probs} instead"
                        )
        object.__setattr__(self, "event_probabilities_table", _frozen(table))
        if not self.objects:
            raise ValueError("the parameter objects of WorldRules must hold at least one object; got none")
        objects = tuple(self.objects)
        for o in objects:
            if not isinstance(o, WorldObject):
                raise TypeError(f"the parameter objects of WorldRules must hold WorldObject; got {o!r}")
        object.__setattr__(self, "objects", objects)
        probs = dict(self.action_probabilities)
        unknown = set(probs) - set(ACTIONS)
        if unknown:
            raise ValueError(
                f"the parameter action_probabilities of WorldRules must have keys among "
                f"{', '.join(ACTIONS)}; got {sorted(unknown)} instead"
            )
        p = np.array([probs.get(a, 0.0) for a in ACTIONS], dtype=float)
        if (p < 0).any() or not np.isclose(p.sum(), 1.0):
            raise ValueError(
                f"the parameter action_probabilities of WorldRules must be non-negative and sum "
                f"to 1; got {probs} instead"
            )
        object.__setattr__(self, "action_probabilities", _frozen(dict(zip(ACTIONS, p.tolist(), strict=True))))
        if not 0.0 <= self.reading_noise < 1.0:
            raise ValueError(
                f"the parameter reading_noise of WorldRules must be in [0, 1); got {self.reading_noise!r} instead"
            )

    # -- exact probabilities -------------------------------------------------------
    def noise_matrix(self, node: str) -> np.ndarray:
        """M[i, j] = P(reading j | true value i) of the sensor glitches of ``node``."""
        r = len(EFFECT_VALUES[node])
        eps = self.reading_noise
        m = np.full((r, r), eps / (r - 1))
        np.fill_diagonal(m, 1.0 - eps)
        return m

    def event_probabilities(self, action: str, shape: str, size: str) -> dict[str, float]:
        """P(event | action, shape, size), events with probability 0 left out."""
        return {e: p for e, p in self.event_probabilities_table[(action, shape, size)].items() if p > 0}

    def effect_distribution(self, action: str, shape: str, size: str, *, noisy: bool = True) -> np.ndarray:
        """Joint distribution of the four effect readings given action and object.

        Returns
        -------
        ndarray of shape (3, 3, 2, 2)
            Indexed by the values of ObjVel, ObjHandVel, HandVel, Contact (schema order).
        """
        total = np.zeros(tuple(len(EFFECT_VALUES[n]) for n in EFFECT_NODES))
        for name, p in self.event_probabilities(action, shape, size).items():
            ev = EVENTS[name]
            factors = []
            for node in EFFECT_NODES:
                d = ev.distribution(node)
                factors.append(d @ self.noise_matrix(node) if noisy else d)
            total += p * np.einsum("a,b,c,d->abcd", *factors)
        return total

    def concept_probabilities(self, action: str, shape: str, size: str, *, noisy: bool = False) -> dict[str, float]:
        """P(effect concept | action, shape, size) (by default without sensor glitches)."""
        dist = self.effect_distribution(action, shape, size, noisy=noisy)
        out = dict.fromkeys(CONCEPTS, 0.0)
        for idx in itertools.product(*(range(k) for k in dist.shape)):
            readings = {n: EFFECT_VALUES[n][i] for n, i in zip(EFFECT_NODES, idx, strict=True)}
            out[effect_concept(action, shape, readings)] += float(dist[idx])
        return out

    def possible(self, action: str, shape: str, size: str, concept: str) -> bool:
        """Whether ``concept`` can be brought about by ``action`` on such an object."""
        return self.concept_probabilities(action, shape, size)[concept] > POSSIBLE

    def object_probabilities(self) -> dict[WorldObject, float]:
        """P(object) of one experiment: uniform over :attr:`objects` (repeats count)."""
        out: dict[WorldObject, float] = {}
        for o in self.objects:
            out[o] = out.get(o, 0.0) + 1.0 / len(self.objects)
        return out

    def joint(self) -> tuple[tuple[str, ...], np.ndarray]:
        """The exact joint distribution of the 8 affordance nodes in one experiment.

        Returns
        -------
        names : tuple of str
            The affordance nodes, in schema order.
        p : ndarray of shape (3, 4, 2, 3, 3, 3, 2, 2)
            P(Action, Color, Shape, Size, ObjVel, ObjHandVel, HandVel, Contact).
        """
        names = ("Action", "Color", "Shape", "Size") + EFFECT_NODES
        p = np.zeros((len(ACTIONS), len(COLORS), len(SHAPES), len(SIZES))
                     + tuple(len(EFFECT_VALUES[n]) for n in EFFECT_NODES))
        for obj, po in self.object_probabilities().items():
            for a, action in enumerate(ACTIONS):
                pa = self.action_probabilities[action]
                if pa == 0:
                    continue
                idx = (a, COLORS.index(obj.color), SHAPES.index(obj.shape), SIZES.index(obj.size))
                p[idx] += pa * po * self.effect_distribution(action, obj.shape, obj.size)
        return names, p
