"""One full training + one evaluation, langboot vs pgmpy vs pyAgrum, timed side by side.

    python benchmarks/run.py [--repeat N] [--json]

A run is: K2/BIC structure (METHOD §3) and CPTs (§4) learned on the 1270 labeled
examples, then the posteriors of the 53 instructions and their soft and hard accuracy
(§7). Reading the files is not timed. Before timing, each reference pipeline is checked
against langboot: same structure, same accuracies, same posteriors (printed). Times are
medians of interleaved rounds (the machine is shared: medians, not means); nothing here
asserts a time. Two timings, both side by side and both reported with the goals:

- *cold*: in each round, each pipeline runs once, right after a full ``gc.collect()``
  and the other libraries' runs (like one training in a fresh session);
- *warm*: in each round, each pipeline runs ``--warm`` times back to back with the
  garbage collector off (``timeit``'s convention), and the median of those runs is the
  round's figure (pgmpy, whose one run takes seconds, runs twice); like the many
  trainings of a sweep. A few-millisecond run is slowed about 1.5-2x by the caches the
  other libraries and the collector leave cold; a run of 0.1-2 s hardly at all.

Memory: the peak of Python allocations during one run (tracemalloc,
which sees numpy's buffers but not pyAgrum's C++ heap) and the growth of the peak
resident set of a fresh process running the pipeline once (VmHWM after a reset).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import DEFAULT_DATA, Inputs, Result, Stopwatch, accuracies, canonical, load_inputs  # noqa: E402

PIPELINES = ("langboot", "pgmpy", "pyagrum")


def run_langboot(inputs: Inputs, with_affordances: bool = True) -> Result:
    from langboot.bn import WordAffordanceModel
    from langboot.evaluation import evaluate

    sw = Stopwatch()
    model = WordAffordanceModel(with_affordances=with_affordances).fit(inputs.dataset)
    sw.lap("training")
    ev = evaluate(model, inputs.instructions)
    sw.lap("evaluation")
    return Result(dict(model.structure_), ev.posteriors, ev.soft, ev.hard, sw.seconds, sw.cpu_seconds)


def pipeline(name: str):
    if name == "langboot":
        return run_langboot
    if name == "pgmpy":
        import pipelines_pgmpy

        return pipelines_pgmpy.run
    if name == "pyagrum":
        import pipelines_pyagrum

        return pipelines_pyagrum.run
    raise ValueError(f"unknown pipeline {name!r}; expected one of {', '.join(PIPELINES)}")


def check(inputs: Inputs, name: str, reference: Result, with_affordances: bool) -> dict:
    """Compare one reference pipeline's run with langboot's."""
    got = pipeline(name)(inputs, with_affordances)
    want_s = canonical(reference.structure, inputs.names)
    got_s = canonical(got.structure, inputs.names)
    differ = {n: {"langboot": want_s[n], name: got_s[n]} for n in inputs.names if want_s[n] != got_s[n]}
    soft, hard = accuracies(reference.posteriors, inputs.compatible)
    return {
        "with_affordances": with_affordances,
        "same_structure": not differ,
        "structure_differences": differ,
        "arcs": sum(len(p) for p in got_s.values()),
        "soft": got.soft,
        "hard": got.hard,
        "langboot_soft": reference.soft,
        "langboot_hard": reference.hard,
        # (and the shared scoring helper agrees with langboot's evaluate on its posteriors)
        "same_accuracies": abs(got.soft - reference.soft) < 1e-9 and got.hard == reference.hard
        and abs(soft - reference.soft) < 1e-12 and hard == reference.hard,
        "max_abs_posterior_difference": float(np.abs(got.posteriors - reference.posteriors).max()),
    }


#: The phases that make up "training" (structure + parameters) in each pipeline.
TRAINING_PHASES = {
    "langboot": ("training",),
    "pgmpy": ("structure", "parameters"),
    "pyagrum": ("structure", "parameters"),
}
#: The speed goals: langboot at least this many times faster than the reference, as
#: (reference, what is timed, at least).
GOALS = (
    ("pyagrum", "training", 10.0),
    ("pyagrum", "total", 30.0),
    ("pgmpy", "total", 300.0),
)


def timed(fn, inputs: Inputs) -> tuple[float, float, dict[str, float], dict[str, float]]:
    """Wall-clock and CPU time (this process, all threads) of one run, and its phases."""
    gc.collect()
    return timed_once(fn, inputs)


def timed_warm(fn, inputs: Inputs, runs: int) -> tuple[float, float, dict[str, float], dict[str, float]]:
    """Like :func:`timed`, the median of ``runs`` back-to-back runs with the collector off."""
    gc.collect()
    gc.disable()
    try:
        out = [timed_once(fn, inputs) for _ in range(runs)]
    finally:
        gc.enable()
    k = sorted(range(runs), key=lambda i: out[i][0])[(runs - 1) // 2]  # the (lower) median run
    return out[k]


def timed_once(fn, inputs: Inputs) -> tuple[float, float, dict[str, float], dict[str, float]]:
    c = time.process_time()
    t = time.perf_counter()
    res = fn(inputs, True)
    wall = time.perf_counter() - t
    return wall, time.process_time() - c, res.seconds, res.cpu_seconds


def compare(times: dict[str, list[float]], cpu: dict[str, list[float]],
            phases: dict[str, list[dict[str, float]]], cpu_phases: dict[str, list[dict[str, float]]]) -> dict:
    """Medians, ratios to langboot (whole run and training alone) and the goals."""
    side = {n: summary(v) for n, v in times.items()}
    for n in PIPELINES:
        side[n]["cpu_median_s"] = statistics.median(cpu[n])
        side[n]["phases_median_s"] = {
            k: statistics.median(p[k] for p in phases[n]) for k in phases[n][0]
        }
    base = side["langboot"]["median_s"]
    ratios = {f"{n}/langboot": side[n]["median_s"] / base for n in ("pgmpy", "pyagrum")}
    cpu_base = side["langboot"]["cpu_median_s"]
    cpu_ratios = {f"{n}/langboot": side[n]["cpu_median_s"] / cpu_base for n in ("pgmpy", "pyagrum")}
    # Training alone (structure + parameters), per round, wall-clock and CPU.
    training: dict[str, dict[str, float]] = {}
    for n in PIPELINES:
        keys = TRAINING_PHASES[n]
        training[n] = {
            "median_s": statistics.median(sum(p[k] for k in keys) for p in phases[n]),
            "cpu_median_s": statistics.median(sum(p[k] for k in keys) for p in cpu_phases[n]),
        }
    training_ratios = {
        f"{n}/langboot": training[n]["median_s"] / training["langboot"]["median_s"] for n in ("pgmpy", "pyagrum")
    }
    training_cpu_ratios = {
        f"{n}/langboot": training[n]["cpu_median_s"] / training["langboot"]["cpu_median_s"]
        for n in ("pgmpy", "pyagrum")
    }
    goals = []
    for ref, what, target in GOALS:
        wall = (training_ratios if what == "training" else ratios)[f"{ref}/langboot"]
        cpu_r = (training_cpu_ratios if what == "training" else cpu_ratios)[f"{ref}/langboot"]
        goals.append({"reference": ref, "what": what, "at_least": target, "wall_ratio": wall, "cpu_ratio": cpu_r,
                      "met_wall": wall >= target, "met_cpu": cpu_r >= target})
    return {"side_by_side": side, "ratios": ratios, "cpu_ratios": cpu_ratios, "training": training,
            "training_ratios": training_ratios, "training_cpu_ratios": training_cpu_ratios, "goals": goals}


def _status_kib(field: str) -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    except OSError:
        pass
    return None


def memory_child(name: str, data: str) -> None:
    """Run one pipeline once in this (fresh) process; print its peak RSS growth.

    The peak (VmHWM) is reset just before the run (``/proc/self/clear_refs``), so the
    imports and the data loading do not hide it; elsewhere ru_maxrss is the fallback.
    """
    inputs = load_inputs(data)
    fn = pipeline(name)
    if name == "langboot":
        import langboot.bn  # noqa: F401  (imported before the baseline, like the others)
    gc.collect()
    before = _status_kib("VmRSS")
    try:
        Path("/proc/self/clear_refs").write_text("5")
        reset = True
    except OSError:
        reset = False
    if not reset or before is None:
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    fn(inputs, True)
    peak = _status_kib("VmHWM") if reset else None
    if peak is None:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"rss_before_kib": before, "rss_peak_kib": peak}))


def peak_python_mib(fn, inputs: Inputs) -> float:
    gc.collect()
    tracemalloc.start()
    try:
        fn(inputs, True)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak / 2**20


def rss_growth_mib(name: str, data: str) -> float | None:
    proc = subprocess.run(
        [sys.executable, __file__, "--memory-child", name, "--data", data],
        capture_output=True, text=True, check=False,
    )
    if proc.returncode != 0:
        print(proc.stderr, file=sys.stderr)
        return None
    d = json.loads(proc.stdout.strip().splitlines()[-1])
    return (d["rss_peak_kib"] - d["rss_before_kib"]) / 1024


def summary(values: list[float]) -> dict:
    return {
        "median_s": statistics.median(values),
        "min_s": min(values),
        "max_s": max(values),
        "n": len(values),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7, help="side-by-side rounds (default 7)")
    ap.add_argument("--pgmpy-repeat", type=int, default=None,
                    help="rounds that also run pgmpy (default: min(repeat, 5); it takes seconds)")
    ap.add_argument("--alone", type=int, default=300,
                    help="repeats of the langboot pipeline alone (default 300)")
    ap.add_argument("--warm", type=int, default=5,
                    help="back-to-back runs per pipeline and round of the warm timing (default 5; pgmpy: 2)")
    ap.add_argument("--data", default=str(DEFAULT_DATA), help="the authors' bayesian_net folder")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    ap.add_argument("--no-memory", action="store_true", help="skip the memory measurements")
    ap.add_argument("--memory-child", choices=PIPELINES, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.memory_child:
        memory_child(args.memory_child, args.data)
        return 0
    if args.repeat < 1 or args.alone < 1 or args.warm < 1:
        ap.error("--repeat, --alone and --warm must be >= 1")
    pg_repeat = min(args.repeat, 5) if args.pgmpy_repeat is None else min(args.pgmpy_repeat, args.repeat)

    def say(*a) -> None:
        if not args.json:
            print(*a, flush=True)

    inputs = load_inputs(args.data)
    fns = {name: pipeline(name) for name in PIPELINES}

    # 1. Checks (also the warm-up run of every pipeline).
    say(f"data: {args.data} ({len(inputs.frame)} examples, {len(inputs.instruction_words)} instructions)")
    checks: dict[str, list[dict]] = {}
    all_ok = True
    for with_aff in (True, False):
        ref = run_langboot(inputs, with_aff)
        for name in ("pgmpy", "pyagrum"):
            c = check(inputs, name, ref, with_aff)
            checks.setdefault(name, []).append(c)
            ok = c["same_structure"] and c["same_accuracies"]
            all_ok &= ok
            say(
                f"check {name:8s} {'with' if with_aff else 'without'} affordances: "
                f"structure {'same' if c['same_structure'] else 'DIFFERENT'} ({c['arcs']} arcs), "
                f"soft {c['soft']:.6f} vs {c['langboot_soft']:.6f}, hard {c['hard']:.6f} vs "
                f"{c['langboot_hard']:.6f}, max |posterior diff| {c['max_abs_posterior_difference']:.1e}"
                f" -> {'OK' if ok else 'MISMATCH'}"
            )
            if c["structure_differences"]:
                say("   differences:", c["structure_differences"])

    # 2. Side by side, interleaved rounds: cold (one run) and warm (--warm runs, no gc).
    load_before = os.getloadavg()
    timings = {}
    for kind in ("cold", "warm"):
        times: dict[str, list[float]] = {n: [] for n in PIPELINES}
        cpu: dict[str, list[float]] = {n: [] for n in PIPELINES}
        phases: dict[str, list[dict[str, float]]] = {n: [] for n in PIPELINES}
        cpu_phases: dict[str, list[dict[str, float]]] = {n: [] for n in PIPELINES}
        for r in range(args.repeat):
            for name in PIPELINES:
                if name == "pgmpy" and r >= pg_repeat:
                    continue
                if kind == "cold":
                    t, c, ph, cph = timed(fns[name], inputs)
                else:
                    t, c, ph, cph = timed_warm(fns[name], inputs, min(args.warm, 2) if name == "pgmpy" else args.warm)
                times[name].append(t)
                cpu[name].append(c)
                phases[name].append(ph)
                cpu_phases[name].append(cph)
        timings[kind] = compare(times, cpu, phases, cpu_phases)
    cold = timings["cold"]
    side, ratios, cpu_ratios = cold["side_by_side"], cold["ratios"], cold["cpu_ratios"]
    training, training_ratios = cold["training"], cold["training_ratios"]
    training_cpu_ratios = cold["training_cpu_ratios"]
    goals = cold["goals"]
    load_after = os.getloadavg()

    # 3. langboot alone, many repeats.
    alone, alone_cpu = [], []
    for _ in range(args.alone):
        c = time.process_time()
        t = time.perf_counter()
        run_langboot(inputs, True)
        alone.append(time.perf_counter() - t)
        alone_cpu.append(time.process_time() - c)
    alone_s = summary(alone)
    alone_s["p90_s"] = float(np.percentile(alone, 90))
    alone_s["cpu_median_s"] = statistics.median(alone_cpu)

    # 4. Memory.
    memory: dict[str, dict[str, float | None]] = {}
    if not args.no_memory:
        for name in PIPELINES:
            memory[name] = {
                "python_peak_mib": peak_python_mib(fns[name], inputs),
                "rss_growth_mib": rss_growth_mib(name, args.data),
            }

    import pgmpy
    import pyagrum

    import langboot

    report = {
        "machine": {
            "python": platform.python_version(),
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "numpy": np.__version__,
            "langboot": langboot.__version__,
            "pgmpy": pgmpy.__version__,
            "pyagrum": pyagrum.__version__,
        },
        "task": "K2/BIC structure + CPTs on 1270 labeled examples, then the 53 instructions",
        "checks_ok": all_ok,
        "checks": checks,
        "side_by_side": side,
        "ratios": ratios,
        "cpu_ratios": cpu_ratios,
        "training": training,
        "training_ratios": training_ratios,
        "training_cpu_ratios": training_cpu_ratios,
        "goals": goals,
        "warm": timings["warm"],
        "load_average": {"before": load_before, "after": load_after},
        "langboot_alone": alone_s,
        "memory": memory,
    }
    if args.json:
        print(json.dumps(report, indent=1))
        return 0 if all_ok else 1

    for kind in ("cold", "warm"):
        t = timings[kind]
        how = ("one run each, after gc.collect()" if kind == "cold"
               else f"median of {args.warm} back-to-back runs each (pgmpy {min(args.warm, 2)}), gc off")
        say()
        say(f"{kind}: side by side, {args.repeat} interleaved rounds (pgmpy in {pg_repeat}), {how}; "
            "median [min, max]:")
        for n in PIPELINES:
            s = t["side_by_side"][n]
            ph = ", ".join(f"{k} {v * 1e3:.1f}" for k, v in s["phases_median_s"].items())
            say(f"  {n:8s} {s['median_s'] * 1e3:9.1f} ms  [{s['min_s'] * 1e3:.1f}, {s['max_s'] * 1e3:.1f}]"
                f"  cpu {s['cpu_median_s'] * 1e3:.1f} ms  (n={s['n']}; phases ms: {ph})")
        for k, v in t["ratios"].items():
            say(f"  ratio {k}: {v:.1f}x wall-clock, {t['cpu_ratios'][k]:.1f}x CPU time")
        say("  training alone (structure + parameters), median ms wall / CPU: " + ", ".join(
            f"{n} {t['training'][n]['median_s'] * 1e3:.1f} / {t['training'][n]['cpu_median_s'] * 1e3:.1f}"
            for n in PIPELINES))
        for k, v in t["training_ratios"].items():
            say(f"  training ratio {k}: {v:.1f}x wall-clock, {t['training_cpu_ratios'][k]:.1f}x CPU time")
    for kind in ("cold", "warm"):
        say()
        say(f"speed goals, {kind} timing, measured side by side in this run:")
        for g in timings[kind]["goals"]:
            what = "training alone" if g["what"] == "training" else "training + evaluation"
            say(f"  {what:22s} vs {g['reference']:8s} >= {g['at_least']:5.0f}x: {g['wall_ratio']:7.1f}x wall "
                f"({'met' if g['met_wall'] else 'NOT met'}), {g['cpu_ratio']:7.1f}x CPU "
                f"({'met' if g['met_cpu'] else 'NOT met'})")
    say(f"  load average (1, 5, 15 min) before {', '.join(f'{x:.2f}' for x in load_before)}; "
        f"after {', '.join(f'{x:.2f}' for x in load_after)} on {os.cpu_count()} CPUs")
    say()
    say(f"langboot alone, {alone_s['n']} repeats: median {alone_s['median_s'] * 1e3:.2f} ms per "
        f"training + evaluation (min {alone_s['min_s'] * 1e3:.2f}, p90 {alone_s['p90_s'] * 1e3:.2f}; "
        f"CPU median {alone_s['cpu_median_s'] * 1e3:.2f})")
    if memory:
        say()
        say("memory of one run: Python peak (tracemalloc) / peak RSS growth in a fresh process")
        for n, m in memory.items():
            rss = "n/a" if m["rss_growth_mib"] is None else f"{m['rss_growth_mib']:.1f} MiB"
            say(f"  {n:8s} {m['python_peak_mib']:7.1f} MiB / {rss}")
    if not all_ok:
        say("\nWARNING: a reference pipeline disagrees with langboot (see the checks above)")
    return 0 if all_ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
