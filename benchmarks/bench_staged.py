"""The staged-learning experiment (METHOD §7), langboot vs the same loop built on pyAgrum.

    python benchmarks/bench_staged.py [--repetitions 50] [--pyagrum-repetitions R] [--json]

The experiment: training sizes 100, 300, ..., 1100, 1270 x ``--repetitions`` random
samples (without replacement) x {labeled, recognized} descriptions; each run learns
K2/BIC structure and CPTs on its sample and scores the 53 judged instructions. With the
defaults that is 700 trainings + evaluations.

* langboot: :func:`langboot.evaluation.staged.staged_learning`, timed with 2 worker
  processes (``--jobs``, the default: all cores) in this fresh process, worker start-up
  included; then again with the workers warm; then with 1 process (per-core cost).
* pyAgrum: the same samples (the same ``run_sample`` keys) fed one after the other to
  ``pipelines_pyagrum.run`` (``BNLearner.useK2`` with node ids, BIC,
  ``setNumberOfThreads(1)``, ``LazyPropagation`` with barren-node pruning off; see that
  module's docstring), in this process, single-threaded. ``--pyagrum-repetitions R`` runs
  only the first R repetitions of each size and extrapolates the total (stated in the
  output).

Ratio = pyAgrum total / langboot total (2 workers, cold). Each pyAgrum run's soft and
hard accuracy is compared with langboot's run on the same sample. The machine has 2
cores and is shared: run it when it is quiet, and read the numbers as indications.
Nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import DEFAULT_DATA, Inputs, label, load_inputs  # noqa: E402


def inputs_for(base: Inputs, dataset) -> Inputs:
    """``base`` (instructions, values) with another training dataset (e.g. recognized)."""
    import pandas as pd

    frame = pd.DataFrame(
        {v.name: np.asarray([label(x) for x in v.values], dtype=object)[dataset.data[:, k]]
         for k, v in enumerate(dataset.schema)}
    )
    return dataclasses.replace(base, frame=frame, dataset=dataset)


def subset(inputs: Inputs, rows: np.ndarray) -> Inputs:
    return dataclasses.replace(
        inputs, frame=inputs.frame.iloc[rows].reset_index(drop=True), dataset=inputs.dataset.subset(rows)
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--repetitions", type=int, default=50)
    ap.add_argument("--pyagrum-repetitions", type=int, default=None,
                    help="repetitions per size run with pyAgrum (default: all); the total is extrapolated")
    ap.add_argument("--jobs", type=int, default=-1, help="langboot worker processes (-1 = all cores)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-serial", action="store_true", help="skip the 1-process langboot timing")
    ap.add_argument("--no-pyagrum", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--wait-quiet", type=float, default=0.0, metavar="S",
                    help="first wait up to S seconds for the 1-minute load average to drop below 0.6")
    args = ap.parse_args(argv)

    from langboot.data import read_corpus
    from langboot.evaluation.staged import run_sample, staged_learning

    deadline = time.monotonic() + args.wait_quiet
    while time.monotonic() < deadline and os.getloadavg()[0] >= 0.6:
        time.sleep(5)

    corpus = read_corpus(args.data)
    sets = {"labeled": corpus.labeled, "recognized": corpus.recognized}
    out: dict = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                             "load_average_at_start": os.getloadavg()[0]},
                 "repetitions": args.repetitions, "seed": args.seed}

    t0 = time.perf_counter()
    cold = staged_learning(sets, corpus.instructions, repetitions=args.repetitions, seed=args.seed, n_jobs=args.jobs)
    out["langboot_cold_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    warm = staged_learning(sets, corpus.instructions, repetitions=args.repetitions, seed=args.seed, n_jobs=args.jobs)
    out["langboot_warm_s"] = time.perf_counter() - t0
    # CPU seconds in the runs, per worker: on an otherwise idle machine the wall time is
    # about the busiest worker's CPU time plus start-up; on a shared one it is not.
    out["langboot_warm_cpu_per_worker_s"] = sorted(warm.worker_cpu_s.values())
    assert warm.runs == cold.runs
    n_runs = len(cold.runs)
    out["runs"] = n_runs
    out["sizes"] = list(cold.sizes)
    if not args.no_serial:
        t0 = time.perf_counter()
        serial = staged_learning(sets, corpus.instructions, repetitions=args.repetitions, seed=args.seed, n_jobs=1)
        out["langboot_serial_s"] = time.perf_counter() - t0
        out["serial_equals_parallel"] = serial.runs == cold.runs
        out["langboot_serial_cpu_s"] = sum(serial.worker_cpu_s.values())

    if not args.no_pyagrum:
        import pipelines_pyagrum

        base = load_inputs(args.data)
        inputs = {name: inputs_for(base, ds) for name, ds in sets.items()}
        reps = args.repetitions if args.pyagrum_repetitions is None else min(args.pyagrum_repetitions,
                                                                             args.repetitions)
        ours = {(r.dataset, r.size, r.repetition): r for r in cold.runs}
        same = 0
        done = 0
        t0 = time.perf_counter()
        for name in sets:
            for size in cold.sizes:
                for rep in range(reps):
                    rows = run_sample(args.seed, name, len(sets[name]), size, rep)
                    res = pipelines_pyagrum.run(subset(inputs[name], rows), True)
                    r = ours[(name, size, rep)]
                    same += abs(res.soft - r.soft) < 1e-9 and abs(res.hard - r.hard) < 1e-12
                    done += 1
        elapsed = time.perf_counter() - t0
        out["pyagrum_runs"] = done
        out["pyagrum_s"] = elapsed
        out["pyagrum_total_s"] = elapsed * n_runs / done
        out["pyagrum_extrapolated"] = done != n_runs
        out["pyagrum_same_scores"] = same
        out["ratio_pyagrum_over_langboot"] = out["pyagrum_total_s"] / out["langboot_cold_s"]
        if "langboot_serial_s" in out:
            out["ratio_pyagrum_over_langboot_serial"] = out["pyagrum_total_s"] / out["langboot_serial_s"]

    if args.json:
        print(json.dumps(out))
        return 0
    print(f"staged learning: {n_runs} trainings + evaluations (sizes {', '.join(map(str, cold.sizes))}; "
          f"{args.repetitions} repetitions; labeled + recognized; {os.cpu_count()} cores; "
          f"load average at start {out['machine']['load_average_at_start']:.2f})")
    print(f"  langboot, {args.jobs} jobs, cold (worker start-up included): {out['langboot_cold_s']:7.2f} s")
    cpus = ", ".join(f"{x:.2f}" for x in out["langboot_warm_cpu_per_worker_s"])
    print(f"  langboot, {args.jobs} jobs, warm workers:                    {out['langboot_warm_s']:7.2f} s"
          f"  (CPU s per worker: {cpus})")
    if "langboot_serial_s" in out:
        print(f"  langboot, 1 process:                                  {out['langboot_serial_s']:7.2f} s"
              f"  (CPU {out['langboot_serial_cpu_s']:.2f} s; same numbers as parallel: "
              f"{out['serial_equals_parallel']})")
    if "pyagrum_s" in out:
        ext = f" (extrapolated from {out['pyagrum_runs']} runs)" if out["pyagrum_extrapolated"] else ""
        print(f"  pyAgrum loop, 1 thread:                               {out['pyagrum_total_s']:7.2f} s{ext}")
        print(f"  ratio pyAgrum / langboot (cold, {args.jobs} jobs): {out['ratio_pyagrum_over_langboot']:.1f}x"
              + (f"; per core (1 process): {out['ratio_pyagrum_over_langboot_serial']:.1f}x"
                 if "ratio_pyagrum_over_langboot_serial" in out else ""))
        print(f"  runs with the same soft and hard accuracy: {out['pyagrum_same_scores']} of {out['pyagrum_runs']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
