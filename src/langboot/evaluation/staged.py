"""Staged learning: accuracy as a function of the amount of training data (METHOD §7).

For each training size and repetition, a sample is drawn without replacement from the
descriptions, a model (structure and parameters) is learned on it and scored on the
judged instructions. The runs are spread over processes: this one and ``n_jobs - 1``
worker processes of joblib's loky executor (kept alive between calls), pulling chunks
of runs from one queue, so no core waits for a worker to start. Measured on the
authors' data (700 runs) on this 2-core machine when otherwise idle: about 4 s with 2
processes against about 8 s with 1.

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

from langboot._io import write_text_atomic
from langboot.bn.model import WordAffordanceModel
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.evaluation.accuracy import evaluate

#: The paper's training sizes (METHOD §7) for its 1270 descriptions.
PAPER_SIZES: tuple[int, ...] = (100, 300, 500, 700, 900, 1100, 1270)
#: Topology names, as in the accuracy table.
TOPOLOGIES: dict[str, bool] = {"with_affordances": True, "without_affordances": False}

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
        return tuple(dict.fromkeys(r.dataset for r in self.runs))

    @property
    def topologies(self) -> tuple[str, ...]:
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
    with open(path, encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [
        StagedRun(r["dataset"], r["topology"], int(r["size"]), int(r["repetition"]),
                  float(r["soft"]), float(r["hard"]), int(r["impossible"]))
        for r in rows
    ]


Spec = tuple[str, str, int, int]  # dataset, topology, size, repetition


def _run_chunk(
    datasets: Mapping[str, Dataset],
    instructions: Instructions,
    specs: Sequence[Spec],
    seed: int,
    model_params: Mapping,
) -> tuple[list[StagedRun], int, float]:
    """Worker: learn and score the runs of ``specs``; also returns (pid, CPU seconds)."""
    cpu0 = time.process_time()
    out = []
    for name, topology, size, rep in specs:
        ds = datasets[name]
        rows = run_sample(seed, name, len(ds), size, rep)
        model = WordAffordanceModel(with_affordances=TOPOLOGIES[topology], **model_params).fit(ds.subset(rows))
        ev = evaluate(model, instructions)  # instruction evidence is cached across models
        out.append(StagedRun(name, topology, size, rep, ev.soft, ev.hard, int(ev.impossible.sum())))
    return out, os.getpid(), time.process_time() - cpu0


def _worker_chunk(*args) -> tuple[list[StagedRun], int, float]:
    """:func:`_run_chunk` in a worker process, which dies with its parent (issue 9)."""
    from langboot._process import die_with_parent

    die_with_parent()
    return _run_chunk(*args)


def _chunks(specs: Sequence[Spec], workers: int) -> list[list[Spec]]:
    """Guided schedule: chunks shrink as the work runs out, so the processes finish together.

    ``specs`` cycle through the sizes, so each contiguous chunk mixes cheap and
    expensive runs. Chunks are at most 1/20 of the work (a smooth progress display) and
    at least 4 runs (the cost of shipping a chunk to a worker stays small).
    """
    out = []
    i, total = 0, len(specs)
    cap = max(4, -(-total // 20))
    while i < total:
        n = min(cap, max(4, -(-(total - i) // (3 * workers))))
        out.append(list(specs[i:i + n]))
        i += n
    return out


#: Worker processes run one thread each: their parallelism is the processes themselves.
_ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _run_parallel(chunks, workers, data, instructions, seed, model_params, collect) -> None:
    """Run ``chunks`` in this process and ``workers - 1`` worker processes.

    The chunks are taken from one shared queue: this process starts at once (no worker
    start-up on the critical path) and each worker process (loky, reused across calls)
    gets its next chunk when it returns the previous one.
    """
    import threading

    from joblib.externals.loky import get_reusable_executor

    executor = get_reusable_executor(max_workers=workers - 1, timeout=300, env=_ONE_THREAD)
    lock = threading.Lock()
    pending = list(reversed(chunks))
    errors: list[BaseException] = []

    def take():
        with lock:
            return pending.pop() if pending and not errors else None

    def feed() -> None:
        try:
            while (c := take()) is not None:
                out = executor.submit(_worker_chunk, data, instructions, c, seed, model_params).result()
                with lock:
                    collect(*out)
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread and re-raised there
            with lock:
                errors.append(exc)

    feeders = [threading.Thread(target=feed, name=f"staged-feeder-{k}", daemon=True) for k in range(workers - 1)]
    for t in feeders:
        t.start()
    try:
        with _single_threaded_blas():
            while (c := take()) is not None:
                out = _run_chunk(data, instructions, c, seed, model_params)
                with lock:
                    collect(*out)
    except BaseException as exc:
        with lock:
            errors.append(exc)
            pending.clear()
        raise
    finally:
        for t in feeders:
            t.join()
    if errors:
        raise errors[0]


def _single_threaded_blas():
    """Limit this process's BLAS to one thread while it works beside the workers.

    An idle OpenBLAS thread spins and would take CPU from the worker processes.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # without threadpoolctl the default threads stay; still correct
        import contextlib

        return contextlib.nullcontext()
    return threadpool_limits(limits=1)


def effective_n_jobs(n_jobs: int) -> int:
    """Processes to use, joblib style: ``-1`` = all cores, ``-2`` = all but one, ..."""
    if not isinstance(n_jobs, int) or n_jobs == 0:
        raise ValueError(f"the parameter n_jobs must be a non-zero int; got {n_jobs!r} instead")
    cores = os.cpu_count() or 1
    return n_jobs if n_jobs > 0 else max(1, cores + 1 + n_jobs)


def staged_learning(
    datasets: Mapping[str, Dataset],
    instructions: Instructions,
    *,
    sizes: Sequence[int] | None = None,
    repetitions: int = 50,
    topologies: Sequence[str] = ("with_affordances",),
    seed: int = 0,
    n_jobs: int = -1,
    progress: Callable[[int, int], None] | None = None,
    **model_params,
) -> StagedResult:
    """Learn on random subsets of growing size and score every model (METHOD §7).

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
    n_jobs : int
        Processes (this one included); ``-1`` = all cores. The numbers do not depend on it.
    progress : callable (done, total) -> None, optional
        Called in this process as runs complete.
    **model_params
        Passed to :class:`WordAffordanceModel` (e.g. ``score``, ``word_prior``).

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
    workers = effective_n_jobs(n_jobs)
    specs: list[Spec] = [
        (name, t, s, r) for r in range(repetitions) for s in sizes for name in datasets for t in topologies
    ]
    total = len(specs)
    data = dict(datasets)
    done = 0
    runs: list[StagedRun] = []
    cpu: dict[int, float] = {}

    def collect(part: list[StagedRun], pid: int, seconds: float) -> None:
        nonlocal done
        runs.extend(part)
        cpu[pid] = cpu.get(pid, 0.0) + seconds
        done += len(part)
        if progress is not None:
            progress(done, total)

    if workers == 1:
        chunk = max(1, total // 50)
        for i in range(0, total, chunk):
            collect(*_run_chunk(data, instructions, specs[i:i + chunk], seed, model_params))
    else:
        _run_parallel(_chunks(specs, workers), workers, data, instructions, seed, dict(model_params), collect)
    # Output order: dataset, topology, size, repetition (whatever the schedule was).
    names, tops = list(datasets), list(topologies)
    runs.sort(key=lambda r: (names.index(r.dataset), tops.index(r.topology), sizes.index(r.size), r.repetition))
    return StagedResult(tuple(runs), int(seed), sizes, repetitions, cpu)
