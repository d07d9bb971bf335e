"""Iterative learning: the robot uses what it has learned to hear its teachers better.

The paper's conclusions name the limit it could not close: a model learned from
recognized speech is less clean than one learned from transcriptions, and "an iterative
learning, where the context learned so far is used to improve speech recognition, may
solve this problem". :class:`IterativeLearner` does it with what a robot has: the
recognizer's N-best list of every description it heard, the affordance values of the
experiment each description is about (its experience record), and which experiment
that was. No transcript is needed.

1. Round 0 learns structure and parameters from the recognizer's 1-best bags.
2. Each round rescores every training description's N-best list with the experiment
   it describes (:mod:`langboot.tasks.context`: p_ASR(W_i) * p(W_i | X) ** lam),
   keeps the best hypothesis (hard) or the normalised weights as expected word counts
   (soft), and relearns structure and parameters.
3. It stops when the chosen transcripts stop changing, or after ``rounds`` rounds.

Guards against confirmation (a model rescoring the data it was learned from can lock in
its own errors): **cross-fitting** (default: the descriptions of each fold of
experiments are rescored by a model learned without that fold), an **ASR floor** (the
recognizer's posterior keeps weight ``asr_floor``) and **annealing** (lam grows
linearly over the first ``anneal`` rounds).

lam is chosen without any judged instruction or transcript: by the held-out likelihood
of the recognizer evidence on training experiments. For each candidate lam and each
fold k of experiments, one round of rescoring at lam is run on the other folds only
(itself cross-fitted within them), a model is learned from those transcripts, and fold
k's descriptions are scored by log sum_i p_ASR(W_i) p(W_i | X) under it: how well the
context model explains what the recognizer heard on experiments it never saw. The lam
with the highest total wins (the smallest on ties).

What the truth says about the rounds (transcript accuracy, lock-in, the models'
accuracy, the controls) is measured by :mod:`langboot.experiments.iterate`, through
the learner's per-round callback.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from langboot._estimator import EstimatorParams
from langboot.bn.model import WordAffordanceModel
from langboot.data.dataset import Dataset
from langboot.tasks.context import (
    CONTEXT_SCORES,
    DEFAULT_ALPHA,
    NBest,
    TrainingRescore,
    affordance_matrix,
    rescore_training,
    rescoring_network,
    with_words,
)

if TYPE_CHECKING:
    from langboot.tasks.context import ContextScore

#: Candidate context weights of the held-out choice of lam.
DEFAULT_LAMBDAS: tuple[float, ...] = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)


def check_iteration_params(
    owner: str,
    *,
    rounds: Any,
    lam: Any,
    lambdas: Any,
    folds: Any,
    asr_floor: Any,
    anneal: Any,
    alpha: Any,
    context_score: Any,
    seed: Any,
) -> None:
    """Check the hyperparameters of an iteration; ``owner`` names the class in the messages.

    Shared by :class:`IterativeLearner` and the study's settings
    (:class:`langboot.experiments.iterate.IterateSettings`), so the two say the same.

    Raises
    ------
    ValueError
        "the parameter X of ``owner`` must be ...; got ...".
    """
    if context_score not in CONTEXT_SCORES:
        raise ValueError(f"the parameter context_score of {owner} must be one of {CONTEXT_SCORES}; "
                         f"got {context_score!r}")
    if not isinstance(rounds, numbers.Integral) or isinstance(rounds, bool) or rounds < 0:
        raise ValueError(f"the parameter rounds of {owner} must be an int >= 0; got {rounds!r}")
    if lam is not None and not lam >= 0:
        raise ValueError(f"the parameter lam of {owner} must be >= 0 or None; got {lam!r}")
    if not lambdas or any(not x >= 0 for x in lambdas):
        raise ValueError(f"the parameter lambdas of {owner} must be values >= 0; got {lambdas!r}")
    if not isinstance(folds, numbers.Integral) or isinstance(folds, bool):
        raise ValueError(f"the parameter folds of {owner} must be an int (<= 1: no cross-fitting); got {folds!r}")
    if not 0 <= asr_floor <= 1:
        raise ValueError(f"the parameter asr_floor of {owner} must be in [0, 1]; got {asr_floor!r}")
    if anneal < 0:
        raise ValueError(f"the parameter anneal of {owner} must be >= 0; got {anneal!r}")
    if not alpha > 0:
        raise ValueError(f"the parameter alpha of {owner} must be > 0; got {alpha!r}")
    if not isinstance(seed, numbers.Integral) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"the parameter seed of {owner} must be an int >= 0; got {seed!r}")


def annealed(lam: float, round_: int, anneal: int) -> float:
    """lam of round ``round_`` (1-based) when lam grows linearly over ``anneal`` rounds (0: at once)."""
    return lam * min(1.0, round_ / anneal) if anneal else lam


def fit_words(
    dataset: Dataset, presence: np.ndarray, *, soft: bool, with_affordances: bool = True
) -> WordAffordanceModel:
    """The model of one round: learned from ``dataset`` (hard) or the expected ``presence`` (soft)."""
    model = WordAffordanceModel(with_affordances=with_affordances)
    if soft:
        return model.fit(dataset, word_confidences=presence)
    return model.fit(dataset)


@dataclass(frozen=True, eq=False)
class IterationRound:
    """What one round of :meth:`IterativeLearner.fit` chose and learned (round 0: the 1-best).

    Attributes
    ----------
    round : int
    lam : float
        The context weight of the rescoring that chose these transcripts (0 for round 0).
    chosen : ndarray of shape (n_utterances,), int
        The chosen candidate of each utterance (read-only).
    previous : ndarray of shape (n_utterances,), int
        The previous round's choice (round 0: the same as ``chosen``).
    weights : tuple of ndarray
        Per utterance, the weight of each candidate (read-only; sum to 1).
    presence : ndarray of shape (n_utterances, n_words)
        What the model was learned from: the chosen bags (hard, 0/1) or the expected
        word presence under the weights (soft).
    transcripts : Dataset
        The utterances' affordances with the chosen bags as their words.
    model : WordAffordanceModel
        The model learned from them.
    """

    round: int
    lam: float
    chosen: np.ndarray
    previous: np.ndarray
    weights: tuple[np.ndarray, ...]
    presence: np.ndarray
    transcripts: Dataset
    model: WordAffordanceModel

    @property
    def changed(self) -> int:
        """Utterances whose chosen candidate differs from the previous round's."""
        return int((self.chosen != self.previous).sum())


@dataclass(frozen=True)
class _Params:
    """The validated hyperparameters of one fit."""

    rounds: int
    soft: bool
    lam: float | None
    lambdas: tuple[float, ...]
    folds: int
    asr_floor: float
    anneal: int
    alpha: float
    context_score: str
    with_affordances: bool
    seed: int

    def lam_at(self, lam: float, round_: int) -> float:
        return annealed(lam, round_, self.anneal)


@dataclass(frozen=True, eq=False)
class _Utterances:
    """The learner's input, checked: one row per utterance."""

    nbests: tuple[NBest, ...]
    affordances: Dataset
    groups: np.ndarray
    one_best: np.ndarray

    def __len__(self) -> int:
        return len(self.nbests)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.flags.writeable = False
    return a


class IterativeLearner(EstimatorParams):
    """Learn words from N-best lists, rescoring them with what the robot did and saw.

    A scikit-learn style estimator (see :mod:`langboot._estimator`): the constructor
    only stores its keyword arguments, :meth:`fit` checks them and returns ``self``;
    what it learned is in the attributes ending in ``_``. The method is described in
    :mod:`langboot.tasks.iterative`; it needs no transcripts.

    Parameters
    ----------
    rounds : int
        At most this many rescoring rounds (it stops earlier when the chosen
        transcripts stop changing).
    soft : bool
        Learn from the normalised weights as expected counts instead of the best
        hypothesis.
    lam : float or None
        Context weight (>= 0); None chooses it among ``lambdas`` by the held-out
        likelihood of the recognizer evidence on training experiments.
    lambdas : tuple of float
        The candidates of that choice.
    folds : int
        Cross-fitting folds of experiments (<= 1: every description is rescored by the
        model learned from all of them, in-sample).
    asr_floor : float
        Weight kept by the recognizer's own posterior, in [0, 1] (0: none).
    anneal : int
        lam grows linearly to its value over the first ``anneal`` rounds (0: at once).
    alpha : float
        Pseudo-count of the rescoring model's word CPT rows (> 0).
    context_score : {"joint", "ratio", "prior"}
        ``"joint"``: p_ASR(W_i) p(W_i | X) ** lam; ``"ratio"``: p_ASR(W_i)
        [p(W_i | X) / p(W_i)] ** lam, p(W_i) the rescoring model's marginal over the
        affordances of its training descriptions; ``"prior"``: p_ASR(W_i) p(W_i) ** lam,
        the learned word prior without context (:mod:`langboot.tasks.context`).
    with_affordances : bool
        Of the model learned each round (:class:`~langboot.bn.model.WordAffordanceModel`):
        ``False`` is the paper's baseline network.
    seed : int
        Seeds the fold split of cross-fitting and of the choice of lam.

    Attributes
    ----------
    model_ : WordAffordanceModel
        The model learned from the final transcripts.
    transcripts_ : Dataset
        The utterances' affordances with the final chosen bags as words.
    chosen_ : ndarray of shape (n_utterances,), int
        The final chosen candidate of each utterance.
    weights_ : list of ndarray
        Per utterance, the final weight of each candidate.
    lambda_ : float
        The context weight used (chosen or given).
    lambda_scores_ : dict of float to float
        Held-out log-likelihood of each candidate lam (empty when ``lam`` was given).
    n_rounds_ : int
        Rescoring rounds run (0: the 1-best only).
    converged_ : bool
        The chosen transcripts stopped changing before ``rounds``.

    Examples
    --------
    A robot grasped and tapped 40 times, and heard each description as two
    candidates; for one in five the recognizer ranked the wrong one first:

    >>> from langboot.data import Dataset, Schema, Variable
    >>> from langboot.tasks.context import NBest
    >>> schema = Schema((Variable("Action", "affordance", ("grasp", "tap")),
    ...                  Variable.word("grasps"), Variable.word("taps")))
    >>> record = Dataset(schema, [[0, 0, 0], [1, 0, 0]] * 20)  # the word columns are not read
    >>> said = ["grasps", "taps"] * 20  # what the teachers said: the learner never sees it
    >>> def heard(word, right):
    ...     other = "taps" if word == "grasps" else "grasps"
    ...     first, second = (word, other) if right else (other, word)
    ...     return NBest.from_hypotheses([([first], 0.6), ([second], 0.4)], schema.word_names)
    >>> nbests = [heard(w, right=i % 5 != 0) for i, w in enumerate(said)]
    >>> learner = IterativeLearner(rounds=3, lam=1.0, folds=2)
    >>> learner.fit(nbests, record, groups=range(40), callback=lambda r: print(r.round, r.changed))
    0 0
    1 8
    2 0
    IterativeLearner(folds=2, lam=1.0, rounds=3)
    >>> sum(bag == {w} for bag, w in zip(learner.transcripts_.bags(), said)), learner.n_rounds_
    (40, 2)
    >>> learner.model_.structure_.parents_of("taps")
    ('Action',)
    """

    def __init__(
        self,
        *,
        rounds: int = 5,
        soft: bool = False,
        lam: float | None = None,
        lambdas: tuple[float, ...] = DEFAULT_LAMBDAS,
        folds: int = 5,
        asr_floor: float = 0.0,
        anneal: int = 0,
        alpha: float = DEFAULT_ALPHA,
        context_score: str = "joint",
        with_affordances: bool = True,
        seed: int = 0,
    ) -> None:
        self.rounds = rounds
        self.soft = soft
        self.lam = lam
        self.lambdas = lambdas
        self.folds = folds
        self.asr_floor = asr_floor
        self.anneal = anneal
        self.alpha = alpha
        self.context_score = context_score
        self.with_affordances = with_affordances
        self.seed = seed

    def _validated(self) -> _Params:
        name = type(self).__name__
        check_iteration_params(name, rounds=self.rounds, lam=self.lam, lambdas=self.lambdas, folds=self.folds,
                               asr_floor=self.asr_floor, anneal=self.anneal, alpha=self.alpha,
                               context_score=self.context_score, seed=self.seed)
        for flag in ("soft", "with_affordances"):
            if not isinstance(getattr(self, flag), (bool, np.bool_)):
                raise ValueError(f"the parameter {flag} of {name} must be a bool; got {getattr(self, flag)!r}")
        return _Params(rounds=int(self.rounds), soft=bool(self.soft),
                       lam=None if self.lam is None else float(self.lam),
                       lambdas=tuple(float(x) for x in self.lambdas), folds=int(self.folds),
                       asr_floor=float(self.asr_floor), anneal=int(self.anneal), alpha=float(self.alpha),
                       context_score=str(self.context_score), with_affordances=bool(self.with_affordances),
                       seed=int(self.seed))

    def fit(
        self,
        nbests: Sequence[NBest],
        affordances: Dataset,
        groups: Sequence[Any] | np.ndarray,
        *,
        one_best: Sequence[int] | np.ndarray | None = None,
        context: np.ndarray | None = None,
        callback: Callable[[IterationRound], object] | None = None,
    ) -> IterativeLearner:
        """Iterate: learn from the 1-best, rescore with the context, relearn, repeat.

        Parameters
        ----------
        nbests : sequence of NBest
            Per utterance, its candidate bags of words over the schema's words and their
            recognizer probabilities (:meth:`NBest.from_hypotheses` builds one from
            ``[(words, p), ...]``).
        affordances : Dataset
            One row per utterance: the affordance values of the experiment it describes
            (the robot's experience record). Its schema's word nodes are the vocabulary
            of the N-best lists' columns; the values of the word columns are never read
            (a record without transcripts may hold anything there, e.g. zeros).
        groups : array-like of shape (n_utterances,)
            The experiment each utterance describes (any hashable ids): the folds of
            cross-fitting and of the choice of lam keep an experiment's utterances
            together.
        one_best : array-like of shape (n_utterances,), int, optional
            The candidate round 0 learns from (default: each list's most probable one,
            the first on ties), e.g. a recognizer's Viterbi 1-best.
        context : ndarray of shape (n_utterances, n_affordances), int, optional
            The affordance values (value indices, in schema order) each utterance is
            rescored with; default: its own, from ``affordances``. Learning always pairs
            the words with ``affordances`` (a control rescores with another experiment's).
        callback : callable(IterationRound), optional
            Called after each round's learning, round 0 included; its return value is
            ignored.

        Returns
        -------
        self
        """
        params = self._validated()
        data = _check_input(nbests, affordances, groups, one_best, type(self).__name__)
        ctx = affordance_matrix(data.affordances) if context is None else _check_context(context, data)
        rng = np.random.default_rng(params.seed)
        lambda_scores: dict[float, float] = {}
        if params.lam is None:
            lam, lambda_scores = _select_lambda(data, params, ctx)
        else:
            lam = params.lam

        weights = _one_best_weights(data.nbests, data.one_best)
        chosen = data.one_best.copy()
        prev = chosen
        converged = False
        r = 0
        for r in range(params.rounds + 1):
            presence = _presence(data.nbests, weights, params.soft)
            hard = _presence(data.nbests, weights, soft=False)
            ds = with_words(data.affordances, hard >= 0.5)
            model = fit_words(ds, presence, soft=params.soft, with_affordances=params.with_affordances)
            if callback is not None:
                callback(IterationRound(
                    round=r, lam=0.0 if r == 0 else params.lam_at(lam, r), chosen=_readonly(chosen),
                    previous=_readonly(prev), weights=tuple(_readonly(w) for w in weights),
                    presence=_readonly(presence), transcripts=ds, model=model,
                ))
            if r > 0 and not (chosen != prev).any():
                converged = True
                break
            if r == params.rounds:
                break
            res = _rescore(data, presence, ctx, params.lam_at(lam, r + 1), params, rng)
            prev = chosen
            weights = res.weights
            chosen = res.best
        self.model_ = model
        self.transcripts_ = ds
        self.chosen_ = chosen
        self.weights_ = list(weights)
        self.lambda_ = float(lam)
        self.lambda_scores_ = lambda_scores
        self.n_rounds_ = r
        self.converged_ = converged
        return self


# -- input checks ----------------------------------------------------------------


def _check_input(
    nbests: Sequence[NBest], affordances: Dataset, groups: Any, one_best: Any, owner: str
) -> _Utterances:
    if not isinstance(affordances, Dataset):
        raise ValueError(f"the parameter affordances of {owner}.fit must be a Dataset; "
                         f"got {type(affordances).__name__} instead")
    nbs = tuple(nbests)
    n = len(nbs)
    n_words = len(affordances.schema.word_names)
    for i, nb in enumerate(nbs):
        if not isinstance(nb, NBest):
            raise ValueError(f"the parameter nbests of {owner}.fit must hold NBest lists; "
                             f"item {i} is a {type(nb).__name__}")
        if nb.presence.shape[1] != n_words:
            raise ValueError(f"N-best list {i} has {nb.presence.shape[1]} word columns; the schema of "
                             f"affordances has {n_words} words")
    if n == 0:
        raise ValueError(f"the parameter nbests of {owner}.fit must hold at least one N-best list; got none")
    if len(affordances) != n:
        raise ValueError(f"the parameter affordances of {owner}.fit must have one row per N-best list ({n}); "
                         f"got {len(affordances)} rows")
    g = np.asarray(groups)
    if g.shape != (n,):
        raise ValueError(f"the parameter groups of {owner}.fit must have shape ({n},); got {g.shape} instead")
    _, ids = np.unique(g, return_inverse=True)
    if one_best is None:
        start = np.array([int(np.argmax(nb.asr)) for nb in nbs], dtype=np.int64)
    else:
        start = np.asarray(one_best)
        if start.shape != (n,) or start.dtype.kind not in "iu":
            raise ValueError(f"the parameter one_best of {owner}.fit must be {n} integers; got shape {start.shape} "
                             f"of {start.dtype}")
        start = start.astype(np.int64)
        bad = [i for i, (b, nb) in enumerate(zip(start, nbs, strict=True)) if not 0 <= b < len(nb)]
        if bad:
            i = bad[0]
            raise ValueError(f"one_best[{i}] = {start[i]} is not a candidate of N-best list {i} "
                             f"(0..{len(nbs[i]) - 1})")
    return _Utterances(nbs, affordances, ids.reshape(-1).astype(np.int64), start)


def _check_context(context: Any, data: _Utterances) -> np.ndarray:
    x = np.asarray(context)
    shape = (len(data), len(data.affordances.schema.affordance_names))
    if x.shape != shape or x.dtype.kind not in "iu":
        raise ValueError(f"the parameter context of IterativeLearner.fit must be integer value indices of shape "
                         f"{shape}; got {x.dtype} of shape {x.shape}")
    return x


# -- the pieces ------------------------------------------------------------------


def _folds(groups: np.ndarray, k: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Row indices of each fold; experiments are dealt to folds in a random order.

    At most one fold per experiment (fewer experiments than ``k``: one each).
    """
    ids = np.unique(groups)
    k = min(k, len(ids))
    order = rng.permutation(ids)
    fold_of = np.empty(ids.max() + 1, dtype=np.int64)
    fold_of[order] = np.arange(len(order)) % k
    f = fold_of[groups]
    return [np.flatnonzero(f == j) for j in range(k)]


def _rescore(
    data: _Utterances,
    presence: np.ndarray,
    context: np.ndarray,
    lam: float,
    params: _Params,
    rng: np.random.Generator,
    rows: np.ndarray | None = None,
) -> TrainingRescore:
    """One rescoring of ``rows`` (default all), cross-fitted over their experiments."""
    rows = np.arange(len(data)) if rows is None else rows
    nb = [data.nbests[i] for i in rows]
    weights: list[np.ndarray] = [np.empty(0)] * len(rows)
    lls: list[np.ndarray] = [np.empty(0)] * len(rows)
    marg = np.empty(len(rows))
    k = params.folds
    parts = [np.arange(len(rows))] if k <= 1 else _folds(data.groups[rows], k, rng)
    for part in parts:
        train = np.arange(len(rows)) if k <= 1 else np.setdiff1d(np.arange(len(rows)), part)
        if len(train) == 0 or len(part) == 0:
            continue
        tr = rows[train]
        ds = with_words(data.affordances.subset(tr), presence[tr] >= 0.5)
        model = fit_words(ds, presence[tr], soft=params.soft, with_affordances=params.with_affordances)
        net = rescoring_network(ds, model.structure_, word_confidences=presence[tr] if params.soft else None,
                                alpha=params.alpha)
        # The ratio's marginal p(W) is over the experiments the model was learned from
        # (their own affordances, also when the context is another's).
        r = rescore_training(net, context[rows[part]], [nb[j] for j in part], lam, asr_floor=params.asr_floor,
                             score=cast("ContextScore", params.context_score), background=affordance_matrix(ds))
        for j, w, ll, m in zip(part, r.weights, r.log_likelihoods, r.marginal, strict=True):
            weights[j], lls[j], marg[j] = w, ll, m
    return TrainingRescore(weights, lls, marg)


def _presence(nbests: Sequence[NBest], weights: Sequence[np.ndarray], soft: bool) -> np.ndarray:
    if soft:
        return np.clip(np.stack([w @ nb.presence for w, nb in zip(weights, nbests, strict=True)]), 0.0, 1.0)
    return np.stack([nb.presence[int(np.argmax(w))] for w, nb in zip(weights, nbests, strict=True)]).astype(
        np.float64
    )


def _one_best_weights(nbests: Sequence[NBest], one_best: np.ndarray) -> list[np.ndarray]:
    out = []
    for nb, b in zip(nbests, one_best, strict=True):
        w = np.zeros(len(nb))
        w[b] = 1.0
        out.append(w)
    return out


def _select_lambda(data: _Utterances, params: _Params, context: np.ndarray) -> tuple[float, dict[float, float]]:
    """The lam of highest held-out likelihood on training experiments (module docstring).

    Returns ``(lam, scores)``: ``scores[lam]`` is the summed held-out
    log sum_i p_ASR(W_i) p(W_i | X).
    """
    rng = np.random.default_rng([params.seed, 1])
    k = max(params.folds, 2)
    outer = _folds(data.groups, k, rng)
    start = _presence(data.nbests, _one_best_weights(data.nbests, data.one_best), soft=False)
    own_x = affordance_matrix(data.affordances)
    scores: dict[float, float] = {}
    for lam in params.lambdas:
        total = 0.0
        inner_rng = np.random.default_rng([params.seed, 2])
        for held in outer:
            rows = np.setdiff1d(np.arange(len(data)), held)
            r = _rescore(data, start, context, lam, params, inner_rng, rows)
            pres = _presence([data.nbests[i] for i in rows], r.weights, params.soft)
            ds = with_words(data.affordances.subset(rows), pres >= 0.5)
            model = fit_words(ds, pres, soft=params.soft, with_affordances=params.with_affordances)
            net = rescoring_network(ds, model.structure_, word_confidences=pres if params.soft else None,
                                    alpha=params.alpha)
            # Held-out evidence is scored with the experiments' own context: the
            # criterion asks which training transcripts make the best model of the
            # robot's world.
            ev = rescore_training(net, own_x[held], [data.nbests[i] for i in held], 1.0)
            total += float(ev.marginal.sum())
        scores[float(lam)] = total
    best = max(scores.items(), key=lambda kv: (kv[1], -kv[0]))[0]
    return best, scores
