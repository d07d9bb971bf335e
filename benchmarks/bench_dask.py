"""The same staged-learning experiment on joblib locally and on a 2-worker Dask LocalCluster.

    python benchmarks/bench_dask.py [--repetitions 10] [--workers 2]

Staged learning on the authors' labeled descriptions (the paper's sizes, with and
without affordances, ``--repetitions`` samples each: 14 x repetitions independent
tasks), run three ways in this order, each after a warm-up of its workers:

* joblib, 1 process (the serial reference: no scheduling at all);
* joblib, ``--workers`` loky processes (the local default);
* Dask, a LocalCluster of ``--workers`` worker processes (one thread each), through
  joblib's Dask backend (:func:`langboot._dask.execution_backend`).

Reported: wall-clock time of each, whether the results are identical (they must be),
and the overhead per task of Dask over local joblib with the same number of workers:
(wall(Dask) - wall(joblib)) / tasks. Nothing asserts a time.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DATA = REPO.parent / "shared" / "AffordancesAndSpeech" / "bayesian_net"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repetitions", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    args = ap.parse_args(argv)

    from langboot._dask import execution_backend
    from langboot.data import read_corpus
    from langboot.evaluation.staged import PAPER_SIZES, staged_learning

    corpus = read_corpus(args.data)
    sets = {"labeled": corpus.labeled}
    kw = {"sizes": PAPER_SIZES, "repetitions": args.repetitions,
          "topologies": ("with_affordances", "without_affordances"), "seed": 0}
    warm = {**kw, "repetitions": 1, "sizes": (100,)}
    n_tasks = len(PAPER_SIZES) * args.repetitions * 2
    load_before = os.getloadavg()
    rows = []

    def timed(label: str, n_jobs: int) -> object:
        staged_learning(sets, corpus.instructions, n_jobs=n_jobs, **warm)  # start and warm the workers
        c, t = time.process_time(), time.perf_counter()
        res = staged_learning(sets, corpus.instructions, n_jobs=n_jobs, **kw)
        wall = time.perf_counter() - t
        rows.append((label, wall, time.process_time() - c))
        print(f"{label:34s} {wall:7.2f} s wall ({1e3 * wall / n_tasks:6.1f} ms per task), "
              f"{time.process_time() - c:6.2f} s CPU in this process", flush=True)
        return res

    serial = timed("joblib, 1 process", 1)
    local = timed(f"joblib, {args.workers} processes (loky)", args.workers)
    with execution_backend(dask_workers=args.workers):
        dask = timed(f"Dask LocalCluster, {args.workers} workers", -1)
    same = serial.runs == local.runs == dask.runs
    over = (rows[2][1] - rows[1][1]) / n_tasks
    print(f"\n{n_tasks} tasks; results identical on all three: {same}")
    print(f"Dask overhead over local joblib ({args.workers} workers each): {1e3 * over:+.1f} ms per task "
          f"({rows[2][1] / rows[1][1]:.2f}x the wall-clock time)")
    print(f"load average before {', '.join(f'{x:.2f}' for x in load_before)}, after "
          f"{', '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} CPUs")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
