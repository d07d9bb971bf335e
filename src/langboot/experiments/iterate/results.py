"""The results of iterative learning: what each round measured against the truth, and the study.

Frozen dataclasses, built by :mod:`langboot.experiments.iterate.study`; the tables the
CLI and the report show (:meth:`IterateResult.rounds_frame`, :meth:`IterateStudy.tables`)
and the goals (:meth:`IterateStudy.goals`) are computed from them. Their JSON form is
:mod:`langboot.experiments.iterate.io`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

    from langboot.data.dataset import Dataset
    from langboot.experiments.iterate.study import IterateSettings

#: A chosen hypothesis with at least this weight and a wrong bag counts as locked in.
LOCK_IN_WEIGHT = 0.9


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
    chosen: np.ndarray = field(metadata={"json": False})  # in weights.jsonl (write_iterated)
    weights: list[np.ndarray] = field(metadata={"json": False})
    dataset: Dataset = field(metadata={"json": False})  # the iterated corpus's bag file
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

    # JSON (``study.json``): the runs and seeds, and the goals and tables the report shows.
    __json_properties__ = ("goals", "tables")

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
        """The study's goals, measured on the last round of each run (never the best one).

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


