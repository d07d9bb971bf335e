"""The study of iterative learning: the learner instrumented with the truth.

:class:`~langboot.tasks.iterative.IterativeLearner` needs no transcript. A spoken
corpus of our own (``langboot speech build --lattice``) has them, so every round the
learner reports (its callback) is measured here against what was said: transcript
accuracy, the confirmation of errors (:class:`~.results.LockIn`), the models' accuracy on
the judged instructions, the impossible requests they refuse, and the N-best oracle, the
most accurate transcripts the lists hold.

The control replaces the context X of each experiment, in rescoring only, by the X of a
random other experiment (a seeded derangement); learning still pairs the words with the
true X. If the gain comes from context and not from iterating, the control must not help.
With the default ``joint`` score it helps all the same, because p(W | X) of any X holds
the learned word frequencies (a bag-of-words prior); ``context_score="ratio"`` scores the
context as p(W | X) / p(W) instead, and ``"prior"`` iterates with p(W) alone (the
context-free run the control should be compared with; see :mod:`langboot.tasks.context`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from langboot.bn.model import WordAffordanceModel
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.evaluation.accuracy import evaluate
from langboot.experiments.iterate.results import (
    LOCK_IN_WEIGHT,
    IterateResult,
    IterateStudy,
    Learning,
    LockIn,
    Oracle,
    Reference,
    RefusalGap,
    Refusals,
    RoundRecord,
    SeedSummary,
    TranscriptQuality,
)
from langboot.tasks.context import DEFAULT_ALPHA, NBest, affordance_matrix, parent_set_differences, with_words
from langboot.tasks.iterative import (
    DEFAULT_LAMBDAS,
    IterationRound,
    IterativeLearner,
    annealed,
    check_iteration_params,
    fit_words,
)

if TYPE_CHECKING:
    from langboot.data.io import Corpus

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




# -- settings -------------------------------------------------------------------------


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
        check_iteration_params(type(self).__name__, rounds=self.rounds, lam=self.lam, lambdas=self.lambdas,
                               folds=self.folds, asr_floor=self.asr_floor, anneal=self.anneal, alpha=self.alpha,
                               context_score=self.context_score, seed=self.seed)

    def lam_at(self, lam: float, round_: int) -> float:
        """lam of round ``round_`` (1-based) under annealing."""
        return annealed(lam, round_, self.anneal)

    def learner(self, **changes: Any) -> IterativeLearner:
        """The :class:`IterativeLearner` of these settings (``changes``: other hyperparameters)."""
        params = {"rounds": self.rounds, "soft": self.soft, "lam": self.lam, "lambdas": self.lambdas,
                  "folds": self.folds, "asr_floor": self.asr_floor, "anneal": self.anneal, "alpha": self.alpha,
                  "context_score": self.context_score, "seed": self.seed}
        return IterativeLearner(**{**params, **changes})



# -- the control ----------------------------------------------------------------------


def derangement(n: int, rng: np.random.Generator) -> np.ndarray:
    """A random permutation of ``range(n)`` with no fixed point (n >= 2)."""
    if n < 2:
        raise ValueError(f"a derangement needs at least 2 experiments; got {n}")
    while True:
        p = rng.permutation(n)
        if not (p == np.arange(n)).any():
            return p


def _control_map(spoken: SpokenCorpus, settings: IterateSettings) -> np.ndarray | None:
    """Experiment -> the experiment whose affordances rescore it, under ``settings.control`` (else None)."""
    if not settings.control:
        return None
    return derangement(spoken.n_experiments, np.random.default_rng([settings.seed, 3]))


def _context(spoken: SpokenCorpus, control_map: np.ndarray | None) -> np.ndarray:
    """The affordances each description is rescored with (its own, or the control's)."""
    x = affordance_matrix(spoken.labeled)
    if control_map is None:
        return x
    first = np.full(spoken.n_experiments, -1, dtype=np.int64)
    for i in range(len(spoken) - 1, -1, -1):
        first[spoken.experiment[i]] = i
    return x[first[control_map[spoken.experiment]]]


def _fit_learner(
    learner: IterativeLearner,
    spoken: SpokenCorpus,
    context: np.ndarray,
    callback: Callable[[IterationRound], object] | None = None,
) -> IterativeLearner:
    """``learner`` fitted on the spoken corpus: its N-best lists, its affordances, its experiments."""
    return learner.fit(spoken.nbests, spoken.labeled, spoken.experiment, one_best=spoken.one_best,
                       context=context, callback=callback)


def select_lambda(
    spoken: SpokenCorpus,
    settings: IterateSettings,
    *,
    control_map: np.ndarray | None = None,
) -> tuple[float, dict[float, float]]:
    """The lam of highest held-out likelihood on training experiments (:mod:`langboot.tasks.iterative`).

    Returns
    -------
    (lam, scores)
        ``scores[lam]`` is the summed held-out log sum_i p_ASR(W_i) p(W_i | X).
    """
    learner = _fit_learner(settings.learner(lam=None, rounds=0), spoken, _context(spoken, control_map))
    return learner.lambda_, learner.lambda_scores_


# -- what the truth says --------------------------------------------------------------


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
    model = fit_words(ds, pres, soft=False)
    words = spoken.labeled.schema.word_names
    return Oracle(
        transcripts=transcript_quality(spoken, chosen),
        learning=_learning(model, fit_words(ds, pres, soft=False, with_affordances=False), spoken.instructions),
        refusals=refusals(model, impossible),
        structure_differences=dict(parent_set_differences(model.structure_, ref_model.structure_, words)),
        n_arcs=len(model.structure_.arcs),
    )


def _wrong(spoken: SpokenCorpus, chosen: np.ndarray) -> np.ndarray:
    truth = spoken.labeled.word_matrix.astype(bool)
    return np.array([(nb.presence[c] != t).any() for nb, c, t in zip(spoken.nbests, chosen, truth, strict=True)])




# -- one run --------------------------------------------------------------------------


def iterate(
    spoken: SpokenCorpus,
    settings: IterateSettings | None = None,
    *,
    impossible: Instructions | None = None,
    progress: Progress | None = None,
) -> IterateResult:
    """Run the learner on a spoken corpus and measure every round against the truth.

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
    context = _context(spoken, _control_map(spoken, settings))

    step("learning from the true descriptions")
    truth = spoken.labeled
    ref_model = WordAffordanceModel().fit(truth)
    reference = Reference(
        _learning(ref_model, WordAffordanceModel(with_affordances=False).fit(truth), ins),
        refusals(ref_model, impossible), len(ref_model.structure_.arcs),
    )
    words = truth.schema.word_names
    first_wrong = _wrong(spoken, spoken.one_best)
    records: list[RoundRecord] = []

    def measure(rd: IterationRound) -> None:
        model = rd.model
        baseline = fit_words(rd.transcripts, rd.presence, soft=settings.soft, with_affordances=False)
        wrong = _wrong(spoken, rd.chosen)
        wmax = np.array([w[c] for w, c in zip(rd.weights, rd.chosen, strict=True)])
        records.append(RoundRecord(
            round=rd.round,
            lam=rd.lam,
            transcripts=transcript_quality(spoken, rd.chosen, rd.presence if settings.soft else None),
            learning=_learning(model, baseline, ins),
            refusals=refusals(model, impossible),
            lock_in=LockIn(
                fixed=int((first_wrong & ~wrong).sum()), broken=int((~first_wrong & wrong).sum()),
                changed=rd.changed, locked=int((wrong & (wmax >= LOCK_IN_WEIGHT)).sum()),
                wrong_weight=float(wmax[wrong].mean()) if wrong.any() else 0.0,
            ),
            structure_differences=dict(parent_set_differences(model.structure_, ref_model.structure_, words)),
            n_arcs=len(model.structure_.arcs),
        ))
        step(f"round {rd.round + 1}: rescoring and learning")

    step("choosing lambda by held-out likelihood" if settings.lam is None else "round 0: learning from the 1-best")
    learner = _fit_learner(settings.learner(), spoken, context, measure)
    gaps = refusal_gaps(learner.model_, ref_model, learner.transcripts_, truth, impossible)
    step("the N-best oracle")
    oracle = _oracle(spoken, ref_model, impossible)
    return IterateResult(settings, learner.lambda_, learner.lambda_scores_, tuple(records), reference,
                         learner.converged_, learner.chosen_, learner.weights_, learner.transcripts_, gaps, oracle)


# -- the study: real runs, controls, lock-in, seeds -----------------------------------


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


