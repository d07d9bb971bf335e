"""The closed-loop benchmark: generated tables and requests, carried out in MuJoCo.

    python benchmarks/closed_loop.py [--seeds 0,1,2 | 0-2] [--requests 70] [--json] [--only after]

The robot is the one ``langboot demo --world physics`` trains (seed 0, 254 experiments,
read from the physics cache when there). For each seed, ``--requests`` requests on
random tables are generated from the lexicon and labelled possible or impossible from
the measured effect statistics (``langboot.experiments.closed_loop``); the requests are
never a list, so nothing can be tuned to them. Each is carried out twice, with the same
world noise:

* **before**: the paper's exact-zero refusal (no calibration), the paper's effect
  descriptors with the nearest experience and the hand-written naming rule, one attempt;
* **after**: the calibrated refusal (docs/refusal.md), the embodied percepts named with
  the learned words, up to two attempts.

Printed per seed and pooled: the four rates the closed loop is judged by (possible effect requests whose
effect happened, impossible requests refused, possible requests refused, perception
agreement on executed actions). Nothing here asserts a figure.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from langboot._json import to_jsonable

GOALS = {"achieved": (">=", 0.90), "refused_impossible": (">=", 0.85), "refused_possible": ("<=", 0.05),
         "perception": (">=", 0.95)}


def _rates_dict(r) -> dict:
    return {"achieved": [r.achieved, r.n_effect_possible], "refused_impossible": [r.refused_impossible, r.n_impossible],
            "refused_possible": [r.refused_possible, r.n_possible], "perception": [r.perception_agrees, r.n_executed]}


def seed_list(text: str) -> list[int]:
    """``"0,1,2"``, ``"0-2"`` or a mix (``"0-2,9"``) as a list of seeds."""
    seeds: list[int] = []
    try:
        for part in filter(None, (p.strip() for p in text.split(","))):
            lo, _, hi = part.partition("-")
            seeds += range(int(lo), int(hi) + 1) if hi else [int(lo)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds are integers or ranges such as 0,1,2 or 0-2; got {text!r}") from None
    if not seeds:
        raise argparse.ArgumentTypeError(f"no seed in {text!r}")
    return seeds


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=seed_list, default="0,1,2", help="0,1,2 or 0-2 (default 0,1,2)")
    ap.add_argument("--requests", type=int, default=70, help="requests per seed")
    ap.add_argument("--only", choices=("before", "after"), default=None)
    ap.add_argument("--jobs", type=int, default=2, help="processes for the training run's simulation")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")

    from langboot.bn import WordAffordanceModel
    from langboot.experiments.closed_loop import ClosedLoopRates, generate_requests, rates, run_closed_loop
    from langboot.experiments.perception_agreement import before_perceiver
    from langboot.experiments.physics import _world
    from langboot.experiments.physics_demo import physics_learning

    cache = Path.home() / ".cache" / "langboot" / "physics"
    print("training the robot (langboot demo --world physics, seed 0) ...", file=sys.stderr)
    pl = physics_learning(cache_dir=cache, n_jobs=args.jobs)
    after_model = pl.model
    before_model = WordAffordanceModel.from_dict({k: v for k, v in after_model.to_dict().items() if k != "refusal"})
    setups = {"before": (before_model, before_perceiver(pl), 1), "after": (after_model, pl.perceiver(), 2)}
    if args.only:
        setups = {args.only: setups[args.only]}
    world = _world(None, True, 1.0)
    seeds = args.seeds
    out: dict = {"seeds": seeds, "requests_per_seed": args.requests, "runs": {}}
    pooled: dict[str, list] = {m: [] for m in setups}
    for seed in seeds:
        requests = generate_requests(args.requests, seed=seed)
        for method, (model, perceiver, attempts) in setups.items():
            print(f"seed {seed}, {method}: {len(requests)} requests ...", file=sys.stderr)
            results = run_closed_loop(model, requests, world=world, perceiver=perceiver, attempts=attempts)
            r = rates(requests, results)
            pooled[method].append(r)
            out["runs"][f"{seed}/{method}"] = {
                **_rates_dict(r),
                "requests": [{"text": q.text, "kind": q.kind, "table": [str(o) for o in q.table],
                              "possible": q.possible, "refused": res.refused, "verdict": res.verdict,
                              "achieved": res.achieved,
                              "attempts": to_jsonable(res.attempts)} for q, res in zip(requests, results,
                                                                                               strict=True)],
            }
    total = {m: ClosedLoopRates(*(sum(getattr(r, f) for r in rs) for f in ClosedLoopRates.__dataclass_fields__))
             for m, rs in pooled.items()}
    out["pooled"] = {m: _rates_dict(r) for m, r in total.items()}
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    names = {"achieved": "possible effect requests achieved (within the attempts)",
             "refused_impossible": "impossible requests refused", "refused_possible": "possible requests refused",
             "perception": "perception agreed with the physics"}
    for method, r in total.items():
        print(f"\n{method} ({len(seeds)} seeds x {args.requests} requests):")
        for key, (k, n) in _rates_dict(r).items():
            per = "  ".join(f"{out['runs'][f'{s}/{method}'][key][0]}/{out['runs'][f'{s}/{method}'][key][1]}"
                            for s in seeds)
            op, goal = GOALS[key]
            print(f"  {names[key]:58} {k:>4}/{n:<4} = {k / n if n else float('nan'):6.1%}   goal {op} {goal:.0%}"
                  f"   per seed: {per}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
