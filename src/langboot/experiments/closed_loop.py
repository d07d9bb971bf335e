"""The closed-loop benchmark: random tables, random requests, carried out in MuJoCo.

Requests are generated, never listed, so that nothing is tuned to them:
:func:`generate_requests` draws tables of 2-6 distinct objects and requests of five kinds
from the one lexicon (:mod:`langboot.data.lexicon`), about objects on the table or not:

* ``effect``: an effect and an object ("rolls the big ball", "the cube is sliding");
* ``effect only``: an effect alone ("rising");
* ``action``: an action and an object ("taps the yellow box");
* ``property``: an object alone ("the blue cube");
* ``imperative``: the words people use ("roll the ball", "pick up the small box", "make
  the cube slide"), when the lexicon knows them.

Each is labelled possible or impossible *on its table* from the measured effect
statistics of the physics world (:func:`langboot.experiments.physics.physics_rules`,
:func:`langboot.experiments.act.possible_on_table`), not from the model.
:func:`run_closed_loop` carries every request out with :func:`~langboot.experiments.act.act`
and :class:`ClosedLoopRates` gives the four rates of the benchmark.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from langboot.data.lexicon import COLOR_WORDS, EFFECT_PHRASES, INFLECTIONS, NOUNS, SIZE_WORDS, VERBS
from langboot.world.physics.objects import ALL_OBJECTS, PhysicalObject

KINDS = ("effect", "effect only", "action", "property", "imperative")
#: The effect concepts a request asks for, with how often (falls is rare in the world).
REQUESTED_CONCEPTS = ("rises", "rolls", "slides", "still", "falls")
#: Imperative phrasings of the effects and actions (base forms; "{o}" is the object phrase).
IMPERATIVE_EFFECTS = {
    "rises": ("lift {o}", "raise {o}", "pick up {o}"),
    "rolls": ("roll {o}", "make {o} roll"),
    "slides": ("slide {o}", "make {o} slide"),
    "still": ("leave {o} still",),
    "falls": ("make {o} fall", "drop {o}"),
}
IMPERATIVE_ACTIONS = {"grasp": ("grasp {o}", "pick {o} up"), "tap": ("tap {o}", "push {o}"),
                      "touch": ("touch {o}", "poke {o}")}


@dataclass(frozen=True)
class Request:
    """One generated request on its table, labelled from the measured physics."""

    text: str
    kind: str
    table: tuple[PhysicalObject, ...]
    possible: bool
    seed: int


def _object_phrase(rng: np.random.Generator, obj: PhysicalObject, *, need_word: bool = True) -> str:
    """Some of an object's words: [size] [colour] [noun]; at least one."""
    while True:
        words = []
        size = SIZE_WORDS[obj.size]
        if size is not None and rng.random() < 0.5:
            words.append(size)
        if rng.random() < 0.5:
            words.append(COLOR_WORDS[obj.color])
        if rng.random() < 0.8:
            nouns = NOUNS[obj.shape]
            words.append(nouns[int(rng.integers(len(nouns)))])
        if words or not need_word:
            return "the " + " ".join(words) if words else "it"


def _effect_phrase(rng: np.random.Generator, concept: str) -> tuple[str, ...]:
    phrases = [p for p in EFFECT_PHRASES[concept] if p[-1] != "moves" and p[-1] != "moving"]
    return phrases[int(rng.integers(len(phrases)))]


def random_table(rng: np.random.Generator, n_min: int = 2, n_max: int = 6) -> tuple[PhysicalObject, ...]:
    """``n_min``..``n_max`` distinct object kinds, in random order."""
    n = int(rng.integers(n_min, n_max + 1))
    return tuple(ALL_OBJECTS[int(i)] for i in rng.choice(len(ALL_OBJECTS), size=n, replace=False))


def generate_requests(n: int, *, seed: int = 0, rules=None, n_per_table: int = 6,
                      kinds: Sequence[str] = KINDS, knows_words: Callable[[str], bool] | None = None
                      ) -> tuple[Request, ...]:
    """``n`` random requests on random tables (see the module docstring).

    Parameters
    ----------
    n : int
    seed : int
    rules : WorldRules, optional
        The ground truth (default: the measured physics, ``physics_rules()``).
    n_per_table : int
        Requests asked on each table.
    kinds : sequence of str
        The kinds to draw from (uniformly).
    knows_words : callable(text) -> bool, optional
        Filters imperative requests to those the lexicon can read (default: all kept).
    """
    from langboot.experiments.act import possible_on_table
    from langboot.experiments.physics import physics_rules

    rules = physics_rules() if rules is None else rules
    for k in kinds:
        if k not in KINDS:
            raise ValueError(f"unknown request kind {k!r}; known: {', '.join(KINDS)}")
    rng = np.random.default_rng([seed, 17])
    out: list[Request] = []
    table = random_table(rng)
    while len(out) < n:
        if len(out) % n_per_table == 0 and out:
            table = random_table(rng)
        kind = kinds[int(rng.integers(len(kinds)))]
        # Most requests are about an object on the table; some about one that is not there.
        obj = table[int(rng.integers(len(table)))] if rng.random() < 0.7 else \
            ALL_OBJECTS[int(rng.integers(len(ALL_OBJECTS)))]
        concept = REQUESTED_CONCEPTS[int(rng.choice(len(REQUESTED_CONCEPTS), p=[0.26, 0.26, 0.26, 0.16, 0.06]))]
        o = _object_phrase(rng, obj)
        if kind == "effect":
            phrase = " ".join(_effect_phrase(rng, concept))
            text = f"{phrase} {o}" if rng.random() < 0.5 else f"{o} {phrase}"
        elif kind == "effect only":
            text = " ".join(_effect_phrase(rng, concept))
        elif kind == "action":
            action = ("grasp", "tap", "touch")[int(rng.integers(3))]
            verb = VERBS[action][int(rng.integers(2))]
            form = INFLECTIONS[verb][int(rng.integers(3))]
            text = f"{'is ' if form.endswith('ing') else ''}{form} {o}"
        elif kind == "property":
            text = o
        else:
            if rng.random() < 0.6:
                options = IMPERATIVE_EFFECTS[concept]
            else:
                options = IMPERATIVE_ACTIONS[("grasp", "tap", "touch")[int(rng.integers(3))]]
            text = options[int(rng.integers(len(options)))].format(o=o)
            if knows_words is not None and not knows_words(text):
                continue
        out.append(Request(text, kind, table, _possible(text, kind, table, rules, possible_on_table), seed))
    return tuple(out)


def _possible(text: str, kind: str, table, rules, possible_on_table) -> bool:
    from langboot.experiments.act import requested_effects

    if requested_effects(text):
        return possible_on_table(text, table, rules)
    # No effect asked: possible when some object on the table fits the object words.
    return possible_on_table(text + " moves", table, rules) or possible_on_table(text + " still", table, rules)


@dataclass(frozen=True)
class ClosedLoopRates:
    """The four rates of the benchmark (counts beside them).

    Attributes
    ----------
    achieved, n_effect_possible : int
        Possible requests that ask for an effect, and how many got it (within the attempts).
    refused_impossible, n_impossible : int
    refused_possible, n_possible : int
    perception_agrees, n_executed : int
        Executed actions whose perceived effect was the true one.
    """

    achieved: int
    n_effect_possible: int
    refused_impossible: int
    n_impossible: int
    refused_possible: int
    n_possible: int
    perception_agrees: int
    n_executed: int

    @staticmethod
    def _rate(k: int, n: int) -> float:
        return k / n if n else float("nan")

    @property
    def achieved_rate(self) -> float:
        """Share of possible effect requests whose effect happened."""
        return self._rate(self.achieved, self.n_effect_possible)

    @property
    def refused_impossible_rate(self) -> float:
        """Share of impossible requests refused."""
        return self._rate(self.refused_impossible, self.n_impossible)

    @property
    def refused_possible_rate(self) -> float:
        """Share of possible requests refused."""
        return self._rate(self.refused_possible, self.n_possible)

    @property
    def perception_rate(self) -> float:
        """Share of executed actions the robot perceived right."""
        return self._rate(self.perception_agrees, self.n_executed)


def rates(requests: Sequence[Request], results: Sequence) -> ClosedLoopRates:
    """The benchmark's rates for requests and their :class:`~langboot.experiments.act.ActResult`."""
    eff = [(q, r) for q, r in zip(requests, results, strict=True) if q.possible and r.requested]
    pos = [(q, r) for q, r in zip(requests, results, strict=True) if q.possible]
    imp = [(q, r) for q, r in zip(requests, results, strict=True) if not q.possible]
    attempts = [a for r in results for a in r.attempts]
    return ClosedLoopRates(
        achieved=sum(bool(r.achieved) for _, r in eff), n_effect_possible=len(eff),
        refused_impossible=sum(r.refused for _, r in imp), n_impossible=len(imp),
        refused_possible=sum(r.refused for _, r in pos), n_possible=len(pos),
        perception_agrees=sum(a.perceived_effect == a.true_effect for a in attempts
                              if a.perceived_effect is not None or a.true_effect is not None),
        n_executed=len(attempts),
    )


def run_closed_loop(model, requests: Sequence[Request], *, world, perceiver, attempts: int = 2,
                    progress: Callable[[int, int], None] | None = None) -> tuple:
    """Carry out every request; returns the :class:`~langboot.experiments.act.ActResult` of each.

    Each request's world noise has its own seed (from the request's seed and position),
    so the results do not depend on the order or the split of the run.
    """
    from langboot.experiments.act import act

    out = []
    for i, q in enumerate(requests):
        rng = np.random.default_rng([q.seed, i, 29])
        out.append(act(model, q.table, q.text, world=world, perceiver=perceiver, seed=rng, attempts=attempts))
        if progress:
            progress(i + 1, len(requests))
    return tuple(out)
