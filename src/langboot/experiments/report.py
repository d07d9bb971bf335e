"""Everything the results report shows, computed (and nothing rendered).

:func:`compute_report` learns the networks, computes the example tables, the accuracy
table, the staged-learning experiment, the statistics and the recognizer scores of a
data folder, and returns them in one :class:`ReportData`; :mod:`langboot.report`
draws the figures and renders the page from it.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import langboot
from langboot.bn.model import WordAffordanceModel
from langboot.data.conditions import LABELED, Topology
from langboot.data.io import Corpus
from langboot.data.paper import load_paper
from langboot.data.schema import QUERY_NODES
from langboot.errors import LangbootError
from langboot.experiments.conditions import ConditionsResult, corpus_datasets, run_conditions
from langboot.experiments.examples import ExampleTables, example_tables
from langboot.experiments.iterate import IterateReport, read_iterate_report
from langboot.experiments.paper import ReportPaper
from langboot.experiments.refusals import RefusalFigures
from langboot.experiments.structure import StructureSummary, summarize_structure

if TYPE_CHECKING:
    import pandas as pd

    from langboot.evaluation.staged import StagedResult
    from langboot.evaluation.statistics import ScoreStatistics

#: ``progress(step, done, total)``: ``step`` names the current step, ``done``/``total``
#: count its units (training runs for the staged experiment, else 1/1).
ReportProgress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class DatasetSummary:
    """One training set of the report's first section."""

    name: str
    file: str
    n_examples: int
    words_per_description: float
    words_used: int
    word_counts: Mapping[str, int]


@dataclass(frozen=True)
class ArcDifferences:
    """Arcs of the labeled and recognized networks: in both, only the first, only the second."""

    both: tuple[tuple[str, str], ...]
    first: tuple[tuple[str, str], ...]
    second: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class RecognizerRow:
    """One recognizer figure: ours and the paper's (fractions)."""
    measure: str
    ours: float
    paper: float


@dataclass(frozen=True)
class RecognizerScores:
    """Bag-of-words scores of the recognized descriptions against the labels (docs/method.md#speech-scoring)."""

    n_utterances: int
    vocabulary_size: int
    rows: tuple[RecognizerRow, ...]
    bags: Any = field(default=None, repr=False, metadata={"json": False})  # the BagScores behind the rows

    def frame(self) -> pd.DataFrame:
        """The rows as a frame: measure, this data, paper."""
        import pandas as pd

        return pd.DataFrame([{"measure": r.measure, "this data": r.ours, "paper": r.paper} for r in self.rows])


@dataclass(frozen=True, eq=False)
class ReportData:
    """What the report shows; :func:`langboot._json.to_jsonable` gives ``data/report.json``.

    A part that cannot be computed for this data folder is ``None`` and its ``*_note``
    says why (the report shows the note in place of the section's content).
    """

    langboot_version: str
    data: str
    sources: Mapping[str, str]
    seed: int
    repetitions: int
    n_affordance_nodes: int
    n_word_nodes: int
    n_experiments: int | None
    n_instructions: int | None
    affordance_nodes: tuple[tuple[str, tuple[str, ...]], ...]
    datasets: tuple[DatasetSummary, ...]
    structures: Mapping[str, StructureSummary]
    arc_differences: ArcDifferences | None
    tables: ExampleTables | None
    tables_note: str | None
    conditions: ConditionsResult | None
    staged_summary: pd.DataFrame | None
    statistics: ScoreStatistics | None
    statistics_note: str | None
    recognizer: RecognizerScores | None
    recognizer_note: str | None
    timings: dict[str, float]
    models: Mapping[str, WordAffordanceModel] = field(repr=False, metadata={"json": False})
    staged: StagedResult | None = field(default=None, repr=False, metadata={"json": False})
    #: The paper's figures beside ours, per section (docs/paper.md).
    paper: ReportPaper | None = None
    #: The iterative-learning study (``langboot speech iterate --study``), when given.
    iterate: IterateReport | None = field(default=None, repr=False, metadata={"json": False})
    iterate_note: str | None = ("No iteration study given (run `langboot speech iterate --study -o OUT` and pass "
                                "`--iterated OUT`).")
    #: Refusals of the demo world's impossible and possible requests, the paper's rule beside
    #: the calibrated one (docs/refusal.md), per training set and network.
    refusals: tuple[RefusalFigures, ...] = ()


def staged_frame(staged: StagedResult) -> pd.DataFrame:
    """Median, quartiles and mean of soft and hard accuracy per (dataset, topology, size)."""
    import dataclasses

    import pandas as pd

    runs = pd.DataFrame([dataclasses.asdict(r) for r in staged.runs])
    g = runs.groupby(["dataset", "topology", "size"], sort=False)[["soft", "hard"]]
    parts = {"median": g.median(), "q1": g.quantile(0.25), "q3": g.quantile(0.75), "mean": g.mean()}
    out = pd.concat(parts, axis=1).swaplevel(axis=1)
    out.columns = [f"{m}_{s}" for m, s in out.columns]
    cols = [f"{m}_{s}" for m in ("soft", "hard") for s in parts]
    return out[cols].reset_index()


def recognizer_scores(corpus: Corpus) -> tuple[RecognizerScores | None, str | None]:
    """The recognized bags against the labels, or (None, why not)."""
    if corpus.recognized_name is None:
        return None, "No recognized descriptions in this data folder."
    try:
        from langboot.speech.scoring import bag_scores, pair_rows
    except ImportError as exc:  # the speech part is optional
        return None, f"Recognizer scoring needs langboot.speech ({exc}): pip install 'langboot[speech]'"
    lab, rec = corpus.labeled, corpus.recognized
    try:
        pairing = pair_rows(lab, rec)
    except ValueError as exc:
        return None, f"The labeled and recognized descriptions cannot be paired: {exc}"
    rec_bags = rec.bags()
    s = bag_scores(lab.bags(), [rec_bags[j] for j in pairing], vocabulary_size=len(lab.schema.word_names))
    fig = load_paper().recognizer
    rows = (
        RecognizerRow("correct", s.correct, fig.bag_correct.value),
        RecognizerRow("false rejections", s.false_rejection, fig.bag_false_rejection.value),
        RecognizerRow("false acceptances", s.false_acceptance, fig.bag_false_acceptance.value),
        RecognizerRow("accuracy over the vocabulary", s.vocabulary_accuracy, fig.vocabulary_correct.value),
    )
    return RecognizerScores(s.n_utterances, s.vocabulary_size, rows, s), None


def _paper_comparisons(corpus: Corpus, models: Mapping[str, WordAffordanceModel], tables: ExampleTables | None,
                       conditions: ConditionsResult | None, staged: StagedResult | None,
                       stats: ScoreStatistics | None, recognizer: RecognizerScores | None) -> ReportPaper:
    """The paper's figures beside ours, for every section of the report."""
    from langboot.experiments import paper as P

    parents = {name: {n: m.structure_.parents_of(n) for n in m.schema_.names} for name, m in models.items()}
    sets = {name: corpus.get(name) for name in models}
    return P.report_comparisons(
        dataset=P.compare_dataset(
            experiments=len(corpus.experiments.ids) if corpus.experiments else None,
            descriptions=len(corpus.labeled), vocabulary_size=len(corpus.schema.word_names),
            instructions=len(corpus.instructions) if corpus.instructions is not None else None),
        findings=P.compare_structure(parents, sets),
        tables=() if tables is None else P.compare_table4(tables) + P.compare_table5(tables),
        accuracy=() if conditions is None else P.compare_accuracy(conditions),
        staged=() if staged is None else P.compare_staged(staged),
        statistics=() if stats is None else P.compare_statistics(stats),
        recognizer=() if recognizer is None or recognizer.bags is None else P.compare_recognizer(recognizer.bags),
    )


def compute_report(
    corpus: Corpus,
    *,
    seed: int = 0,
    n_jobs: int = -1,
    repetitions: int = 50,
    without_affordances_staged: bool = False,
    progress: ReportProgress | None = None,
    iterated: str | Path | None = None,
) -> ReportData:
    """Compute everything the report shows (see :class:`ReportData`).

    Parameters
    ----------
    corpus : Corpus
        The authors' ``bayesian_net/`` folder or the project's own data in that layout.
        Recognized descriptions, judged instructions and experiments are used when present.
    seed : int
        Seed of the staged-learning samples.
    n_jobs : int
        Worker processes of the staged-learning experiment (``-1`` = all cores); the
        numbers do not depend on it.
    repetitions : int
        Random samples per training size (the paper: 50).
    without_affordances_staged : bool
        Also run the staged experiment without affordances (twice the time).
    progress : callable (step, done, total), optional
    iterated : path-like, optional
        An output folder of ``langboot speech iterate --study`` (its ``iterate/study.json``):
        the report's iterative-learning section.
    """
    timings: dict[str, float] = {}
    iterate = None if iterated is None else read_study(iterated)  # before the work: it may be refused

    def step(name: str, done: int = 1, total: int = 1) -> None:
        if done == total:
            logging.getLogger(__name__).info("report: %s done", name)
        if progress is not None:
            progress(name, done, total)

    t0 = time.perf_counter()
    step("learning the networks", 0, 1)
    sets = corpus_datasets(corpus)
    conditions: ConditionsResult | None = None
    if corpus.instructions is not None:
        conditions = run_conditions(sets, corpus.instructions)
        full = {name: conditions.model(name, Topology.WITH_AFFORDANCES) for name in sets}
    else:
        full = {name: WordAffordanceModel().fit(ds) for name, ds in sets.items()}
    timings["learning"] = time.perf_counter() - t0
    step("learning the networks")

    datasets = []
    for name, ds in sets.items():
        counts = ds.word_counts()
        file = corpus.labeled_name if name == LABELED else corpus.recognized_name
        datasets.append(DatasetSummary(
            name, str(file), len(ds), float(ds.word_matrix.sum(axis=1).mean()) if len(ds) else 0.0,
            sum(1 for c in counts.values() if c), dict(counts)))
    structures = {name: summarize_structure(m) for name, m in full.items()}
    diff = None
    if len(full) >= 2:
        a, b = set(full[list(full)[0]].structure_.arcs), set(full[list(full)[1]].structure_.arcs)
        diff = ArcDifferences(tuple(sorted(a & b)), tuple(sorted(a - b)), tuple(sorted(b - a)))

    t0 = time.perf_counter()
    tables, tables_note = None, None
    try:
        tables = example_tables(full)
    except (LangbootError, ValueError) as exc:
        tables_note = f"The paper's example objects cannot be placed with this dataset's values: {exc}"
    timings["tables"] = time.perf_counter() - t0
    step("example tables")

    t0 = time.perf_counter()
    staged = None
    summary = None
    if corpus.instructions is not None:
        from langboot.evaluation.staged import staged_learning

        topologies = tuple(Topology) if without_affordances_staged else (Topology.WITH_AFFORDANCES,)
        staged = staged_learning(
            sets, corpus.instructions, repetitions=repetitions, topologies=tuple(t.value for t in topologies),
            seed=seed, n_jobs=n_jobs, progress=lambda d, t: step("staged learning", d, t),
        )
        summary = staged_frame(staged)
    timings["staged"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    stats, stats_note = None, None
    if conditions is None or len(sets) < 2:
        stats_note = ("The two-way analysis needs judged instructions and two training sets "
                      "(labeled and recognized descriptions).")
    else:
        from langboot.evaluation.statistics import analyse_scores

        stats = analyse_scores(conditions.evaluations)
    timings["statistics"] = time.perf_counter() - t0
    step("statistics")

    recognizer, recognizer_note = recognizer_scores(corpus)
    step("recognizer scoring")

    refusals: tuple[RefusalFigures, ...] = ()
    if conditions is not None and set(QUERY_NODES) <= set(corpus.schema.names):
        from langboot.experiments.refusals import refusal_figures

        try:
            refusals = tuple(refusal_figures(conditions.model(name, topo), source=name, name=str(topo),
                                             dataset=sets[name])
                             for name in sets for topo in Topology)
        except (LangbootError, ValueError):
            refusals = ()  # a vocabulary without the demo world's words: nothing to judge
    step("refusals")

    schema = corpus.schema
    paper = _paper_comparisons(corpus, full, tables, conditions, staged, stats, recognizer)
    return ReportData(
        langboot_version=langboot.__version__, data=str(corpus.root), sources=corpus.sources(), seed=seed,
        repetitions=repetitions,
        n_affordance_nodes=len(schema.affordance_names), n_word_nodes=len(schema.word_names),
        n_experiments=len(corpus.experiments.ids) if corpus.experiments else None,
        n_instructions=len(corpus.instructions) if corpus.instructions else None,
        affordance_nodes=tuple((v.name, tuple(v.values)) for v in schema if v.kind == "affordance"),
        datasets=tuple(datasets), structures=structures, arc_differences=diff, tables=tables,
        tables_note=tables_note, conditions=conditions, staged_summary=summary, statistics=stats,
        statistics_note=stats_note, recognizer=recognizer, recognizer_note=recognizer_note, timings=timings,
        models=full, staged=staged, paper=paper,
        iterate=iterate, refusals=refusals,
    )


def read_study(iterated: str | Path) -> IterateReport:
    """The study of ``langboot speech iterate --study`` (a folder or its ``iterate/study.json``),
    read through the hardened reader first: a FIFO, a device, a huge or a deeply nested
    file is an error naming it, never a hang or a traceback."""
    from langboot._io import read_input_json

    out = Path(iterated)
    path = out / "iterate" / "study.json" if out.is_dir() else out
    if os.path.lexists(path):
        read_input_json(path, what="study")
    return read_iterate_report(iterated)
