"""Iterative learning: the robot uses what it has learned to hear its teachers better.

The paper's conclusions name the limit it could not close: a model learned from
recognized speech is less clean than one learned from transcriptions, and "an iterative
learning, where the context learned so far is used to improve speech recognition, may
solve this problem". This module does it on a spoken corpus of our own
(``langboot speech build --lattice``: every description's N-best list):

1. round 0 learns structure and parameters from the recognizer's 1-best bags;
2. each round rescores every training description's N-best list with the experiment
   it describes (:mod:`langboot.tasks.context`: p_ASR(W_i) * p(W_i | X) ** lam),
   keeps the best hypothesis (hard) or the normalised weights as expected word counts
   (soft), and relearns structure and parameters;
3. it stops when the chosen transcripts stop changing, or after ``rounds`` rounds.

Guards against confirmation (a model rescoring the data it was learned from can lock in
its own errors): **cross-fitting** (default: the descriptions of each fold of
experiments are rescored by a model learned without that fold), an **ASR floor** (the
recognizer's posterior keeps weight ``asr_floor``) and **annealing** (lam grows
linearly over the first ``anneal`` rounds). Lock-in is measured every round
(:class:`LockIn`).

lam is chosen without the judged instructions: by the held-out likelihood of the
recognizer evidence on training experiments (:func:`select_lambda`). For each candidate
lam and each fold k of experiments, one round of rescoring at lam is run on the other
folds only (itself cross-fitted within them), a model is learned from those transcripts,
and fold k's descriptions are scored by log sum_i p_ASR(W_i) p(W_i | X) under it: how
well the context model explains what the recognizer heard on experiments it never saw.
The lam with the highest total wins (the smallest on ties).

The control replaces the context X of each experiment, in rescoring only, by the X of a
random other experiment (a seeded derangement); learning still pairs the words with the
true X. If the gain comes from context and not from iterating, the control must not help.
With the default ``joint`` score it helps all the same, because p(W | X) of any X holds
the learned word frequencies (a bag-of-words prior); ``context_score="ratio"`` scores the
context as p(W | X) / p(W) instead, and ``"prior"`` iterates with p(W) alone (the
context-free run the control should be compared with; see :mod:`langboot.tasks.context`).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from langboot.bn.model import WordAffordanceModel
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.data.io import Corpus, read_corpus, write_corpus
from langboot.evaluation.accuracy import evaluate
from langboot.tasks.context import (
    CONTEXT_SCORES,
    DEFAULT_ALPHA,
    NBest,
    TrainingRescore,
    affordance_matrix,
    parent_set_differences,
    rescore_training,
    rescoring_network,
    with_words,
)

if TYPE_CHECKING:
    import pandas as pd

    from langboot.tasks.context import ContextScore

#: Candidate context weights of :func:`select_lambda`.
DEFAULT_LAMBDAS: tuple[float, ...] = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
#: Name of the iterated bag file in an output corpus (``data/<name>_aff_bag.txt``).
ITERATED_NAME = "sent-all_langboot_iterated"
#: The 1-best bags in an output corpus (``OUT/iterate/...``).
ONE_BEST_FILE = "sent-all_langboot_1best_aff_bag.txt"
#: A chosen hypothesis with at least this weight and a wrong bag counts as locked in.
LOCK_IN_WEIGHT = 0.9

Progress = Callable[[str], None]


# -- the spoken corpus ----------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SpokenCorpus:
    """Training descriptions with what was said, what was heard and what was done.

    Attributes
    ----------
    labeled : Dataset
        The true bags of words and each description's affordance values X.
    references : tuple of tuple of str
        The sentences said, as words.
    hypotheses : tuple of tuple of tuple of str
        Per utterance, the words of each candidate hypothesis (the N-best list, with the
        recognizer's 1-best appended when the list lacks it).
    nbests : tuple of NBest
        The same candidates as bags over the schema's words, with their ASR posteriors.
    one_best : ndarray of shape (n,), int
        Index of the recognizer's 1-best among each utterance's candidates.
    experiment : ndarray of shape (n,), int
        The experiment each description describes (fold groups).
    instructions : Instructions or None
        The judged instructions of the corpus.
    corpus : Corpus
        The corpus the descriptions came from.
    """

    labeled: Dataset
    references: tuple[tuple[str, ...], ...]
    hypotheses: tuple[tuple[tuple[str, ...], ...], ...]
    nbests: tuple[NBest, ...]
    one_best: np.ndarray
    experiment: np.ndarray
    instructions: Instructions | None
    corpus: Corpus

    def __len__(self) -> int:
        return len(self.nbests)

    @property
    def n_experiments(self) -> int:
        """Number of distinct experiments described."""
        return int(self.experiment.max()) + 1 if len(self.experiment) else 0

    def subset(self, rows: Sequence[int] | np.ndarray) -> SpokenCorpus:
        """The utterances ``rows`` (experiment ids renumbered)."""
        r = np.asarray(rows, dtype=np.int64)
        _, exp = np.unique(self.experiment[r], return_inverse=True)
        return replace(
            self,
            labeled=self.labeled.subset(r),
            references=tuple(self.references[i] for i in r),
            hypotheses=tuple(self.hypotheses[i] for i in r),
            nbests=tuple(self.nbests[i] for i in r),
            one_best=self.one_best[r],
            experiment=exp.astype(np.int64),
        )


def experiment_ids(labeled: Dataset, n_experiments: int | None) -> np.ndarray:
    """The experiment of each row of a labeled file.

    The authors' labeled file (and the demo's) is description-major: row ``i`` describes
    experiment ``i % n_experiments``. Without ``n_experiments`` (or when it does not
    divide the rows), rows with identical affordance values are taken as one experiment.
    """
    n = len(labeled)
    if n_experiments and n % n_experiments == 0:
        return np.arange(n, dtype=np.int64) % n_experiments
    _, inv = np.unique(affordance_matrix(labeled), axis=0, return_inverse=True)
    return inv.reshape(-1).astype(np.int64)


def spoken_corpus(corpus: Corpus, utterances: Sequence[Any]) -> SpokenCorpus:
    """Pair a build's utterances (:class:`langboot.speech.corpus.Utterance`) with its labels."""
    from langboot.errors import DataFormatError

    labeled = corpus.labeled
    if len(utterances) != len(labeled):
        raise DataFormatError(
            f"{len(utterances)} utterances but {len(labeled)} labeled descriptions: not the same build",
            path=corpus.root,
        )
    words = labeled.schema.word_names
    hyps, nbests, one = [], [], []
    for u in utterances:
        cands = [(tuple(w), float(p)) for w, p in u.recognition.nbest] or [(tuple(u.recognition.words), 1.0)]
        seqs = [w for w, _ in cands]
        best = tuple(u.recognition.words)
        if best not in seqs:
            # The Viterbi 1-best is not always among the lattice's N-best: keep it as a
            # candidate, with the smallest probability on the list.
            cands.append((best, min(p for _, p in cands)))
            seqs.append(best)
        hyps.append(tuple(seqs))
        one.append(seqs.index(best))
        nbests.append(NBest.from_hypotheses(cands, words))
    n_exp = None if corpus.experiments is None else len(corpus.experiments.ids)
    return SpokenCorpus(
        labeled=labeled,
        references=tuple(tuple(u.text.split()) for u in utterances),
        hypotheses=tuple(hyps),
        nbests=tuple(nbests),
        one_best=np.asarray(one, dtype=np.int64),
        experiment=experiment_ids(labeled, n_exp),
        instructions=corpus.instructions,
        corpus=corpus,
    )


def load_spoken_corpus(build: str | Path) -> SpokenCorpus:
    """Read the output folder of ``langboot speech build`` (best with ``--lattice``)."""
    from langboot.speech.corpus import read_utterances

    return spoken_corpus(read_corpus(build), read_utterances(build))


# -- settings and results -------------------------------------------------------------


@dataclass(frozen=True)
class IterateSettings:
    """How to iterate.

    Parameters
    ----------
    rounds : int
        At most this many rescoring rounds (it stops earlier when the chosen
        transcripts stop changing).
    soft : bool
        Learn from the normalised weights as expected counts instead of the best
        hypothesis.
    lam : float or None
        Context weight; None chooses it by :func:`select_lambda`.
    lambdas : tuple of float
        Candidates of :func:`select_lambda`.
    folds : int
        Cross-fitting folds of experiments (<= 1: every description is rescored by the
        model learned from all of them, in-sample).
    asr_floor : float
        Weight kept by the recognizer's own posterior (0: none).
    anneal : int
        lam grows linearly to its value over the first ``anneal`` rounds (0: at once).
    alpha : float
        Pseudo-count of the rescoring model's word CPT rows.
    control : bool
        Rescore with the affordances of a random other experiment.
    seed : int
        Seeds the fold split and the control's derangement.
    context_score : {"joint", "ratio", "prior"}
        ``"joint"`` (default): p_ASR(W_i) p(W_i | X) ** lam; ``"ratio"``: p_ASR(W_i)
        [p(W_i | X) / p(W_i)] ** lam, p(W_i) the rescoring model's marginal over the
        affordances of its training descriptions (:mod:`langboot.tasks.context`): the
        context without the word frequencies any X carries; ``"prior"``: p_ASR(W_i)
        p(W_i) ** lam, the learned word prior without context (joint = prior x ratio).
    """

    rounds: int = 5
    soft: bool = False
    lam: float | None = None
    lambdas: tuple[float, ...] = DEFAULT_LAMBDAS
    folds: int = 5
    asr_floor: float = 0.0
    anneal: int = 0
    alpha: float = DEFAULT_ALPHA
    control: bool = False
    seed: int = 0
    context_score: str = "joint"

    def __post_init__(self) -> None:
        if self.context_score not in CONTEXT_SCORES:
            raise ValueError(f"the parameter context_score of IterateSettings must be one of {CONTEXT_SCORES}; "
                             f"got {self.context_score!r}")
        if not isinstance(self.rounds, int) or self.rounds < 0:
            raise ValueError(f"the parameter rounds of IterateSettings must be an int >= 0; got {self.rounds!r}")
        if self.lam is not None and not self.lam >= 0:
            raise ValueError(f"the parameter lam of IterateSettings must be >= 0 or None; got {self.lam!r}")
        if not self.lambdas or any(not x >= 0 for x in self.lambdas):
            raise ValueError(f"the parameter lambdas of IterateSettings must be values >= 0; got {self.lambdas!r}")
        if not 0 <= self.asr_floor <= 1:
            raise ValueError(f"the parameter asr_floor of IterateSettings must be in [0, 1]; got {self.asr_floor!r}")
        if self.anneal < 0:
            raise ValueError(f"the parameter anneal of IterateSettings must be >= 0; got {self.anneal!r}")

    def lam_at(self, lam: float, round_: int) -> float:
        """lam of round ``round_`` (1-based) under annealing."""
        return lam * min(1.0, round_ / self.anneal) if self.anneal else lam

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready settings."""
        d = asdict(self)
        d["lambdas"] = list(self.lambdas)
        return d


@dataclass(frozen=True)
class TranscriptQuality:
    """The chosen transcripts against the true descriptions.

    ``word_accuracy``: (N - D - S - I) / N of the chosen hypotheses' word sequences;
    ``bag_correct``, ``false_rejection``, ``false_acceptance``: pooled bag rates
    (docs/method.md#speech-scoring); ``bag_exact``: utterances whose bag is exactly right;
    ``bag_errors``: false rejections + false acceptances, counted in words;
    ``expected_bag_errors``: the same, expected under the weights (soft; equals
    ``bag_errors`` for hard transcripts).
    """

    word_accuracy: float
    bag_correct: float
    false_rejection: float
    false_acceptance: float
    bag_exact: float
    bag_errors: int
    expected_bag_errors: float


@dataclass(frozen=True)
class LockIn:
    """Confirmation measured against the 1-best and the previous round.

    ``fixed``: bags wrong in the 1-best and right now; ``broken``: right in the 1-best
    and wrong now; ``changed``: chosen hypotheses that differ from the previous
    round's; ``locked``: wrong bags whose hypothesis the rescoring gave weight
    >= :data:`LOCK_IN_WEIGHT` (confidently confirmed errors); ``wrong_weight``: the mean
    weight of the chosen hypothesis over the wrong bags.
    """

    fixed: int
    broken: int
    changed: int
    locked: int
    wrong_weight: float


@dataclass(frozen=True)
class Learning:
    """Accuracy on the judged instructions of the models learned from one round."""

    with_affordances: dict[str, float]
    without_affordances: dict[str, float]


@dataclass(frozen=True)
class Refusals:
    """Impossible and contradictory requests (the demo world's built-in ones).

    ``refused``: instructions whose evidence the model gives probability 0 (it would
    answer *impossible*); ``soft``/``hard``: accuracy against the world's ground truth;
    ``possible_refused`` of ``possible_n``: the built-in instructions of the other kinds
    (all possible) that the model refuses all the same (a model that refuses everything
    is no better at noticing impossible requests).
    """

    n: int
    refused: int
    soft: float
    hard: float
    refused_texts: tuple[str, ...]
    possible_n: int = 0
    possible_refused: int = 0


@dataclass(frozen=True)
class RoundRecord:
    """One round (round 0: the 1-best)."""

    round: int
    lam: float
    transcripts: TranscriptQuality
    learning: Learning | None
    refusals: Refusals | None
    lock_in: LockIn
    structure_differences: dict[str, tuple[tuple[str, ...], tuple[str, ...]]]
    n_arcs: int


@dataclass(frozen=True)
class Reference:
    """The model learned from the true descriptions (transcriptions)."""

    learning: Learning | None
    refusals: Refusals | None
    n_arcs: int


@dataclass(frozen=True)
class Oracle:
    """The most accurate transcripts the N-best lists hold, and the model learned from them.

    The oracle picks, from each utterance's candidates, the one whose bag of words has
    the fewest wrong words against the true description (the earliest in the
    recognizer's ranking on a tie). It uses the truth, so it is a ceiling on transcript
    accuracy, not a method: no rescoring of the same lists chooses transcripts with
    fewer wrong words. It is no bound on what is learned: transcripts with more errors,
    placed elsewhere, can give a model that scores or refuses differently.
    """

    transcripts: TranscriptQuality
    learning: Learning | None
    refusals: Refusals | None
    structure_differences: dict[str, tuple[tuple[str, ...], tuple[str, ...]]]
    n_arcs: int


@dataclass(frozen=True)
class RefusalGap:
    """A request the transcriptions' model refuses (probability 0) and a model does not.

    Attributes
    ----------
    text : str
    configurations : int
        Distinct affordance configurations of the training descriptions under which every
        word of the request has probability > 0 in the model (one is enough to make the
        request possible).
    words : dict
        Per request word: ``parents`` in the model, ``reference_parents`` in the
        transcriptions' model, and ``false``: training descriptions, under the parent
        values of those configurations, whose transcript has the word though it was not
        said (the wrong transcripts that filled the maximum-likelihood zero cells).
    """

    text: str
    configurations: int
    words: dict[str, dict[str, Any]]


@dataclass(frozen=True, eq=False)
class IterateResult:
    """Everything one iteration run measured.

    Attributes
    ----------
    settings : IterateSettings
    lam : float
        The context weight used (chosen or given).
    lambda_scores : dict of float to float
        Held-out log-likelihood of each candidate (empty when lam was given).
    rounds : tuple of RoundRecord
        Round 0 (1-best) first.
    reference : Reference
    converged : bool
        The chosen transcripts stopped changing before ``settings.rounds``.
    chosen : ndarray of shape (n,), int
        The final chosen hypothesis of each utterance.
    weights : list of ndarray
        The final weights of each utterance's hypotheses.
    dataset : Dataset
        The final transcripts as bags (the chosen hypotheses).
    refusal_gaps : tuple of RefusalGap
        The requests the transcriptions' model refuses and the last round's model does
        not, with the wrong transcripts that made them possible (:func:`refusal_gaps`).
    oracle : Oracle or None
        What the best choice among the same candidates gives (:func:`nbest_oracle`).
    """

    settings: IterateSettings
    lam: float
    lambda_scores: dict[float, float]
    rounds: tuple[RoundRecord, ...]
    reference: Reference
    converged: bool
    chosen: np.ndarray
    weights: list[np.ndarray]
    dataset: Dataset
    refusal_gaps: tuple[RefusalGap, ...] = ()
    oracle: Oracle | None = None

    @property
    def first(self) -> RoundRecord:
        """The first round (the 1-best recognizer output, before any rescoring)."""
        return self.rounds[0]

    @property
    def last(self) -> RoundRecord:
        """The last round."""
        return self.rounds[-1]

    def rounds_frame(self) -> pd.DataFrame:
        """One row per round (and one for the transcriptions' model): transcripts, lock-in, learning."""
        import pandas as pd

        rows = []
        for r in self.rounds:
            lk = r.lock_in
            rows.append({
                "round": "1-best" if r.round == 0 else str(r.round), "lambda": r.lam,
                **_transcript_cells(r.transcripts),
                "changed": lk.changed, "fixed": lk.fixed, "broken": lk.broken, "locked": lk.locked,
                **_learning_cells(r.learning), **_refusal_cells(r.refusals),
                "parent sets differing": len(r.structure_differences), "arcs": r.n_arcs,
            })
        orc = self.oracle
        if orc is not None:
            rows.append({"round": "N-best oracle", **_transcript_cells(orc.transcripts),
                         **_learning_cells(orc.learning), **_refusal_cells(orc.refusals),
                         "parent sets differing": len(orc.structure_differences), "arcs": orc.n_arcs})
        ref = self.reference
        rows.append({"round": "transcriptions", "word accuracy": 1.0, "bag correct": 1.0, "FR": 0.0, "FA": 0.0,
                     "bags exact": 1.0, "bag errors": 0, **_learning_cells(ref.learning),
                     **_refusal_cells(ref.refusals), "parent sets differing": 0, "arcs": ref.n_arcs})
        return pd.DataFrame(rows)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields: settings, the chosen lambda and its scores, convergence, rounds."""
        return {
            "settings": self.settings.to_dict(),
            "lam": self.lam,
            "lambda_scores": {str(k): v for k, v in self.lambda_scores.items()},
            "converged": self.converged,
            "reference": _plain(self.reference),
            "rounds": [_plain(r) for r in self.rounds],
            "refusal_gaps": [_plain(g) for g in self.refusal_gaps],
            "oracle": None if self.oracle is None else _plain(self.oracle),
        }


def _transcript_cells(q: TranscriptQuality) -> dict[str, float | int]:
    return {"word accuracy": q.word_accuracy, "bag correct": q.bag_correct, "FR": q.false_rejection,
            "FA": q.false_acceptance, "bags exact": q.bag_exact, "bag errors": q.bag_errors}


def _refusal_cells(rf: Refusals | None) -> dict[str, str | None]:
    return {"refused": None if rf is None else f"{rf.refused}/{rf.n}",
            "possible refused": None if rf is None else f"{rf.possible_refused}/{rf.possible_n}"}


def _learning_cells(le: Learning | None) -> dict[str, float | None]:
    keys = ("soft", "hard", "soft w/o aff", "hard w/o aff")
    if le is None:
        return dict.fromkeys(keys)
    return dict(zip(keys, (le.with_affordances["soft"], le.with_affordances["hard"],
                           le.without_affordances["soft"], le.without_affordances["hard"]), strict=True))


def _tidy(frame: pd.DataFrame) -> pd.DataFrame:
    """Counts as integers even where a row has none (pandas' nullable Int64)."""
    out = frame.copy()
    for c in out.columns:
        col = out[c]
        if col.dtype.kind == "f" and col.notna().any() and (col.dropna() % 1 == 0).all() and c != "lambda":
            out[c] = col.astype("Int64")
    return out


def _records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    """Rows as JSON-able dicts (missing cells None, not NaN)."""
    import pandas as pd

    return [{k: (None if v is pd.NA or (isinstance(v, float) and v != v) else _plain(v)) for k, v in row.items()}
            for row in frame.to_dict("records")]


def _plain(obj: Any) -> Any:
    if hasattr(obj, "__dataclass_fields__"):
        return {k: _plain(v) for k, v in asdict(obj).items()}
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# -- the pieces ---------------------------------------------------------------------


def _fit(dataset: Dataset, presence: np.ndarray, soft: bool, with_affordances: bool = True) -> WordAffordanceModel:
    model = WordAffordanceModel(with_affordances=with_affordances)
    if soft:
        return model.fit(dataset, word_confidences=presence)
    return model.fit(dataset)


def _folds(experiment: np.ndarray, k: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Row indices of each fold; experiments are dealt to folds in a random order.

    At most one fold per experiment (fewer experiments than ``k``: one each).
    """
    groups = np.unique(experiment)
    k = min(k, len(groups))
    order = rng.permutation(groups)
    fold_of = np.empty(groups.max() + 1, dtype=np.int64)
    fold_of[order] = np.arange(len(order)) % k
    f = fold_of[experiment]
    return [np.flatnonzero(f == j) for j in range(k)]


def derangement(n: int, rng: np.random.Generator) -> np.ndarray:
    """A random permutation of ``range(n)`` with no fixed point (n >= 2)."""
    if n < 2:
        raise ValueError(f"a derangement needs at least 2 experiments; got {n}")
    while True:
        p = rng.permutation(n)
        if not (p == np.arange(n)).any():
            return p


def _context(spoken: SpokenCorpus, control_map: np.ndarray | None) -> np.ndarray:
    """The affordances each description is rescored with (its own, or the control's)."""
    x = affordance_matrix(spoken.labeled)
    if control_map is None:
        return x
    first = np.full(spoken.n_experiments, -1, dtype=np.int64)
    for i in range(len(spoken) - 1, -1, -1):
        first[spoken.experiment[i]] = i
    return x[first[control_map[spoken.experiment]]]


def _rescore(
    spoken: SpokenCorpus,
    presence: np.ndarray,
    context: np.ndarray,
    lam: float,
    settings: IterateSettings,
    rng: np.random.Generator,
    rows: np.ndarray | None = None,
) -> TrainingRescore:
    """One rescoring of ``rows`` (default all), cross-fitted over their experiments."""
    rows = np.arange(len(spoken)) if rows is None else rows
    nb = [spoken.nbests[i] for i in rows]
    weights: list[np.ndarray] = [np.empty(0)] * len(rows)
    lls: list[np.ndarray] = [np.empty(0)] * len(rows)
    marg = np.empty(len(rows))
    k = settings.folds
    parts = [np.arange(len(rows))] if k <= 1 else _folds(spoken.experiment[rows], k, rng)
    for part in parts:
        train = np.arange(len(rows)) if k <= 1 else np.setdiff1d(np.arange(len(rows)), part)
        if len(train) == 0 or len(part) == 0:
            continue
        tr = rows[train]
        ds = with_words(spoken.labeled.subset(tr), presence[tr] >= 0.5)
        model = _fit(ds, presence[tr], settings.soft)
        net = rescoring_network(ds, model.structure_, word_confidences=presence[tr] if settings.soft else None,
                                alpha=settings.alpha)
        # The ratio's marginal p(W) is over the experiments the model was learned from
        # (their true affordances, also in the control).
        r = rescore_training(net, context[rows[part]], [nb[j] for j in part], lam, asr_floor=settings.asr_floor,
                             score=cast("ContextScore", settings.context_score), background=affordance_matrix(ds))
        for j, w, ll, m in zip(part, r.weights, r.log_likelihoods, r.marginal, strict=True):
            weights[j], lls[j], marg[j] = w, ll, m
    return TrainingRescore(weights, lls, marg)


def _presence(spoken: SpokenCorpus, weights: Sequence[np.ndarray], soft: bool) -> np.ndarray:
    if soft:
        return np.clip(np.stack([w @ nb.presence for w, nb in zip(weights, spoken.nbests, strict=True)]), 0.0, 1.0)
    return np.stack([nb.presence[int(np.argmax(w))] for w, nb in zip(weights, spoken.nbests, strict=True)]).astype(
        np.float64
    )


def _one_best_weights(spoken: SpokenCorpus) -> list[np.ndarray]:
    out = []
    for nb, b in zip(spoken.nbests, spoken.one_best, strict=True):
        w = np.zeros(len(nb))
        w[b] = 1.0
        out.append(w)
    return out


def select_lambda(
    spoken: SpokenCorpus,
    settings: IterateSettings,
    *,
    control_map: np.ndarray | None = None,
) -> tuple[float, dict[float, float]]:
    """The lam of highest held-out likelihood on training experiments (module docstring).

    Returns
    -------
    (lam, scores)
        ``scores[lam]`` is the summed held-out log sum_i p_ASR(W_i) p(W_i | X).
    """
    rng = np.random.default_rng([settings.seed, 1])
    k = max(settings.folds, 2)
    outer = _folds(spoken.experiment, k, rng)
    start = _presence(spoken, _one_best_weights(spoken), soft=False)
    context = _context(spoken, control_map)
    truth_x = affordance_matrix(spoken.labeled)
    scores: dict[float, float] = {}
    for lam in settings.lambdas:
        total = 0.0
        inner_rng = np.random.default_rng([settings.seed, 2])
        for held in outer:
            rows = np.setdiff1d(np.arange(len(spoken)), held)
            r = _rescore(spoken, start, context, lam, settings, inner_rng, rows)
            pres = _presence(spoken.subset(rows), r.weights, settings.soft)
            ds = with_words(spoken.labeled.subset(rows), pres >= 0.5)
            model = _fit(ds, pres, settings.soft)
            net = rescoring_network(ds, model.structure_, word_confidences=pres if settings.soft else None,
                                    alpha=settings.alpha)
            # Held-out evidence is scored with the true context: the criterion asks
            # which training transcripts make the best model of the robot's world.
            ev = rescore_training(net, truth_x[held], [spoken.nbests[i] for i in held], 1.0)
            total += float(ev.marginal.sum())
        scores[float(lam)] = total
    best = max(scores.items(), key=lambda kv: (kv[1], -kv[0]))[0]
    return best, scores


def transcript_quality(
    spoken: SpokenCorpus, chosen: np.ndarray, presence: np.ndarray | None = None
) -> TranscriptQuality:
    """Score chosen hypotheses (and, optionally, expected presence) against the truth."""
    from langboot.speech.scoring import bag_scores, word_accuracy

    words = np.asarray(spoken.labeled.schema.word_names, dtype=object)
    truth = spoken.labeled.word_matrix.astype(bool)
    hyp_pres = np.stack([nb.presence[c] for nb, c in zip(spoken.nbests, chosen, strict=True)])
    ref_bags = [frozenset(words[r].tolist()) for r in truth]
    hyp_bags = [frozenset(words[h].tolist()) for h in hyp_pres]
    bags = bag_scores(ref_bags, hyp_bags, len(words))
    acc = word_accuracy(spoken.references, [spoken.hypotheses[i][c] for i, c in enumerate(chosen)])
    errors = int((hyp_pres != truth).sum())
    est = hyp_pres if presence is None else presence
    expected = float(np.abs(np.asarray(est, dtype=np.float64) - truth).sum())
    return TranscriptQuality(
        word_accuracy=acc.accuracy, bag_correct=bags.correct, false_rejection=bags.false_rejection,
        false_acceptance=bags.false_acceptance, bag_exact=float((hyp_pres == truth).all(axis=1).mean()),
        bag_errors=errors, expected_bag_errors=expected,
    )


def _learning(model: WordAffordanceModel, baseline: WordAffordanceModel, ins: Instructions | None) -> Learning | None:
    if ins is None:
        return None
    ours, base = evaluate(model, ins), evaluate(baseline, ins)
    return Learning({"soft": ours.soft, "hard": ours.hard}, {"soft": base.soft, "hard": base.hard})


_REFUSABLE = ("impossible", "contradictory")


def impossible_instructions(*, possible: bool = False) -> Instructions:
    """The demo world's built-in impossible and contradictory instructions, with ground truth.

    ``possible=True``: the built-in instructions of every other kind instead.
    """
    from langboot.world.instructions import BUILTIN_INSTRUCTIONS, make_instructions

    return make_instructions(tuple(t for t, k in BUILTIN_INSTRUCTIONS if (k in _REFUSABLE) != possible))


def refusals(model: WordAffordanceModel, ins: Instructions, possible: Instructions | None = None) -> Refusals:
    """How many of ``ins`` the model refuses (evidence of probability 0), and its accuracy.

    ``possible``: requests that should not be refused (default: the other built-in ones).
    """
    ev = evaluate(model, ins)
    pos = impossible_instructions(possible=True) if possible is None else possible
    pev = evaluate(model, pos)
    return Refusals(
        n=len(ins), refused=int(ev.impossible.sum()), soft=ev.soft, hard=ev.hard,
        refused_texts=tuple(t for t, r in zip(ins.texts, ev.impossible, strict=True) if r),
        possible_n=len(pos), possible_refused=int(pev.impossible.sum()),
    )


def refusal_gaps(
    model: WordAffordanceModel,
    reference: WordAffordanceModel,
    heard: Dataset,
    truth: Dataset,
    ins: Instructions,
) -> tuple[RefusalGap, ...]:
    """Why ``model`` (learned from ``heard``) answers requests that ``reference`` refuses.

    Refusal needs probability 0 under every affordance configuration, and with maximum
    likelihood word CPTs one transcript with a word that was not said fills a zero
    cell. For each request of ``ins`` refused by ``reference`` and not by ``model``,
    the training configurations that make it possible and, per word, the wrong
    transcripts behind them (:class:`RefusalGap`).
    """
    from langboot.bn.model import WordEvidence
    from langboot.tasks.context import word_presence_probabilities

    ev_ref, ev = evaluate(reference, ins), evaluate(model, ins)
    schema = truth.schema
    x = affordance_matrix(truth)
    configs = np.unique(x, axis=0)
    p = np.nan_to_num(word_presence_probabilities(model.network_, configs), nan=0.0)
    col = {a: j for j, a in enumerate(schema.affordance_names)}
    pos = {w: k for k, w in enumerate(schema.word_names)}
    said, got = truth.word_matrix.astype(bool), heard.word_matrix.astype(bool)
    out = []
    for text, r_ref, r in zip(ins.texts, ev_ref.impossible, ev.impossible, strict=True):
        if not r_ref or r:
            continue
        words = WordEvidence.from_text(text, schema.word_names).words
        allowed = configs[np.all([p[:, pos[w]] > 0 for w in words], axis=0)] if words else configs
        info: dict[str, dict[str, Any]] = {}
        for w in words:
            ps = model.structure_.parents_of(w)
            cols = [col[a] for a in ps]
            keys = {tuple(c[cols]) for c in allowed}
            rows = np.array([tuple(v) in keys for v in x[:, cols]]) if cols else np.ones(len(x), dtype=bool)
            k = pos[w]
            info[w] = {"parents": list(ps), "reference_parents": list(reference.structure_.parents_of(w)),
                       "false": int((rows & got[:, k] & ~said[:, k]).sum())}
        out.append(RefusalGap(text, len(allowed), info))
    return tuple(out)


def nbest_oracle(spoken: SpokenCorpus) -> np.ndarray:
    """Per utterance, the candidate with the fewest wrong words against the true bag.

    Ties go to the earliest candidate (the recognizer's own ranking). A ceiling on the
    transcript accuracy of every rescoring of these lists (:class:`Oracle`): it looks at
    the truth.
    """
    truth = spoken.labeled.word_matrix.astype(bool)
    return np.array([int(np.argmin((nb.presence != t).sum(axis=1))) for nb, t in zip(spoken.nbests, truth,
                                                                                    strict=True)],
                    dtype=np.int64)


def _oracle(spoken: SpokenCorpus, ref_model: WordAffordanceModel, impossible: Instructions) -> Oracle:
    chosen = nbest_oracle(spoken)
    pres = np.stack([nb.presence[c] for nb, c in zip(spoken.nbests, chosen, strict=True)])
    ds = with_words(spoken.labeled, pres)
    model = _fit(ds, pres, soft=False)
    words = spoken.labeled.schema.word_names
    return Oracle(
        transcripts=transcript_quality(spoken, chosen),
        learning=_learning(model, _fit(ds, pres, soft=False, with_affordances=False), spoken.instructions),
        refusals=refusals(model, impossible),
        structure_differences=dict(parent_set_differences(model.structure_, ref_model.structure_, words)),
        n_arcs=len(model.structure_.arcs),
    )


def _wrong(spoken: SpokenCorpus, chosen: np.ndarray) -> np.ndarray:
    truth = spoken.labeled.word_matrix.astype(bool)
    return np.array([(nb.presence[c] != t).any() for nb, c, t in zip(spoken.nbests, chosen, truth, strict=True)])


# -- the loop -----------------------------------------------------------------------


def iterate(
    spoken: SpokenCorpus,
    settings: IterateSettings | None = None,
    *,
    impossible: Instructions | None = None,
    progress: Progress | None = None,
) -> IterateResult:
    """Run the iteration (see the module docstring).

    Parameters
    ----------
    spoken : SpokenCorpus
    settings : IterateSettings, optional
    impossible : Instructions, optional
        Requests to count refusals on (default :func:`impossible_instructions`).
    progress : callable(str), optional
        Called with the name of each step.
    """
    settings = settings or IterateSettings()
    step = progress or (lambda _: None)
    ins = spoken.instructions
    impossible = impossible_instructions() if impossible is None else impossible
    rng = np.random.default_rng(settings.seed)
    control_map = derangement(spoken.n_experiments, np.random.default_rng([settings.seed, 3])) if settings.control \
        else None
    context = _context(spoken, control_map)

    step("learning from the true descriptions")
    truth = spoken.labeled
    ref_model = WordAffordanceModel().fit(truth)
    reference = Reference(
        _learning(ref_model, WordAffordanceModel(with_affordances=False).fit(truth), ins),
        refusals(ref_model, impossible), len(ref_model.structure_.arcs),
    )
    lambda_scores: dict[float, float] = {}
    if settings.lam is None:
        step("choosing lambda by held-out likelihood")
        lam, lambda_scores = select_lambda(spoken, settings, control_map=control_map)
    else:
        lam = float(settings.lam)

    words = truth.schema.word_names
    one = _one_best_weights(spoken)
    weights = one
    chosen = spoken.one_best.copy()
    first_wrong = _wrong(spoken, chosen)
    prev = chosen
    records: list[RoundRecord] = []
    converged = False
    for r in range(settings.rounds + 1):
        presence = _presence(spoken, weights, settings.soft)
        hard_pres = _presence(spoken, weights, soft=False)
        step(f"round {r}: learning")
        ds = with_words(truth, hard_pres >= 0.5)
        model = _fit(ds, presence, settings.soft)
        baseline = _fit(ds, presence, settings.soft, with_affordances=False)
        wrong = _wrong(spoken, chosen)
        wmax = np.array([w[c] for w, c in zip(weights, chosen, strict=True)])
        records.append(RoundRecord(
            round=r,
            lam=0.0 if r == 0 else settings.lam_at(lam, r),
            transcripts=transcript_quality(spoken, chosen, presence if settings.soft else None),
            learning=_learning(model, baseline, ins),
            refusals=refusals(model, impossible),
            lock_in=LockIn(
                fixed=int((first_wrong & ~wrong).sum()), broken=int((~first_wrong & wrong).sum()),
                changed=int((chosen != prev).sum()), locked=int((wrong & (wmax >= LOCK_IN_WEIGHT)).sum()),
                wrong_weight=float(wmax[wrong].mean()) if wrong.any() else 0.0,
            ),
            structure_differences=dict(parent_set_differences(model.structure_, ref_model.structure_, words)),
            n_arcs=len(model.structure_.arcs),
        ))
        if r > 0 and not (chosen != prev).any():
            converged = True
            break
        if r == settings.rounds:
            break
        step(f"round {r + 1}: rescoring")
        res = _rescore(spoken, presence, context, settings.lam_at(lam, r + 1), settings, rng)
        prev = chosen
        weights = res.weights
        chosen = res.best
    final = with_words(truth, _presence(spoken, weights, soft=False) >= 0.5)
    gaps = refusal_gaps(model, ref_model, final, truth, impossible)
    step("the N-best oracle")
    oracle = _oracle(spoken, ref_model, impossible)
    return IterateResult(settings, lam, lambda_scores, tuple(records), reference, converged, chosen, weights, final,
                         gaps, oracle)


# -- the study: real runs, controls, lock-in, seeds ---------------------------------


@dataclass(frozen=True)
class SeedSummary:
    """Mean and standard deviation (ddof=1) over seeds of the fold split."""

    seeds: tuple[int, ...]
    values: dict[str, tuple[float, ...]]

    def mean(self, key: str) -> float:
        """Mean over the seeds of one figure."""
        return float(np.mean(self.values[key]))

    def std(self, key: str) -> float:
        """Sample standard deviation over the seeds of one figure (0 for a single seed)."""
        v = self.values[key]
        return float(np.std(v, ddof=1)) if len(v) > 1 else 0.0


@dataclass(frozen=True, eq=False)
class IterateStudy:
    """The runs the report shows (see :func:`iterate_study`)."""

    runs: dict[str, IterateResult]
    seeds: dict[str, SeedSummary]
    impossible_corpus: dict[str, IterateResult] = field(default_factory=dict)

    def runs_frame(self) -> pd.DataFrame:
        """The last round of every run (seed of the study), and the spread over seeds."""
        import pandas as pd

        rows = []
        for name, r in self.runs.items():
            f, last = r.first.transcripts, r.last.transcripts
            rows.append({
                "run": name, "lambda": r.lam, "rounds": r.last.round, "converged": r.converged,
                "bag errors": last.bag_errors,
                "vs 1-best": last.bag_errors / f.bag_errors - 1 if f.bag_errors else None,
                "word accuracy": last.word_accuracy, **_learning_cells(r.last.learning),
                "refused": None if r.last.refusals is None else f"{r.last.refusals.refused}/{r.last.refusals.n}",
                "locked": r.last.lock_in.locked, "broken": r.last.lock_in.broken,
            })
        for name, sm in self.seeds.items():
            rows.append({
                "run": f"{name}, {len(sm.seeds)} seeds (mean ± sd)", "lambda": f"{sm.mean('lam'):.2f}",
                "bag errors": f"{sm.mean('bag_errors'):.0f} ± {sm.std('bag_errors'):.0f}",
                "word accuracy": f"{sm.mean('word_accuracy'):.4f} ± {sm.std('word_accuracy'):.4f}",
                **({"soft": f"{sm.mean('soft'):.3f} ± {sm.std('soft'):.3f}",
                    "hard": f"{sm.mean('hard'):.3f} ± {sm.std('hard'):.3f}"} if "soft" in sm.values else {}),
            })
        for name, r in self.impossible_corpus.items():
            for label, rec in (("1-best", r.first), ("iterated", r.last)):
                rf = rec.refusals
                rows.append({"run": f"demo world, {name}: {label}", "lambda": r.lam if label == "iterated" else 0.0,
                             "rounds": rec.round, "bag errors": rec.transcripts.bag_errors,
                             "word accuracy": rec.transcripts.word_accuracy, **_learning_cells(rec.learning),
                             "refused": None if rf is None else f"{rf.refused}/{rf.n}"})
            rf = r.reference.refusals
            rows.append({"run": f"demo world, {name}: transcriptions", "bag errors": 0,
                         **_learning_cells(r.reference.learning),
                         "refused": None if rf is None else f"{rf.refused}/{rf.n}"})
        return pd.DataFrame(rows)

    def goals(self) -> dict[str, Any]:
        """Issue 12's goals, measured on the last round of each run (never the best one).

        ``bag_error_reduction``: 1 - bag errors / the 1-best's (goal >= 0.30);
        ``soft_gap_recovered``: (iterated - 1-best) / (transcriptions - 1-best) soft
        accuracy (goal >= 0.5); ``hard_not_lower``: iterated hard >= 1-best hard;
        ``refuses_as_well``: refused impossible requests >= the transcriptions' model's;
        ``control_bag_errors`` / ``control_soft``: the control's (must not help).
        ``hard-control-vs-context-free``: the hard run, its control and the iteration
        without context of the same score (``hard-prior`` for ``joint``: the word prior
        alone; ``hard-asr-only`` for ``ratio``: the N-best's own ranking), as
        [true X, random X, no context] bag errors and soft accuracy, and whether the
        random X (``control_fewer_bag_errors``, ``control_higher_soft``) and the true X
        (``context_fewer_bag_errors``) beat the context-free run.
        ``oracle_bag_errors``, ``oracle_soft``, ``oracle_refused`` and
        ``oracle_refuses_as_well``: the same measures for the N-best oracle
        (:class:`Oracle`): the most accurate transcripts any rescoring of the same lists
        can choose.
        """
        out: dict[str, Any] = {}
        for name, r in self.runs.items():
            f, last, ref = r.first, r.last, r.reference
            g: dict[str, Any] = {
                "rounds": last.round,
                "bag_errors": [f.transcripts.bag_errors, last.transcripts.bag_errors],
                "bag_error_reduction": 1 - last.transcripts.bag_errors / f.transcripts.bag_errors
                if f.transcripts.bag_errors else None,
            }
            if last.learning is not None and f.learning is not None and ref.learning is not None:
                s0, s1 = f.learning.with_affordances["soft"], last.learning.with_affordances["soft"]
                sr = ref.learning.with_affordances["soft"]
                g["soft"] = [s0, s1, sr]
                g["hard"] = [f.learning.with_affordances["hard"], last.learning.with_affordances["hard"],
                             ref.learning.with_affordances["hard"]]
                g["soft_gap_recovered"] = (s1 - s0) / (sr - s0) if sr != s0 else None
                g["hard_not_lower"] = g["hard"][1] >= g["hard"][0]
            if last.refusals is not None and ref.refusals is not None:
                g["refused"] = [f.refusals.refused if f.refusals else None, last.refusals.refused,
                                ref.refusals.refused, last.refusals.n]
                g["refuses_as_well"] = last.refusals.refused >= ref.refusals.refused
            orc = r.oracle
            if orc is not None:
                # The most accurate transcripts these lists hold (chosen with the truth).
                g["oracle_bag_errors"] = orc.transcripts.bag_errors
                if orc.refusals is not None and ref.refusals is not None:
                    g["oracle_refused"] = orc.refusals.refused
                    g["oracle_refuses_as_well"] = orc.refusals.refused >= ref.refusals.refused
                if orc.learning is not None:
                    g["oracle_soft"] = orc.learning.with_affordances["soft"]
            out[name] = g
        real, ctrl = self.runs.get("hard"), self.runs.get("hard-control")
        score = None if real is None else real.settings.context_score
        free = self.runs.get({"joint": "hard-prior", "ratio": "hard-asr-only"}.get(score or "", ""))
        if real is not None and ctrl is not None and free is not None:
            runs3 = (real.last, ctrl.last, free.last)
            bag = [x.transcripts.bag_errors for x in runs3]
            les = [x.learning for x in runs3]
            soft = [le.with_affordances["soft"] for le in les if le is not None]
            out["hard-control-vs-context-free"] = {
                "score": score, "context_free_run": "hard-prior" if score == "joint" else "hard-asr-only",
                "bag_errors": bag, "soft": soft if len(soft) == 3 else None,
                "control_fewer_bag_errors": bag[1] < bag[2],
                "control_higher_soft": soft[1] > soft[2] if len(soft) == 3 else None,
                "context_fewer_bag_errors": bag[0] < bag[2],
            }
        for name, r in self.impossible_corpus.items():
            last, ref = r.last, r.reference
            if last.refusals is not None and ref.refusals is not None and r.first.refusals is not None:
                out[f"demo-world-{name}"] = {
                    "refused": [r.first.refusals.refused, last.refusals.refused, ref.refusals.refused,
                                last.refusals.n],
                    "possible_refused": [r.first.refusals.possible_refused, last.refusals.possible_refused,
                                         ref.refusals.possible_refused, last.refusals.possible_n],
                    "refuses_as_well": last.refusals.refused >= ref.refusals.refused,
                    "bag_errors": [r.first.transcripts.bag_errors, last.transcripts.bag_errors],
                }
                orc = r.oracle
                if orc is not None and orc.refusals is not None:
                    out[f"demo-world-{name}"].update({
                        "oracle_bag_errors": orc.transcripts.bag_errors, "oracle_refused": orc.refusals.refused,
                        "oracle_possible_refused": orc.refusals.possible_refused,
                        "oracle_refuses_as_well": orc.refusals.refused >= ref.refusals.refused,
                    })
        return out

    def tables(self) -> dict[str, pd.DataFrame]:
        """What the report shows: the rounds of the hard and soft runs, and all runs."""
        out = {f"rounds_{k}": _tidy(self.runs[k].rounds_frame()) for k in ("hard", "soft") if k in self.runs}
        out["runs"] = _tidy(self.runs_frame())
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields: goals, tables, runs and per-seed values."""
        return {
            "goals": self.goals(),
            "tables": {k: _records(f) for k, f in self.tables().items()},
            "runs": {k: v.to_dict() for k, v in self.runs.items()},
            "seeds": {k: {"seeds": list(v.seeds), "values": {a: list(b) for a, b in v.values.items()}}
                      for k, v in self.seeds.items()},
            "impossible_corpus": {k: v.to_dict() for k, v in self.impossible_corpus.items()},
        }


def _final_values(r: IterateResult) -> dict[str, float]:
    last = r.last
    out = {"bag_errors": float(last.transcripts.bag_errors), "word_accuracy": last.transcripts.word_accuracy,
           "lam": r.lam, "rounds": float(last.round)}
    if last.learning is not None:
        out["soft"] = last.learning.with_affordances["soft"]
        out["hard"] = last.learning.with_affordances["hard"]
    return out


def iterate_study(
    spoken: SpokenCorpus,
    *,
    rounds: int = 5,
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    impossible_spoken: SpokenCorpus | None = None,
    n_jobs: int = 1,
    progress: Progress | None = None,
    context_score: str = "joint",
) -> IterateStudy:
    """Hard and soft iteration, their controls, an in-sample run, and seeds.

    Runs (keys of :attr:`IterateStudy.runs`): ``hard`` and ``soft`` (cross-fitted,
    lam chosen by :func:`select_lambda`, seed ``seeds[0]``); ``hard-control`` and
    ``soft-control`` (the same lam, context of a random other experiment);
    ``hard-in-sample`` (no cross-fitting, the same lam: lock-in without the guard);
    ``hard-floor`` (cross-fitted with an ASR floor of 0.2); ``hard-asr-only`` (lam = 0:
    the N-best list's own best, no context at all). :attr:`IterateStudy.seeds`
    summarises ``hard`` and ``soft`` over ``seeds`` (fold split and lam choice).
    Every run uses ``context_score`` (:class:`IterateSettings`); ``hard-prior`` (the same
    lam, score ``"prior"``: the learned word prior p(W) alone, no context) is added for
    the other scores: with ``"joint"`` it is what the random-X control should be close to.
    With ``impossible_spoken`` (e.g. the demo world's spoken corpus), ``hard`` and
    ``soft`` are also run on it (:attr:`IterateStudy.impossible_corpus`).
    """
    from langboot._parallel import Parallel, delayed

    step = progress or (lambda _: None)
    base = IterateSettings(rounds=rounds, seed=seeds[0], context_score=context_score)
    step("hard and soft iteration")
    main = Parallel(n_jobs=n_jobs)(
        delayed(iterate)(spoken, replace(base, soft=s)) for s in (False, True)
    )
    runs = {"hard": main[0], "soft": main[1]}
    lam = {"hard": main[0].lam, "soft": main[1].lam}
    step("controls, in-sample run, ASR floor")
    variants = {
        "hard-control": replace(base, lam=lam["hard"], control=True),
        "soft-control": replace(base, soft=True, lam=lam["soft"], control=True),
        "hard-in-sample": replace(base, lam=lam["hard"], folds=1),
        "hard-floor": replace(base, lam=lam["hard"], asr_floor=0.2),
        "hard-asr-only": replace(base, lam=0.0),
    }
    if context_score != "prior":
        variants["hard-prior"] = replace(base, lam=lam["hard"], context_score="prior")
    out = Parallel(n_jobs=n_jobs)(delayed(iterate)(spoken, s) for s in variants.values())
    runs.update(dict(zip(variants, out, strict=True)))
    step("seeds")
    rest = [(s, soft) for s in seeds[1:] for soft in (False, True)]
    more = Parallel(n_jobs=n_jobs)(delayed(iterate)(spoken, replace(base, seed=s, soft=soft)) for s, soft in rest)
    summaries: dict[str, SeedSummary] = {}
    for name, soft in (("hard", False), ("soft", True)):
        rs = [runs[name]] + [r for (s, sf), r in zip(rest, more, strict=True) if sf == soft]
        vals = [_final_values(r) for r in rs]
        summaries[name] = SeedSummary(tuple(seeds), {k: tuple(v[k] for v in vals) for k in vals[0]})
    extra: dict[str, IterateResult] = {}
    if impossible_spoken is not None:
        step("the impossible-request corpus")
        res = Parallel(n_jobs=n_jobs)(
            delayed(iterate)(impossible_spoken, replace(base, soft=s)) for s in (False, True)
        )
        extra = {"hard": res[0], "soft": res[1]}
    return IterateStudy(runs, summaries, extra)


# -- output corpus ------------------------------------------------------------------


def write_iterated(result: IterateResult, spoken: SpokenCorpus, out: str | Path) -> Path:
    """Write the iterated corpus in the authors' layout (``--data OUT`` works everywhere).

    ``OUT/config/...``, ``OUT/data/<labeled>_aff_bag.txt`` (the true descriptions),
    ``OUT/data/sent-all_langboot_iterated_aff_bag.txt`` (the final chosen transcripts:
    the corpus's recognized set), the judged instructions when the build had them,
    ``OUT/iterate/result.json`` (every round) and ``OUT/iterate/weights.jsonl`` (per
    utterance: its candidates, ASR posteriors and final weights; the soft variant's
    expected counts).
    """
    from langboot._io import write_text_atomic

    out = Path(out)
    corpus = spoken.corpus
    name = corpus.labeled_name or "sent-1-5_lab"
    write_corpus(
        Corpus(out, spoken.labeled.schema, {name: spoken.labeled, ITERATED_NAME: result.dataset},
               corpus.experiments, corpus.instructions),
        out,
    )
    from langboot.data.io import write_bag_dataset

    # The recognizer's 1-best bags beside it (not in data/, where the iterated set is the
    # corpus's recognized one): ``reproduce --iterated OUT`` shows both.
    one = with_words(spoken.labeled, np.stack([nb.presence[b] for nb, b in zip(spoken.nbests, spoken.one_best,
                                                                              strict=True)]))
    write_bag_dataset(one, out / "iterate" / ONE_BEST_FILE)
    lines = []
    for i, (hyps, nb, w) in enumerate(zip(spoken.hypotheses, spoken.nbests, result.weights, strict=True)):
        lines.append(json.dumps({
            "index": i, "hypotheses": [" ".join(h) for h in hyps], "asr": nb.asr.tolist(), "weights": w.tolist(),
            "chosen": int(result.chosen[i]),
        }) + "\n")
    write_text_atomic(out / "iterate" / "weights.jsonl", "".join(lines))
    write_text_atomic(out / "iterate" / "result.json", json.dumps(result.to_dict(), indent=1) + "\n")
    return out


def reproduce_extras(out: str | Path, schema: Any) -> dict[str, Dataset]:
    """The rows ``langboot reproduce --iterated OUT`` adds: "ours, 1-best" and "ours, iterated"."""
    from langboot.data.io import read_bag_dataset
    from langboot.errors import DataFormatError

    out = Path(out)
    files = {"ours, 1-best": out / "iterate" / ONE_BEST_FILE,
             "ours, iterated": out / "data" / f"{ITERATED_NAME}_aff_bag.txt"}
    for f in files.values():
        if not f.exists():
            raise DataFormatError("not an output folder of `langboot speech iterate`", path=f)
    return {k: read_bag_dataset(f, schema) for k, f in files.items()}


@dataclass(frozen=True, eq=False)
class IterateReport:
    """The report's iterative-learning section: tables and goals of one study.

    Attributes
    ----------
    source : str
        The ``study.json`` it was read from (or ``"computed"``).
    goals : dict
        :meth:`IterateStudy.goals`.
    tables : dict of str to DataFrame
        ``rounds_hard``, ``rounds_soft`` and ``runs`` (:meth:`IterateStudy.tables`).
    """

    source: str
    goals: dict[str, Any]
    tables: dict[str, pd.DataFrame]

    @classmethod
    def from_study(cls, study: IterateStudy, source: str = "computed") -> IterateReport:
        """The report part of a computed study."""
        return cls(source, study.goals(), study.tables())


def read_iterate_report(out: str | Path) -> IterateReport:
    """Read ``OUT/iterate/study.json`` (written by ``langboot speech iterate --study``)."""
    import pandas as pd

    from langboot.errors import DataFormatError

    out = Path(out)
    path = out / "iterate" / "study.json" if out.is_dir() else out
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        tables = {k: _tidy(pd.DataFrame(v)) for k, v in doc["tables"].items()}
        goals = dict(doc["goals"])
    except FileNotFoundError:
        raise DataFormatError("no study (run `langboot speech iterate --study` first)", path=path) from None
    except (json.JSONDecodeError, KeyError, TypeError, AttributeError) as exc:
        raise DataFormatError(f"not a study of `langboot speech iterate --study` ({exc})", path=path) from None
    return IterateReport(str(path), goals, tables)
