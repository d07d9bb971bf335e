"""Refusals: the paper's exact-zero rule beside the calibrated one (docs/refusal.md).

    python benchmarks/refusals.py [--data DIR] [--iterated OUT] [--json]

For the authors' labeled and recognized data (both networks), the demo world (seed 0,
labeled), the physics world (seed 0, labeled; simulated or read from the cache) and,
with ``--iterated OUT`` (the folder ``langboot speech iterate -o OUT`` wrote), the
iterated speech model: how many of the demo world's 9 impossible and contradictory
built-in instructions each rule refuses, and how many of its 49 possible ones. Every
model is calibrated on its own training data only (alpha = 0.02).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import DEFAULT_DATA  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--iterated", type=Path, default=None)
    ap.add_argument("--no-physics", action="store_true", help="skip the physics world (needs MuJoCo)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    from langboot.bn import WordAffordanceModel
    from langboot.data import read_corpus
    from langboot.experiments.refusals import refusal_figures

    rows = []
    corpus = read_corpus(args.data)
    for which in ("labeled", "recognized"):
        ds = corpus.get(which)
        for wa in (True, False):
            m = WordAffordanceModel(with_affordances=wa).fit(ds)
            rows.append(refusal_figures(m, source=f"authors, {which}", name="with" if wa else "without",
                                        dataset=ds))
    from langboot.data.conditions import LABELED, Topology
    from langboot.experiments.demo import run_demo

    demo = run_demo(seed=0)
    for topo, name in ((Topology.WITH_AFFORDANCES, "with"), (Topology.WITHOUT_AFFORDANCES, "without")):
        rows.append(refusal_figures(demo.conditions.model(LABELED, topo), source="demo world", name=name))
    if not args.no_physics:
        from langboot.experiments.physics_demo import run_physics_demo

        result, _, _ = run_physics_demo(cache_dir=Path.home() / ".cache" / "langboot" / "physics", n_jobs=2)
        for topo, name in ((Topology.WITH_AFFORDANCES, "with"), (Topology.WITHOUT_AFFORDANCES, "without")):
            rows.append(refusal_figures(result.conditions.model(LABELED, topo), source="physics world", name=name))
    if args.iterated is not None:
        it = read_corpus(args.iterated)
        ds = it.get("recognized")
        m = WordAffordanceModel().fit(ds)
        rows.append(refusal_figures(m, source="iterated speech (hard)", name="with", dataset=ds))
    if args.json:
        print(json.dumps([asdict(r) for r in rows], indent=1))
        return 0
    print(f"{'training data':26} {'network':8} {'impossible refused':>22} {'possible refused':>20} {'threshold':>10}")
    print(f"{'':26} {'':8} {'exact zero':>11}{'calibrated':>11} {'exact zero':>10} {'calibrated':>9}")
    for r in rows:
        print(f"{r.source:26} {r.model:8} {r.old_impossible:>5}/{r.n_impossible:<5}{r.new_impossible:>5}/"
              f"{r.n_impossible:<5} {r.old_possible:>4}/{r.n_possible:<5}{r.new_possible:>4}/{r.n_possible:<5}"
              f"{r.threshold:>10.2f}")
    for r in rows:
        print(f"  {r.source}, {r.model}: refuses {'; '.join(r.refused_texts) or '(none)'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
