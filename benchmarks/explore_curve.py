"""Learning curve of ``langboot explore``: active exploration against random actions.

    python benchmarks/explore_curve.py [--experiments 150] [--seeds 0,1,2]
        [--strategies info,entropy,random] [--random-also bic] [--plot docs/explore-curve.png]
        [--out benchmarks/results/explore_curve.json]

Runs every strategy once per seed in the MuJoCo world (camera off, about 0.3 s an
experiment), from the same initial random experiments, and measures after every 10
experiences how far the robot's predicted P(effect | action, shape, size) is from the
measured effect statistics (mean total variation over the 18 cells,
:func:`langboot.experiments.explore.effect_error`). Prints the table, writes the JSON
and the plot. The same comparison without the plot: ``langboot explore --curve``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
os.environ.setdefault("MUJOCO_GL", "egl")


def plot(result: dict, path: Path) -> None:
    """Mean TV against experiences (band: min-max over seeds) and falls seen, per strategy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    groups = list(dict.fromkeys((r["strategy"], r["structure_score"]) for r in result["summary"]))
    for s, sc in groups:
        rows = [r for r in result["summary"] if r["strategy"] == s and r["structure_score"] == sc]
        n = [r["n"] for r in rows]
        label = f"{s} ({sc})"
        style = "--" if sc != result["settings"]["structure_score"] else "-"
        (line,) = ax.plot(n, [r["mean_tv"] for r in rows], style, marker="o", ms=3, label=label)
        ax.fill_between(n, [r["min_tv"] for r in rows], [r["max_tv"] for r in rows], color=line.get_color(),
                        alpha=0.15)
        if sc == result["settings"]["structure_score"]:
            bx.plot(n, [r["falls_seen"] for r in rows], style, marker="o", ms=3, color=line.get_color(), label=label)
    seeds = ", ".join(map(str, result["settings"]["seeds"]))
    ax.set(xlabel="experiences", ylabel="mean total variation (18 cells)",
           title=f"Predicted vs measured effect statistics (seeds {seeds})")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    bx.set(xlabel="experiences", ylabel="falls seen (mean over seeds)", title="Rare effect: drops observed")
    bx.grid(alpha=0.3)
    bx.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--experiments", type=int, default=150)
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--strategies", default="info,entropy,random")
    ap.add_argument("--random-also", default="bic")
    ap.add_argument("--score", default="bdeu")
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--initial", type=int, default=6)
    ap.add_argument("--plot", type=Path, default=ROOT / "docs" / "explore-curve.png")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "explore_curve.json")
    args = ap.parse_args()

    from langboot.experiments.explore import explore_curve

    t0 = time.perf_counter()
    result = explore_curve(seeds=[int(s) for s in args.seeds.split(",")], strategies=args.strategies.split(","),
                           n_experiments=args.experiments, every=args.every, n_initial=args.initial,
                           structure_score=args.score, random_also=[s for s in args.random_also.split(",") if s])
    result["seconds"] = time.perf_counter() - t0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    plot(result, args.plot)
    groups = list(dict.fromkeys((r["strategy"], r["structure_score"]) for r in result["summary"]))
    print("n    " + "  ".join(f"{s + ' (' + sc + ')':>30}" for s, sc in groups))
    print("     " + "  ".join(f"{'TV [min-max]  falls  P(falls)':>30}" for _ in groups))
    for n in dict.fromkeys(r["n"] for r in result["summary"]):
        cells = []
        for s, sc in groups:
            r = next(r for r in result["summary"] if r["strategy"] == s and r["structure_score"] == sc and r["n"] == n)
            cells.append(f"{r['mean_tv']:.3f} [{r['min_tv']:.3f}-{r['max_tv']:.3f}] {r['falls_seen']:4.1f} "
                         f"{r['falls_p']:.3f}")
        print(f"{n:<4} " + "  ".join(f"{c:>30}" for c in cells))
    for ch in result["choices"]:
        print(ch["strategy"], ch["seed"], ch["cells"])
    print(f"wrote {args.out} and {args.plot} ({result['seconds']:.0f} s)")


if __name__ == "__main__":
    main()
