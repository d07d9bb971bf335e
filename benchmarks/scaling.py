"""How langboot's cost grows: examples, vocabulary, affordance nodes (pyAgrum side by side).

    python benchmarks/scaling.py                    # default grid, a few minutes
    python benchmarks/scaling.py --quick            # a smaller grid
    python benchmarks/scaling.py --full             # a finer grid
    python benchmarks/scaling.py --out DIR          # where scaling.json / scaling.png go

Synthetic data from random word-affordance networks (:mod:`langboot.bn.synthetic`:
the paper's shape, any size). One factor grows at a time, the others stay at a base
point (8 affordance nodes, 49 words, 2,000 examples):

* examples: 10^3 .. 10^6;
* vocabulary: 49 .. 2,000 words;
* affordance nodes: 8 .. 14 (value counts from ``AFFORDANCE_CARDINALITIES``: the joint
  space grows from 2,592 to 1.1 million configurations).

At every point: one training (K2/BIC structure + CPTs), the evaluation (posteriors over
Action, Color, Shape, Size for 53 random instructions, one batched query), one
instruction query (warm: the contraction path is cached by the first), and the peak of
Python allocations (tracemalloc, which sees numpy's buffers) of a training plus an
evaluation. pyAgrum (structure + parameters, then one LazyPropagation query per
instruction) runs at every point until one of its runs takes longer than
``--pyagrum-budget`` seconds at the next point (its last time scaled linearly with the
factor); larger points of that factor are skipped (and say so).
Times are CPU seconds of this process (``time.process_time``; the machine is shared:
CPU time is less sensitive to the other work than wall-clock, which is recorded too),
medians of repeats. The empirical exponent of each curve is the least-squares slope of
log(time) against log(factor). Nothing asserts a time.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import NON_STOCHASTIC, QUERY, Inputs, canonical, label  # noqa: E402

BASE = {"n_examples": 2000, "n_words": 49, "n_affordances": 8}
GRID = {
    "n_examples": [1000, 10_000, 100_000, 1_000_000],
    "n_words": [49, 200, 500, 2000],
    "n_affordances": [8, 10, 12, 14],
}
FULL = {
    "n_examples": [1000, 3000, 10_000, 30_000, 100_000, 300_000, 1_000_000],
    "n_words": [49, 100, 200, 500, 1000, 2000],
    "n_affordances": [8, 9, 10, 11, 12, 13, 14],
}
QUICK = {
    "n_examples": [1000, 10_000, 100_000],
    "n_words": [49, 200, 1000],
    "n_affordances": [8, 11, 14],
}
N_INSTRUCTIONS = 53
LABELS = {"n_examples": "training examples", "n_words": "vocabulary (words)", "n_affordances": "affordance nodes"}


def _cpu_wall(fn, *args):
    gc.collect()
    c, t = time.process_time(), time.perf_counter()
    out = fn(*args)
    return time.process_time() - c, time.perf_counter() - t, out


def _repeat(fn, *args, budget: float = 1.0, max_repeat: int = 5):
    """Median CPU and wall time of ``fn(*args)`` over repeats within ``budget`` seconds."""
    cpus, walls = [], []
    out = None
    start = time.perf_counter()
    while len(cpus) < max_repeat:
        c, w, out = _cpu_wall(fn, *args)
        cpus.append(c)
        walls.append(w)
        if time.perf_counter() - start > budget:
            break
    return statistics.median(cpus), statistics.median(walls), len(cpus), out


def langboot_point(problem, ds, instructions) -> dict:
    from langboot.bn import WordAffordanceModel

    def train():
        return WordAffordanceModel().fit(ds)

    fit_cpu, fit_wall, n_fit, model = _repeat(train)
    first_cpu, first_wall, _ = _cpu_wall(lambda: model.posterior_batch(QUERY, instructions))

    def evaluate():
        # A fresh engine each time (as after every training); the contraction path of a
        # structure is cached across engines, as it is when training repeats.
        model._engine = None
        return model.posterior_batch(QUERY, instructions)

    ev_cpu, ev_wall, n_ev, post = _repeat(evaluate)
    one = instructions[0]
    model.posterior(QUERY, words=one)  # path of the single-query shape
    q_cpu, q_wall, n_q, _ = _repeat(lambda: model.posterior(QUERY, words=one), budget=0.3, max_repeat=20)

    gc.collect()
    tracemalloc.start()
    try:
        m2 = WordAffordanceModel().fit(ds)
        m2.posterior_batch(QUERY, instructions)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    truth = {n: set(ps) for n, ps in problem.structure}
    got = {n: set(ps) for n, ps in model.structure_}
    words = problem.schema.word_names
    return {
        "train_cpu_s": fit_cpu, "train_wall_s": fit_wall, "train_repeats": n_fit,
        "eval_cpu_s": ev_cpu, "eval_wall_s": ev_wall, "eval_repeats": n_ev,
        "query_cpu_s": q_cpu, "query_wall_s": q_wall, "query_repeats": n_q,
        "peak_python_mib": peak / 2**20,
        "distinct_affordance_configurations": int(
            len(np.unique(ds.data[:, : len(problem.schema.affordance_names)], axis=0))
        ),
        "word_parents_recovered": sum(got[w] == truth[w] for w in words) / len(words),
        "posteriors": post.probabilities,
        "structure": dict(model.structure_),
    }


def pyagrum_inputs(ds, instructions) -> Inputs:
    import pandas as pd

    schema = ds.schema
    values = {v.name: tuple(label(x) for x in v.values) for v in schema}
    frame = pd.DataFrame(
        {v.name: np.asarray(values[v.name], dtype=object)[ds.data[:, k]] for k, v in enumerate(schema)}
    )
    return Inputs(
        names=schema.names, affordances=schema.affordance_names, words=schema.word_names, values=values,
        frame=frame, instruction_words=tuple(tuple(i) for i in instructions),
        compatible=np.zeros((len(instructions),) + tuple(len(values[q]) for q in QUERY), dtype=bool),
        dataset=ds, instructions=None,
    )


def pyagrum_point(ds, instructions, langboot_structure) -> dict:
    import pipelines_pyagrum as P

    inputs = pyagrum_inputs(ds, instructions)
    gc.collect()
    c0, t0 = time.process_time(), time.perf_counter()
    tmpl = P.template(inputs)
    structure, dag, learner = P.learn_structure(inputs, True, tmpl)
    bn = P.fit_model(inputs, dag, learner)
    c1, t1 = time.process_time(), time.perf_counter()
    post = P.posteriors(inputs, bn)
    c2, t2 = time.process_time(), time.perf_counter()
    one = Inputs(**{**inputs.__dict__, "instruction_words": inputs.instruction_words[:1],
                    "compatible": inputs.compatible[:1]})
    c3 = time.process_time()
    P.posteriors(one, bn)
    c4 = time.process_time()
    ours = canonical(langboot_structure, inputs.names)
    return {
        "train_cpu_s": c1 - c0, "train_wall_s": t1 - t0,
        "eval_cpu_s": c2 - c1, "eval_wall_s": t2 - t1,
        "query_cpu_s": c4 - c3,
        "same_structure": structure == ours,
        "posteriors": post,
    }


def exponent(xs, ys) -> float | None:
    pts = [(x, y) for x, y in zip(xs, ys, strict=True) if y is not None and y > 0]
    if len(pts) < 2:
        return None
    lx, ly = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(lx, ly, 1)[0])


def run(grid: dict, *, seed: int, pyagrum_budget: float, say) -> dict:
    from langboot.bn.synthetic import random_problem

    results: dict[str, list[dict]] = {}
    for factor, xs in grid.items():
        rows = []
        pyagrum_last: tuple[float, float] | None = None  # (x, seconds) of pyAgrum's last run
        for x in xs:
            point = {**BASE, factor: x}
            problem = random_problem(point["n_affordances"], point["n_words"], seed=seed)
            ds = problem.sample(point["n_examples"], seed=seed + 1)
            instructions = problem.instructions(N_INSTRUCTIONS, seed=seed + 2)
            lb = langboot_point(problem, ds, instructions)
            row = {"factor": factor, "x": x, **point,
                   "langboot": {k: v for k, v in lb.items() if k not in ("posteriors", "structure")}}
            pa = None
            if pyagrum_last is None or pyagrum_last[1] * x / pyagrum_last[0] <= pyagrum_budget:
                pa = pyagrum_point(ds, instructions, lb["structure"])
                diff = float(np.abs(pa["posteriors"] - lb["posteriors"]).max())
                row["pyagrum"] = {k: v for k, v in pa.items() if k != "posteriors"}
                row["pyagrum"]["max_abs_posterior_difference"] = diff
                pyagrum_last = (x, pa["train_wall_s"] + pa["eval_wall_s"])
            else:
                row["pyagrum"] = None
            rows.append(row)
            L = row["langboot"]
            msg = (f"{factor}={x:>8}: langboot train {L['train_cpu_s'] * 1e3:9.1f} ms, eval "
                   f"{L['eval_cpu_s'] * 1e3:7.2f} ms, query {L['query_cpu_s'] * 1e3:6.3f} ms, peak "
                   f"{L['peak_python_mib']:7.1f} MiB (u={L['distinct_affordance_configurations']})")
            if pa is not None:
                P = row["pyagrum"]
                msg += (f" | pyAgrum train {P['train_cpu_s'] * 1e3:9.1f} ms, eval {P['eval_cpu_s'] * 1e3:8.1f} ms"
                        f" (same structure: {P['same_structure']}, max |dp| {P['max_abs_posterior_difference']:.1e})")
            else:
                msg += " | pyAgrum skipped (predicted over --pyagrum-budget)"
            say(msg)
        results[factor] = rows
    return results


def exponents(results: dict) -> dict:
    out: dict[str, dict[str, float | None]] = {}
    for factor, rows in results.items():
        xs = [r["x"] for r in rows]
        e: dict[str, float | None] = {}
        for what in ("train_cpu_s", "eval_cpu_s", "query_cpu_s", "peak_python_mib"):
            e[f"langboot_{what}"] = exponent(xs, [r["langboot"][what] for r in rows])
        for what in ("train_cpu_s", "eval_cpu_s"):
            ys = [r["pyagrum"][what] if r["pyagrum"] else None for r in rows]
            e[f"pyagrum_{what}"] = exponent(xs, ys)
        out[factor] = e
    return out


def plot(results: dict, exps: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(5.2 * len(results), 4.6), squeeze=False)
    for ax, (factor, rows) in zip(axes[0], results.items(), strict=True):
        xs = [r["x"] for r in rows]
        series = [
            ("langboot training", [r["langboot"]["train_cpu_s"] for r in rows], "C0", "-", "langboot_train_cpu_s"),
            ("langboot evaluation (53)", [r["langboot"]["eval_cpu_s"] for r in rows], "C1", "-",
             "langboot_eval_cpu_s"),
            ("langboot one query", [r["langboot"]["query_cpu_s"] for r in rows], "C2", "-", "langboot_query_cpu_s"),
            ("pyAgrum training", [r["pyagrum"]["train_cpu_s"] if r["pyagrum"] else None for r in rows], "C0", "--",
             "pyagrum_train_cpu_s"),
            ("pyAgrum evaluation (53)", [r["pyagrum"]["eval_cpu_s"] if r["pyagrum"] else None for r in rows], "C1",
             "--", "pyagrum_eval_cpu_s"),
        ]
        for name, ys, color, style, key in series:
            pts = [(x, y) for x, y in zip(xs, ys, strict=True) if y]
            if not pts:
                continue
            e = exps[factor].get(key)
            ax.loglog(*zip(*pts, strict=True), style, marker="o", ms=3, color=color,
                      label=f"{name} (slope {e:.2f})" if e is not None else name)
        ax2 = ax.twinx()
        ax2.set_yscale("log")
        ax2.plot(xs, [r["langboot"]["peak_python_mib"] for r in rows], ":", color="C3", marker="s", ms=3)
        ax2.set_ylabel("langboot peak memory (MiB, dotted)", color="C3")
        ax.set_xlabel(LABELS[factor])
        ax.set_ylabel("CPU seconds")
        ax.set_title(f"growing {LABELS[factor]}")
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a smaller grid (3 points per factor)")
    ap.add_argument("--full", action="store_true", help="a finer grid (6-7 points per factor; ~3x longer)")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results"),
                    help="folder for scaling.json and scaling.png (default benchmarks/results)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pyagrum-budget", type=float, default=40.0,
                    help="skip pyAgrum where its run is predicted to take longer than this (s)")
    ap.add_argument("--factor", choices=sorted(GRID), action="append",
                    help="only this factor (repeatable)")
    ap.add_argument("--json", action="store_true", help="print the JSON instead of text")
    args = ap.parse_args(argv)
    grid = QUICK if args.quick else FULL if args.full else GRID
    if args.factor:
        grid = {k: v for k, v in grid.items() if k in args.factor}

    def say(*a) -> None:
        if not args.json:
            print(*a, flush=True)

    load_before = os.getloadavg()
    t0 = time.perf_counter()
    results = run(grid, seed=args.seed, pyagrum_budget=args.pyagrum_budget, say=say)
    exps = exponents(results)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report = {
        "base": BASE, "grid": grid, "seed": args.seed, "cpus": os.cpu_count(),
        "load_average": {"before": load_before, "after": os.getloadavg()},
        "seconds": time.perf_counter() - t0, "results": results, "exponents": exps,
        "non_stochastic": list(NON_STOCHASTIC),
    }
    (out / "scaling.json").write_text(json.dumps(report, indent=1) + "\n")
    plot(results, exps, out / "scaling.png")
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    say()
    say("empirical exponents (slope of log CPU time, or log memory, against log factor):")
    for factor, e in exps.items():
        say(f"  {LABELS[factor]:20s} " + ", ".join(f"{k} {v:.2f}" for k, v in e.items() if v is not None))
    say(f"load average before {', '.join(f'{x:.2f}' for x in load_before)}, after "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} CPUs; "
        f"{report['seconds']:.0f} s; wrote {out / 'scaling.json'} and {out / 'scaling.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
