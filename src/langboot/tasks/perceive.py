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


#: How :class:`WordGrounding` may weigh the descriptors in its distance (see there).
WEIGHTINGS = ("standard", "fisher")


@dataclass(frozen=True, eq=False)
class WordGrounding:
    """Effect words as classifiers of the robot's own percepts ("words as classifiers").

    The robot has heard its experiences described: each experience has its effect
    descriptors (continuous, as its senses measured them), the shape of the object it
    acted on, and the effect words people used for it. A new percept is named like the
    experiences it resembles most: the concepts the descriptions of its ``k`` nearest
    experiences with the same action (and, with ``shapes``, on an object of the same
    shape) named, averaged. So the boundary between, say, a cube left in place and a cube
    that slid is where people's words put it, not where an unsupervised clustering of the
    descriptors happens to fall.

    The distance. The descriptors are standardised over all experiences; with
    ``weighting="fisher"`` each standardised descriptor is then weighed, within the
    experiences that are compared (same action, same shape), by its Fisher ratio: the
    spread of the concepts' means over the spread within each concept (between-group over
    within-group sum of squares, with each experience's most-named concept as its class),
    so the descriptor that tells the concepts apart there (the displacement, for tapped
    cubes) dominates and the others (the hand's speed, for the same taps) do not blur it.
    A group whose experiences all name one concept weighs every descriptor alike.

    The settings (``k``, ``weighting``, grouping by shape) are chosen by leave-one-out
    cross-validation on the robot's own described experiences (:func:`grounding_cv`;
    docs/physics.md#naming), never on the episodes it is measured on.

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
        Neighbours that vote (chosen by :func:`grounding_cv` on the physics demo's training
        experience: 1).
    shapes : sequence of str, length n, optional
        The shape of each experience's object; given, neighbours share the percept's shape
        too (falling back to the action's experiences when none has it).
    weighting : {"fisher", "standard"}
        The distance (above).
    """

    actions: tuple[str, ...]
    features: np.ndarray
    concepts: tuple[Mapping[str, float], ...]
    k: int = 1
    shapes: tuple[str, ...] | None = None
    weighting: str = "fisher"

    def __post_init__(self) -> None:
        X = np.asarray(self.features, dtype=np.float64)
        if X.ndim != 2 or len(X) != len(self.actions) or len(self.concepts) != len(self.actions):
            raise ValueError(f"WordGrounding needs one action, one feature row and one concept mapping per "
                             f"experience; got {len(self.actions)}, {X.shape} and {len(self.concepts)}")
        if self.shapes is not None and len(self.shapes) != len(self.actions):
            raise ValueError(f"WordGrounding needs one shape per experience; got {len(self.shapes)} shapes for "
                             f"{len(self.actions)} experiences")
        if isinstance(self.k, bool) or not isinstance(self.k, int) or self.k < 1:
            raise ValueError(f"the parameter k of WordGrounding must be a positive integer; got {self.k!r} instead")
        if self.weighting not in WEIGHTINGS:
            raise ValueError(f"the parameter weighting of WordGrounding must be one of {', '.join(WEIGHTINGS)}; "
                             f"got {self.weighting!r} instead")
        mean, sd = X.mean(axis=0), X.std(axis=0)
        scale = np.where(sd > 0, sd, 1.0)
        q = np.array([[c.get(n, 0.0) for n in CONCEPTS] for c in self.concepts]).reshape(len(X), len(CONCEPTS))
        object.__setattr__(self, "_mean", mean)
        object.__setattr__(self, "_scale", scale)
        object.__setattr__(self, "_Z", (X - mean) / scale)
        object.__setattr__(self, "_q", q)
        object.__setattr__(self, "_actions", np.asarray(self.actions))
        object.__setattr__(self, "_shapes", None if self.shapes is None else np.asarray(self.shapes))
        object.__setattr__(self, "_groups", {})

    def _group(self, action: str, shape: str | None) -> tuple[np.ndarray, np.ndarray]:
        """The described experiences a percept of ``action`` on a ``shape`` is compared
        with, and the weights of the descriptors there (cached)."""
        key = (action, shape if self._shapes is not None else None)  # type: ignore[attr-defined]
        cache = self._groups  # type: ignore[attr-defined]
        if key not in cache:
            named = (self._actions == action) & (self._q.sum(axis=1) > 0)  # type: ignore[attr-defined]
            rows = np.flatnonzero(named)
            if key[1] is not None:
                same = np.flatnonzero(named & (self._shapes == key[1]))  # type: ignore[attr-defined]
                rows = same if len(same) else rows
            cache[key] = (rows, self._weights(rows))
        return cache[key]

    def _weights(self, rows: np.ndarray) -> np.ndarray:
        Z = self._Z[rows]  # type: ignore[attr-defined]
        ones = np.ones(Z.shape[1])
        if self.weighting == "standard" or len(rows) == 0:
            return ones
        return fisher_ratios(Z, self._q[rows].argmax(axis=1))  # type: ignore[attr-defined]

    def probabilities(self, action: str, features: np.ndarray, shape: str | None = None) -> dict[str, float]:
        """P(concept | percept): the concepts named for the nearest experiences of ``action``
        (on a ``shape``, when the grounding knows the experiences' shapes)."""
        rows, w = self._group(action, shape)
        if len(rows) == 0:
            return dict.fromkeys(CONCEPTS, 0.0)
        z = (np.asarray(features, dtype=np.float64).reshape(-1) - self._mean) / self._scale  # type: ignore[attr-defined]
        d = (((self._Z[rows] - z) ** 2) * w).sum(axis=1)  # type: ignore[attr-defined]
        nearest = rows[np.argsort(d, kind="stable")[: self.k]]
        p = self._q[nearest].mean(axis=0)  # type: ignore[attr-defined]
        p = p / p.sum() if p.sum() > 0 else p
        return {c: float(v) for c, v in zip(CONCEPTS, p, strict=True)}

    def concept(self, action: str, features: np.ndarray, shape: str | None = None) -> str | None:
        """The most probable concept (the first of :data:`~langboot.data.lexicon.CONCEPTS` on ties)."""
        p = self.probabilities(action, features, shape)
        best = max(CONCEPTS, key=lambda c: p[c])
        return best if p[best] > 0 else None


def fisher_ratios(Z: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Each column's between-class over within-class sum of squares (its Fisher ratio);
    all ones when the labels name one class only.

    Examples
    --------
    >>> Z = np.array([[0.0, 5.0], [0.1, -5.0], [1.0, 5.1], [1.1, -5.0]])
    >>> np.round(fisher_ratios(Z, np.array([0, 0, 1, 1])), 2).tolist()
    [100.0, 0.0]
    """
    Z = np.asarray(Z, dtype=np.float64)
    labels = np.asarray(labels)
    classes = np.unique(labels)
    if len(classes) < 2:
        return np.ones(Z.shape[1])
    mu = Z.mean(axis=0)
    between = np.zeros(Z.shape[1])
    within = np.zeros(Z.shape[1])
    for c in classes:
        Zc = Z[labels == c]
        between += len(Zc) * (Zc.mean(axis=0) - mu) ** 2
        within += ((Zc - Zc.mean(axis=0)) ** 2).sum(axis=0)
    return between / (within + 1e-9 * len(Z))


@dataclass(frozen=True)
class GroundingScore:
    """One setting of :class:`WordGrounding` and how it named the robot's own experiences
    when each was left out.

    Attributes
    ----------
    by_shape : bool
    weighting : str
    k : int
    agree : int
        Left-out experiences named with a concept their descriptions named most.
    n : int
        Described experiences.
    """

    by_shape: bool
    weighting: str
    k: int
    agree: int
    n: int


#: The settings :func:`grounding_cv` compares, in this order (ties go to the first).
CV_KS: tuple[int, ...] = (1, 3, 5, 7, 9, 11, 15)


def grounding_cv(actions, features, concepts, shapes, *, ks=CV_KS, weightings=WEIGHTINGS,
                 by_shape=(False, True)) -> tuple[GroundingScore, ...]:
    """Leave-one-out cross-validation of :class:`WordGrounding`'s settings on the robot's
    own described experiences.

    Each described experience is left out in turn, the grounding is built from the others
    (the weights too), and the left-out percept is named; it agrees when the concept named
    is one its descriptions named most. The settings are every combination of
    ``by_shape``, ``weightings`` and ``ks``.

    Parameters
    ----------
    actions, features, concepts
        As for :class:`WordGrounding`.
    shapes : sequence of str
        The shape of each experience's object.

    Returns
    -------
    tuple of GroundingScore
        Best first (most agreements; ties in the order of the grid: grouping by action
        alone before by shape, "standard" before "fisher", smaller k first).
    """
    actions = tuple(actions)
    shapes = tuple(shapes)
    X = np.asarray(features, dtype=np.float64)
    concepts = tuple(concepts)
    q = np.array([[c.get(n, 0.0) for n in CONCEPTS] for c in concepts]).reshape(len(X), len(CONCEPTS))
    named = np.flatnonzero(q.sum(axis=1) > 0)
    keep = np.ones(len(X), dtype=bool)
    out: list[GroundingScore] = []
    for s in by_shape:
        for weighting in weightings:
            hits = dict.fromkeys(ks, 0)
            for i in named:
                keep[i] = False
                g = WordGrounding(tuple(np.asarray(actions)[keep]), X[keep], tuple(np.asarray(concepts)[keep]),
                                  k=max(ks), shapes=tuple(np.asarray(shapes)[keep]) if s else None,
                                  weighting=weighting)
                keep[i] = True
                rows, w = g._group(actions[i], shapes[i])
                if len(rows) == 0:
                    continue
                z = (X[i] - g._mean) / g._scale  # type: ignore[attr-defined]
                nearest = rows[np.argsort((((g._Z[rows] - z) ** 2) * w).sum(axis=1), kind="stable")]  # type: ignore[attr-defined]
                best = q[i] >= q[i].max() - 1e-12
                for k in ks:
                    p = g._q[nearest[:k]].mean(axis=0)  # type: ignore[attr-defined]
                    hits[k] += bool(p.sum() > 0 and best[int(p.argmax())])
            out.extend(GroundingScore(bool(s), weighting, k, hits[k], len(named)) for k in ks)
    ranked = sorted(range(len(out)), key=lambda j: (-out[j].agree, j))
    return tuple(out[j] for j in ranked)
