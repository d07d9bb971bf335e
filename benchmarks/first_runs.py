"""Where the cold timing of ``run.py`` goes: langboot's 1st, 2nd, ... training after the others.

    python benchmarks/first_runs.py [--rounds 7] [--runs 5] [--json]

Each round runs pgmpy's and pyAgrum's pipelines once (as ``run.py`` does between two
langboot runs), then ``gc.collect()``, then langboot's pipeline ``--runs`` times back to
back (the collector on, nothing else in between). It prints, per position in that
sequence, the median over the rounds of the training time and of training +
evaluation. The first run is ``run.py``'s *cold* figure; the later ones approach its
*warm* figure: the difference is the price of caches the other libraries left cold, paid
once. The same work on the same data, so the counts of instructions are the same in
every position (``valgrind``: about 16 M per training). Nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import DEFAULT_DATA, load_inputs  # noqa: E402
from run import pipeline  # noqa: E402


def measure(data: str, rounds: int, runs: int) -> dict:
    inputs = load_inputs(data)
    ours, others = pipeline("langboot"), [pipeline("pgmpy"), pipeline("pyagrum")]
    for fn in (ours, *others):  # untimed warm-up: imports, first-call set-up
        fn(inputs, True)
    training: list[list[float]] = [[] for _ in range(runs)]
    total: list[list[float]] = [[] for _ in range(runs)]
    for _ in range(rounds):
        for fn in others:
            fn(inputs, True)
        gc.collect()
        for k in range(runs):
            res = ours(inputs, True)
            training[k].append(res.seconds["training"])
            total[k].append(res.seconds["training"] + res.seconds["evaluation"])
    return {
        "rounds": rounds,
        "load_average_after": os.getloadavg(),
        "positions": [
            {"run": k + 1, "training_ms": 1e3 * statistics.median(training[k]),
             "training_and_evaluation_ms": 1e3 * statistics.median(total[k])}
            for k in range(runs)
        ],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=7, help="rounds (default 7)")
    ap.add_argument("--runs", type=int, default=5, help="langboot runs back to back per round (default 5)")
    ap.add_argument("--data", default=str(DEFAULT_DATA), help="the authors' bayesian_net folder")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    args = ap.parse_args()
    if args.rounds < 1 or args.runs < 1:
        ap.error("--rounds and --runs must be at least 1")
    out = measure(args.data, args.rounds, args.runs)
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"langboot after pgmpy's and pyAgrum's runs and gc.collect(), median of {out['rounds']} rounds:")
    for p in out["positions"]:
        print(f"  run {p['run']}: training {p['training_ms']:.2f} ms, "
              f"training + evaluation {p['training_and_evaluation_ms']:.2f} ms")
    print("  load average after: {:.2f}, {:.2f}, {:.2f}".format(*out["load_average_after"]))


if __name__ == "__main__":
    main()
