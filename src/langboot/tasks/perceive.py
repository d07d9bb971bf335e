"""Naming what the robot saw with its own learned words (docs/physics.md#naming).

After an action the robot has its percept as symbols of the network's nodes: the action
it executed, the object's features and the effect nodes' symbols (its X-means clusters of
what its camera and touch sensors recorded). :func:`name_effect` asks the learned model
which effect words a describer would use for that percept and maps them to an effect
concept with the lexicon (:data:`~langboot.data.lexicon.EFFECT_PHRASES`), instead of a
hand-written rule on the symbols.

How the words become a concept. A describer names a concept c with one of its phrases
(:data:`~langboot.data.lexicon.EFFECT_PHRASES`, each equally often) after the conjunction
"and" when c is what the action usually brings and "but" otherwise
(:func:`~langboot.data.lexicon.is_usual`). Some phrases are c's alone ("is still",
"rises"); others are shared ("moves" is said of rising, rolling and sliding objects) and
cannot tell the concepts apart. For a phrase p of c's alone, the words of p and c's
conjunction are all present in a description of the percept with probability

    P(words of p, conj(c) | e) = P(c | e) / n_c  (+ the chance that they come together otherwise)

with n_c the number of c's phrases. So the score of c is n_c times the mean of that
joint probability over c's own phrases, the scores are normalised over the concepts, and
the most probable concept is what the robot saw.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from langboot.bn.model import WordAffordanceModel
from langboot.data.lexicon import CONCEPTS, CONJUNCTIONS, EFFECT_PHRASES, EFFECT_WORDS, WORD_EFFECTS, is_usual


@dataclass(frozen=True)
class EffectNaming:
    """What the model says a describer would call an effect.

    Attributes
    ----------
    concept : str or None
        The most probable effect concept (one of :data:`~langboot.data.lexicon.CONCEPTS`);
        None when the evidence is impossible under the model or no concept has a phrase
        of its own in the vocabulary.
    concept_probabilities : mapping of concept -> float
        Normalised scores of every concept (module docstring); all 0 when ``concept`` is None.
    word_probabilities : mapping of word -> float
        p(w = 1 | evidence) for every effect word and conjunction in the vocabulary.
    evidence_probability : float
        p(evidence) under the model.
    """

    concept: str | None
    concept_probabilities: Mapping[str, float]
    word_probabilities: Mapping[str, float]
    evidence_probability: float



def _own_phrases(concept: str) -> tuple[tuple[str, ...], ...]:
    """The phrases of ``concept`` whose effect word means it alone."""
    return tuple(p for p in EFFECT_PHRASES[concept] if WORD_EFFECTS[p[-1]] == frozenset({concept}))


def name_effect(model: WordAffordanceModel, evidence: Mapping[str, str]) -> EffectNaming:
    """The effect concept a describer would name for a percept, by the learned model.

    Parameters
    ----------
    model : WordAffordanceModel
        Fitted on descriptions of experiences (its word nodes include the effect words).
    evidence : mapping of node -> value
        The percept: ``Action`` and any of the object features and effect nodes (value
        names of the model's schema), e.g. ``{"Action": "grasp", "Shape": "box",
        "ObjVel": "slow", "Contact": "long"}``.

    Returns
    -------
    EffectNaming

    Raises
    ------
    ValueError
        When ``evidence`` names no ``Action`` or names a word node.
    UnknownValueError
        When a node or value is not in the model's schema.

    Examples
    --------
    >>> from langboot.data import Dataset, Schema, Variable
    >>> schema = Schema((Variable("Action", "affordance", ("grasp", "tap")),
    ...                  Variable("ObjVel", "affordance", ("slow", "fast")),
    ...                  *(Variable.word(w) for w in ("and", "but", "is", "rises", "still"))))
    >>> rows = [[0, 1, 1, 0, 0, 1, 0]] * 30 + [[0, 0, 0, 1, 1, 0, 1]] * 30
    >>> model = WordAffordanceModel().fit(Dataset(schema, rows))
    >>> name_effect(model, {"Action": "grasp", "ObjVel": "fast"}).concept
    'rises'
    >>> name_effect(model, {"Action": "grasp", "ObjVel": "slow"}).concept
    'still'
    """
    schema = model.schema_
    vocab = set(model.vocabulary)
    if "Action" not in evidence:
        raise ValueError("the evidence of name_effect must give the Action executed")
    words_given = [n for n in evidence if n in vocab]
    if words_given:
        raise ValueError(f"the evidence of name_effect is a percept, not words; got word nodes {words_given}")
    action = str(evidence["Action"])
    base = {n: schema.encode(n, str(v)) for n, v in evidence.items()}
    # Queries: the evidence alone, each effect word alone, then each own phrase of each
    # concept with that concept's conjunction.
    single = [w for w in (*EFFECT_WORDS, *CONJUNCTIONS) if w in vocab]
    phrase_sets: list[tuple[str, frozenset[str]]] = []
    for c in CONCEPTS:
        conj = "and" if is_usual(action, c) else "but"
        for p in _own_phrases(c):
            ws = frozenset(p) | {conj}
            if ws <= vocab:
                phrase_sets.append((c, ws))
    queries: list[frozenset[str]] = [frozenset()] + [frozenset({w}) for w in single] + [ws for _, ws in phrase_sets]
    B = len(queries)
    ev = {n: np.full(B, i, dtype=np.int64) for n, i in base.items()}
    for k, ws in enumerate(queries):
        for w in ws:
            col = ev.setdefault(w, -np.ones(B, dtype=np.int64))
            col[k] = 1
    z = model.engine.query_batch((), ev, n_queries=B).evidence_probability
    z0 = float(z[0])
    if z0 <= 0:
        return EffectNaming(None, MappingProxyType(dict.fromkeys(CONCEPTS, 0.0)), MappingProxyType({}), z0)
    word_p = {w: float(z[1 + k] / z0) for k, w in enumerate(single)}
    joint = z[1 + len(single):] / z0
    scores = {}
    for c in CONCEPTS:
        own = [float(p) for (cc, _), p in zip(phrase_sets, joint, strict=True) if cc == c]
        scores[c] = len(EFFECT_PHRASES[c]) * float(np.mean(own)) if own else 0.0
    total = sum(scores.values())
    if total <= 0:
        return EffectNaming(None, MappingProxyType(dict.fromkeys(CONCEPTS, 0.0)), MappingProxyType(word_p), z0)
    probs = {c: s / total for c, s in scores.items()}
    best = max(CONCEPTS, key=lambda c: probs[c])  # first in CONCEPTS wins ties
    return EffectNaming(best, MappingProxyType(probs), MappingProxyType(word_p), z0)


def description_concepts(words: frozenset[str] | set[str]) -> dict[str, float]:
    """The effect concept(s) one description names, from its effect words (the lexicon's
    :data:`~langboot.data.lexicon.WORD_EFFECTS`): each concept its effect words agree on,
    equally weighted ("moves" alone names rising, rolling and sliding alike); empty when
    the description has no effect word."""
    sets = [WORD_EFFECTS[w] for w in words if w in WORD_EFFECTS]
    if not sets:
        return {}
    both = frozenset.intersection(*sets) or frozenset.union(*sets)
    return {c: 1.0 / len(both) for c in CONCEPTS if c in both}


@dataclass(frozen=True, eq=False)
class WordGrounding:
    """Effect words as classifiers of the robot's own percepts ("words as classifiers").

    The robot has heard its experiences described: each experience has its effect
    descriptors (continuous, as its senses measured them) and the effect words people
    used for it. A new percept is named like the experiences it resembles most: the
    concepts the descriptions of its ``k`` nearest experiences with the same action named
    (distance over the standardised descriptors), averaged. So the boundary between, say,
    a cube left in place and a cube that slid is where people's words put it, not where
    an unsupervised clustering of the descriptors happens to fall.

    Parameters
    ----------
    actions : sequence of str, length n
        The action of each experience.
    features : ndarray of shape (n, d)
        Its effect descriptors (any fixed transform of them).
    concepts : sequence of mapping concept -> float, length n
        What its descriptions named (:func:`description_concepts`, averaged over its
        descriptions).
    k : int
        Neighbours that vote (our choice, fixed before any measurement: 5).
    """

    actions: tuple[str, ...]
    features: np.ndarray
    concepts: tuple[Mapping[str, float], ...]
    k: int = 5

    def __post_init__(self) -> None:
        X = np.asarray(self.features, dtype=np.float64)
        if X.ndim != 2 or len(X) != len(self.actions) or len(self.concepts) != len(self.actions):
            raise ValueError(f"WordGrounding needs one action, one feature row and one concept mapping per "
                             f"experience; got {len(self.actions)}, {X.shape} and {len(self.concepts)}")
        if isinstance(self.k, bool) or not isinstance(self.k, int) or self.k < 1:
            raise ValueError(f"the parameter k of WordGrounding must be a positive integer; got {self.k!r} instead")
        mean, sd = X.mean(axis=0), X.std(axis=0)
        object.__setattr__(self, "_mean", mean)
        object.__setattr__(self, "_scale", np.where(sd > 0, sd, 1.0))
        object.__setattr__(self, "_Z", (X - mean) / np.where(sd > 0, sd, 1.0))
        object.__setattr__(self, "_q", np.array([[c.get(n, 0.0) for n in CONCEPTS] for c in self.concepts]))

    def probabilities(self, action: str, features: np.ndarray) -> dict[str, float]:
        """P(concept | percept): the concepts named for the nearest experiences of ``action``."""
        rows = np.flatnonzero(np.asarray(self.actions) == action)
        named = rows[self._q[rows].sum(axis=1) > 0]  # type: ignore[attr-defined]
        if len(named) == 0:
            return dict.fromkeys(CONCEPTS, 0.0)
        z = (np.asarray(features, dtype=np.float64).reshape(-1) - self._mean) / self._scale  # type: ignore[attr-defined]
        d = ((self._Z[named] - z) ** 2).sum(axis=1)  # type: ignore[attr-defined]
        nearest = named[np.argsort(d, kind="stable")[: self.k]]
        p = self._q[nearest].mean(axis=0)  # type: ignore[attr-defined]
        p = p / p.sum() if p.sum() > 0 else p
        return {c: float(v) for c, v in zip(CONCEPTS, p, strict=True)}

    def concept(self, action: str, features: np.ndarray) -> str | None:
        """The most probable concept (the first of :data:`~langboot.data.lexicon.CONCEPTS` on ties)."""
        p = self.probabilities(action, features)
        best = max(CONCEPTS, key=lambda c: p[c])
        return best if p[best] > 0 else None
