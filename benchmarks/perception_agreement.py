"""Does the robot see what it did? Perception agreement per (action, true event).

    python benchmarks/perception_agreement.py [--seeds 1 2 3] [--episodes 80] [--json]

The robot learns from the physics demo's 254 experiments (seed 0: X-means clusters of its
descriptors, five descriptions of each, the word-affordance network). It then perceives
fresh experiments it never learned from (``--seeds``, ``--episodes`` each, every object
kind and action drawn as in the demo) and each perceived effect concept is compared with
what really happened (the simulator's event). Columns: ``before`` = the paper's
descriptors, nearest experience, hand-written rule; ``symbols`` = the embodied
descriptors (displacement, height gain, load-bearing contact), the X-means clusters' own
prediction, the effect named by the learned network; ``after`` = the embodied
descriptors named as the experiences they resemble were described (the effect words as
classifiers of the percepts; :mod:`langboot.experiments.perception_agreement`). Also printed: the adjusted Rand index
of the effect variables' clusters on the training run, before and after.

Nothing is calibrated on the measured episodes: everything learned comes from seed 0.
Runs are cached in ``~/.cache/langboot/physics`` (``--cache``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from langboot._json import to_jsonable

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
os.environ.setdefault("MUJOCO_GL", "egl")

EFFECT_NODES = ("ObjVel", "ObjHandVel", "HandVel", "Contact")


def measure(seeds=(1, 2, 3), episodes: int = 80, cache: Path | None = None, n_jobs: int = 1) -> dict:
    """Train on seed 0, measure on ``seeds``; returns the table, the ARIs and the settings."""
    import dataclasses

    import numpy as np

    from langboot.experiments.perception_agreement import (
        METHODS,
        AgreementRow,
        AgreementTable,
        perception_agreement,
    )
    from langboot.experiments.physics import PhysicsSettings, perceive_physics, simulate_physics
    from langboot.experiments.physics_demo import physics_learning

    training = physics_learning(PhysicsSettings(), cache_dir=cache, n_jobs=n_jobs)
    rows: dict[tuple[str, str], dict] = {}
    for seed in seeds:
        test = simulate_physics(PhysicsSettings(n_experiments=episodes, seed=seed), cache_dir=cache, n_jobs=n_jobs)
        for r in perception_agreement(training, test).rows:
            acc = rows.setdefault((r.action, r.event), {"n": 0, **dict.fromkeys(METHODS, 0)})
            acc["n"] += r.n
            for m in METHODS:
                acc[m] += r.agree[m]
    table = AgreementTable(tuple(AgreementRow(a, e, v["n"], {m: v[m] for m in METHODS})
                                 for (a, e), v in sorted(rows.items())))
    run = training.run
    assert run.descriptors is not None
    paper = dataclasses.replace(run, descriptors=run.descriptors.in_layout("paper"))
    ari_before = perceive_physics(paper, random_state=np.random.default_rng(0).spawn(2)[1]).report(run.truth).ari
    ari_after = training.report.ari
    return {"seeds": list(seeds), "episodes_per_seed": episodes, **to_jsonable(table),
            "ari": {n: {"before": ari_before[n], "after": ari_after[n]} for n in EFFECT_NODES}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--episodes", type=int, default=80)
    ap.add_argument("--cache", type=Path, default=Path.home() / ".cache" / "langboot" / "physics")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = measure(tuple(args.seeds), args.episodes, args.cache, args.jobs)
    if args.json:
        print(json.dumps(out, indent=1))
        return
    print(f"perception agreement on {out['n']} fresh episodes (seeds {', '.join(map(str, out['seeds']))}, "
          f"{out['episodes_per_seed']} each; learned from seed 0)")
    methods = list(out["share"])
    print("| action | true event | n | " + " | ".join(f"agree {m}" for m in methods) + " |")
    print("|---|---|---:|" + "---:|" * len(methods))
    for r in out["rows"]:
        n = r["n"]
        cells = " | ".join(f"{r['agree'][m]} ({100 * r['agree'][m] / n:.0f}%)" for m in methods)
        print(f"| {r['action']} | {r['event']} | {n} | {cells} |")
    s = out["share"]
    print(f"| all | | {out['n']} | " + " | ".join(f"{100 * s[m]:.1f}%" for m in methods) + " |")
    print("\nadjusted Rand index of the effect variables' clusters (training run, seed 0)")
    print("| node | before | after |\n|---|---:|---:|")
    for n, v in out["ari"].items():
        print(f"| {n} | {v['before']:.3f} | {v['after']:.3f} |")


if __name__ == "__main__":
    main()
