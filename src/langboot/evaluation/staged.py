"""Staged learning: accuracy as a function of the amount of training data (docs/method.md#staged).

For each training size and repetition, a sample is drawn without replacement from the
descriptions, a model (structure and parameters) is learned on it and scored on the
judged instructions. Every run is one independent :func:`joblib.delayed` task, handed
to :class:`joblib.Parallel` (see :mod:`langboot._parallel`): joblib batches them, and
runs them on its default backend (loky worker processes, kept alive between calls) or
on the one the caller chose with :func:`joblib.parallel_config`.

Reproducibility: the sample of each run comes from its own generator, seeded by
``numpy.random.SeedSequence(seed, spawn_key=(dataset key, size, repetition))``. It does
not depend on which worker runs it, nor in which order, so the numbers are the same for
the same seed whatever ``n_jobs`` is. The topology is not part of the key: with and
without affordances are learned on the same samples (a paired comparison).
"""

from __future__ import annotations

import csv
import io
import os
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from joblib import delayed

from langboot._io import write_text_atomic
from langboot._parallel import check_n_jobs, run_tasks
from langboot.bn.model import WordAffordanceModel
from langboot.data.conditions import TOPOLOGIES as _TOPOLOGIES
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.evaluation.accuracy import evaluate

#: The paper's training sizes (docs/method.md#staged) for its 1270 descriptions.
PAPER_SIZES: tuple[int, ...] = (100, 300, 500, 700, 900, 1100, 1270)
#: Topology names, as in the accuracy table.
TOPOLOGIES = _TOPOLOGIES  # the one spelling: langboot.data.conditions

CSV_COLUMNS = ("dataset", "topology", "size", "repetition", "soft", "hard", "impossible")


def default_sizes(n_examples: int) -> tuple[int, ...]:
    """100, 300, 500, ... below ``n_examples``, then ``n_examples`` itself.

    For the authors' 1270 descriptions these are the paper's sizes.
    """
    if n_examples < 1:
        raise ValueError(f"the parameter n_examples must be positive; got {n_examples}")
    return tuple(range(100, n_examples, 200)) + (n_examples,)


def dataset_key(name: str) -> int:
    """A stable integer for a dataset name (CRC-32: the same in every process)."""
    return zlib.crc32(name.encode("utf-8"))


def run_rng(seed: int, dataset: str, size: int, repetition: int) -> np.random.Generator:
    """The generator of one run, from (seed, dataset, size, repetition) only."""
    ss = np.random.SeedSequence(int(seed), spawn_key=(dataset_key(dataset), int(size), int(repetition)))
    return np.random.default_rng(ss)


def run_sample(seed: int, dataset: str, n_examples: int, size: int, repetition: int) -> np.ndarray:
    """Row indices of one run's training sample, drawn without replacement."""
    return run_rng(seed, dataset, size, repetition).choice(n_examples, size=size, replace=False)


@dataclass(frozen=True)
class StagedRun:
    """The scores of one training run."""

    dataset: str
    topology: str
    size: int
    repetition: int
    soft: float
    hard: float
    impossible: int  # instructions whose evidence had probability 0


@dataclass(frozen=True)
class StagedResult:
    """Every run of a staged-learning experiment, in a fixed order."""

    runs: tuple[StagedRun, ...]
    seed: int
    sizes: tuple[int, ...]
    repetitions: int
    #: CPU seconds spent in runs, per worker process id (diagnostics; not compared).
    worker_cpu_s: dict[int, float] = field(default_factory=dict, compare=False, repr=False)

    @property
    def datasets(self) -> tuple[str, ...]:
        """The training sets, in the order they were given."""
        return tuple(dict.fromkeys(r.dataset for r in self.runs))

    @property
    def topologies(self) -> tuple[str, ...]:
        """The topologies (``with_affordances``, ``without_affordances``) that were run."""
        return tuple(dict.fromkeys(r.topology for r in self.runs))

    def scores(self, dataset: str, topology: str, size: int, measure: str = "soft") -> np.ndarray:
        """Scores of every repetition of one cell, shape (repetitions,)."""
        return np.array(
            [
                getattr(r, measure)
                for r in self.runs
                if r.dataset == dataset and r.topology == topology and r.size == size
            ]
        )

    def summary(self) -> list[dict]:
        """Median, quartiles, mean of soft and hard accuracy per cell."""
        out = []
        for d in self.datasets:
            for t in self.topologies:
                for s in self.sizes:
                    row: dict = {"dataset": d, "topology": t, "size": s}
                    for m in ("soft", "hard"):
                        x = self.scores(d, t, s, m)
                        if x.size == 0:
                            continue
                        q1, med, q3 = np.percentile(x, [25, 50, 75])
                        row[m] = {"mean": float(x.mean()), "median": float(med), "q1": float(q1), "q3": float(q3)}
                    if "soft" in row:
                        out.append(row)
        return out

    def to_csv(self) -> str:
        """Every run as CSV text, one row per run (columns :data:`CSV_COLUMNS`); floats exactly (``repr``)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(CSV_COLUMNS)
        for r in self.runs:
            w.writerow([r.dataset, r.topology, r.size, r.repetition, repr(r.soft), repr(r.hard), r.impossible])
        return buf.getvalue()

    def write_csv(self, path) -> None:
        """Write the per-run numbers as CSV (atomically)."""
        write_text_atomic(path, self.to_csv())


def read_staged_csv(path) -> list[StagedRun]:
    """Read runs written by :meth:`StagedResult.write_csv`."""
    from langboot._io import read_input_text

    rows = list(csv.DictReader(io.StringIO(read_input_text(path, what="staged CSV"), newline="")))
    return [
        StagedRun(r["dataset"], r["topology"], int(r["size"]), int(r["repetition"]),
                  float(r["soft"]), float(r["hard"]), int(r["impossible"]))
        for r in rows
    ]


Spec = tuple[str, str, int, int]  # dataset, topology, size, repetition


def _run_one(
    dataset: Dataset,
    instructions: Instructions,
    spec: Spec,
    seed: int,
    model_params: Mapping,
) -> tuple[StagedRun, int, float]:
    """One task: learn and score the run ``spec``; also returns (pid, CPU seconds)."""
    cpu0 = time.process_time()
    name, topology, size, rep = spec
    rows = run_sample(seed, name, len(dataset), size, rep)
    model = WordAffordanceModel(with_affordances=TOPOLOGIES[topology], **model_params).fit(dataset.subset(rows))
    ev = evaluate(model, instructions)  # instruction evidence is cached across models (per process)
    run = StagedRun(name, topology, size, rep, ev.soft, ev.hard, int(ev.impossible.sum()))
    return run, os.getpid(), time.process_time() - cpu0


def staged_learning(
    datasets: Mapping[str, Dataset],
    instructions: Instructions,
    *,
    sizes: Sequence[int] | None = None,
    repetitions: int = 50,
    topologies: Sequence[str] = ("with_affordances",),
    seed: int = 0,
    n_jobs: int | None = -1,
    progress: Callable[[int, int], None] | None = None,
    **model_params,
) -> StagedResult:
    """Learn on random subsets of growing size and score every model (docs/method.md#staged).

    Parameters
    ----------
    datasets : mapping name -> Dataset
        E.g. ``{"labeled": corpus.labeled, "recognized": corpus.recognized}``; all on
        one schema.
    instructions : Instructions
        The judged instructions the models are scored on.
    sizes : sequence of int, optional
        Training sizes; by default :func:`default_sizes` of the smallest dataset (for the
        authors' data: 100, 300, ..., 1100, 1270).
    repetitions : int
        Random samples per size (the paper: 50).
    topologies : sequence of {"with_affordances", "without_affordances"}
    seed : int
        Seed of every run's sample (see the module docstring).
    n_jobs : int or None
        Workers, joblib's convention (:mod:`langboot._parallel`): ``-1`` = all cores, ``1``
        = this process only, ``None`` = the caller's :func:`joblib.parallel_config`. The
        backend is joblib's default (loky processes) or the caller's
        ``joblib.parallel_config(backend=...)``. The numbers do not depend on either.
    progress : callable (done, total) -> None, optional
        Called in this process as runs complete.
    **model_params
        Passed to :class:`WordAffordanceModel` (e.g. ``structure_score``, ``word_prior``).

    Returns
    -------
    StagedResult
        Runs ordered by dataset, topology, size, repetition.
    """
    if not datasets:
        raise ValueError("the parameter datasets of staged_learning must name at least one dataset")
    schemas = {ds.schema for ds in datasets.values()}
    if len(schemas) != 1:
        raise ValueError("the datasets of staged_learning must share one schema")
    if not isinstance(repetitions, int) or repetitions < 1:
        raise ValueError(f"the parameter repetitions of staged_learning must be a positive int; got {repetitions!r}")
    for t in topologies:
        if t not in TOPOLOGIES:
            raise ValueError(
                f"the parameter topologies of staged_learning must hold {' or '.join(TOPOLOGIES)}; got {t!r} instead"
            )
    n_min = min(len(ds) for ds in datasets.values())
    sizes = tuple(default_sizes(n_min) if sizes is None else (int(s) for s in sizes))
    for s in sizes:
        if not 1 <= s <= n_min:
            raise ValueError(
                f"the parameter sizes of staged_learning must lie in 1..{n_min} (the smallest dataset); got {s}"
            )
    n_jobs = check_n_jobs(n_jobs, "staged_learning")
    specs: list[Spec] = [
        (name, t, s, r) for r in range(repetitions) for s in sizes for name in datasets for t in topologies
    ]
    total = len(specs)
    runs: list[StagedRun] = []
    cpu: dict[int, float] = {}
    tasks = (delayed(_run_one)(datasets[sp[0]], instructions, sp, seed, dict(model_params)) for sp in specs)
    for run, pid, seconds in run_tasks(tasks, n_jobs):
        runs.append(run)
        cpu[pid] = cpu.get(pid, 0.0) + seconds
        if progress is not None:
            progress(len(runs), total)
    # Output order: dataset, topology, size, repetition (whatever the schedule was).
    names, tops = list(datasets), list(topologies)
    runs.sort(key=lambda r: (names.index(r.dataset), tops.index(r.topology), sizes.index(r.size), r.repetition))
    return StagedResult(tuple(runs), int(seed), sizes, repetitions, cpu)
