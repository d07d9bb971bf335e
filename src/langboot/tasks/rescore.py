"""Rescoring a recognizer's N-best list with the objects in context (paper eq. 3)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from langboot.bn.model import WordAffordanceModel
from langboot.errors import InvalidRequestError
from langboot.tasks.objects import TableObject


@dataclass(frozen=True)
class Hypothesis:
    """One recognizer hypothesis and its probability p(W_s^j) (JSON: ``"words"``, ``"p"``)."""

    text: str = field(metadata={"json": "words"})
    probability: float = field(metadata={"json": "p"})

    @classmethod
    def parse(cls, text: str) -> Hypothesis:
        """Parse ``"tapping small sliding:0.1"``."""
        words, sep, p = text.rpartition(":")
        if not sep:
            raise ValueError(f"a hypothesis must be 'words:probability'; got {text!r}")
        try:
            prob = float(p)
        except ValueError:
            raise ValueError(f"probability {p!r} of hypothesis {text!r} is not a number") from None
        if not 0 <= prob <= 1:
            raise ValueError(f"probability of hypothesis {text!r} must be in [0, 1]; got {prob}")
        if not words.strip():
            raise ValueError(f"hypothesis {text!r} has no words")
        return cls(words.strip(), prob)


@dataclass(frozen=True)
class ObjectProbability:
    """One object's product of word probabilities prod_{w in W} p(w | X_o)."""

    object: str
    p: float


@dataclass(frozen=True)
class ScoredHypothesis:
    """One hypothesis rescored with the objects in context (eq. 3).

    Attributes
    ----------
    hypothesis : Hypothesis
        The recognizer's words and probability p(W).
    words, out_of_vocabulary : tuple of str
        Its vocabulary words (the evidence) and the others (left out of the product).
    per_object : tuple of float
        prod_{w in W} p(w | X_o) for each object on the table.
    score : float
        p(W) times the sum of ``per_object``.
    verdict : str or None
        With a calibrated model, whether the hypothesis could be carried out on this table
        (:func:`langboot.tasks.feasibility.judge`); None otherwise.
    objects : tuple of TableObject
        The objects of ``per_object``, in order.

    Its JSON gives the hypothesis' ``"words"`` (its text) and ``"asr_p"``, and
    ``"per_object"`` as :class:`ObjectProbability` entries.
    """

    __json_properties__ = (("words", "text"), "asr_p", ("per_object", "object_probabilities"))

    hypothesis: Hypothesis = field(metadata={"json": False})
    words: tuple[str, ...] = field(metadata={"json": False})
    out_of_vocabulary: tuple[str, ...]
    per_object: tuple[float, ...] = field(metadata={"json": False})
    score: float
    verdict: str | None = None
    objects: tuple[TableObject, ...] = field(default=(), metadata={"json": False})

    @property
    def text(self) -> str:
        """The hypothesis' words, as the recognizer gave them."""
        return self.hypothesis.text

    @property
    def asr_p(self) -> float:
        """The recognizer's probability p(W)."""
        return self.hypothesis.probability

    @property
    def object_probabilities(self) -> tuple[ObjectProbability, ...]:
        """``per_object`` paired with the objects' names."""
        return tuple(ObjectProbability(str(o), p) for o, p in zip(self.objects, self.per_object, strict=True))


@dataclass(frozen=True)
class RescoreResult:
    """An N-best list rescored in context: the objects and each hypothesis' scores.

    Its JSON: the hypotheses, and the words of :attr:`best` and :attr:`best_by_score`.
    """

    __json_properties__ = (("best", "best_text"), ("best_by_score", "best_by_score_text"))

    objects: tuple[TableObject, ...] = field(metadata={"json": False})
    hypotheses: tuple[ScoredHypothesis, ...]

    @property
    def best_by_score(self) -> ScoredHypothesis | None:
        """Highest score (eq. 3); ``None`` when every score is 0 (nothing fits the context)."""
        if not self.hypotheses:
            return None
        best = max(self.hypotheses, key=lambda h: h.score)  # first wins ties
        return best if best.score > 0 else None

    @property
    def best(self) -> ScoredHypothesis | None:
        """The hypothesis to act on: the highest-scoring one that is possible on this table
        (a calibrated model), else the highest score (:attr:`best_by_score`)."""
        feasible = [h for h in self.hypotheses if h.verdict == "possible" and h.score > 0]
        if feasible:
            return max(feasible, key=lambda h: h.score)
        return self.best_by_score

    @property
    def best_text(self) -> str | None:
        """The words of :attr:`best` (None when there is none)."""
        return None if self.best is None else self.best.text

    @property
    def best_by_score_text(self) -> str | None:
        """The words of :attr:`best_by_score` (None when there is none)."""
        return None if self.best_by_score is None else self.best_by_score.text



def word_probabilities(model: WordAffordanceModel, objects: Sequence[TableObject], words: Sequence[str]) -> np.ndarray:
    """p(w = 1 | X_o) for each object and word, action and effects marginalised.

    Returns
    -------
    ndarray of shape (n_objects, n_words)
        0 where the object's features themselves are impossible under the model.
    """
    schema = model.schema_
    feats = [n for n, _ in objects[0].features]
    n_o, n_w = len(objects), len(words)
    fidx = {n: np.array([schema.encode(n, o.value(n)) for o in objects]) for n in feats}
    # Batch: first the objects alone (denominators), then every (object, word) pair.
    ev = {n: np.concatenate([fidx[n], np.repeat(fidx[n], n_w)]) for n in feats}
    B = n_o * (1 + n_w)
    for k, w in enumerate(words):
        col = -np.ones(B, dtype=np.int64)
        col[n_o:][np.tile(np.arange(n_w), n_o) == k] = 1
        ev[w] = col
    z = model.engine.query_batch((), ev, n_queries=B).evidence_probability
    denom = z[:n_o][:, None]
    num = z[n_o:].reshape(n_o, n_w)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denom > 0, num / np.where(denom > 0, denom, 1.0), 0.0)


def rescore(
    model: WordAffordanceModel,
    objects: Sequence[TableObject | str],
    hypotheses: Sequence[Hypothesis | str | tuple[str, float]],
) -> RescoreResult:
    """Score each hypothesis by sum_o [prod_{w in W^j} p(w | X_o)] * p(W^j) (eq. 3).

    With a calibrated model each hypothesis is also judged on the table, and
    :attr:`RescoreResult.best` is the best one the robot could carry out: a spoken request
    whose top hypothesis is impossible while the runner-up is not follows the runner-up.

    Out-of-vocabulary words cannot be evidence: they are reported per hypothesis and
    left out of the product. A hypothesis with no vocabulary word at all has nothing the
    context could confirm; its empty product would be 1 and let it beat every real
    hypothesis on its recognizer probability alone, so it scores 0 instead (and its
    words are reported as out of vocabulary).
    """
    objs = tuple(o if isinstance(o, TableObject) else TableObject.parse(o, model.schema_) for o in objects)
    if not objs:
        raise InvalidRequestError("there are no objects on the table: give at least one object")
    hyps = []
    for h in hypotheses:
        if isinstance(h, Hypothesis):
            hyps.append(h)
        elif isinstance(h, str):
            hyps.append(Hypothesis.parse(h))
        else:
            hyps.append(Hypothesis(str(h[0]), float(h[1])))
    if not hyps:
        raise ValueError("no hypotheses to rescore")
    evs = [model.words(h.text) for h in hyps]
    vocab = sorted({w for e in evs for w in e.words}, key=model.vocabulary.index)
    pw = word_probabilities(model, objs, vocab) if vocab else np.ones((len(objs), 0))
    col = {w: k for k, w in enumerate(vocab)}
    from langboot.tasks.feasibility import is_calibrated, judge

    calibrated = is_calibrated(model)
    scored = []
    for h, e in zip(hyps, evs, strict=True):
        prod = np.prod(pw[:, [col[w] for w in e.words]], axis=1) if e.words else np.zeros(len(objs))
        verdict = judge(model, e.words, objs).verdict if calibrated else None
        scored.append(
            ScoredHypothesis(
                h, e.words, e.out_of_vocabulary, tuple(map(float, prod)), float(prod.sum() * h.probability), verdict,
                objs,
            )
        )
    return RescoreResult(objs, tuple(scored))
