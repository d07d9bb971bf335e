"""Start-up of the CLI: whole-process times of ``langboot instruct`` and ``langboot act``,
and where their imports go.

    python benchmarks/bench_startup.py [--demo DIR] [--runs 7] [--before SRC] [--json]

``--demo`` is the output folder of ``langboot demo --world physics -o DIR`` (its
``model.json`` and ``data/``); without it the script makes one in a temporary folder
first (simulated experiments come from the physics cache when they are there).

Measured, each command run as its own process (``python -m langboot ...``):

* ``instruct``: a typed instruction on two objects with the physics demo's model;
* ``act``: the same instruction carried out in MuJoCo with the demo's experience
  (``--experience``: the robot also perceives the effect), no video;
* ``python -c pass`` and ``import numpy``: the floor any Python command sits on.

The timed trees' bytecode is compiled first, as an installed package's is
(``--source-only``: not, so that with ``PYTHONDONTWRITEBYTECODE=1`` every start compiles
langboot's modules from source, about 0.1 s for ``instruct``).

Whole-process times come from hyperfine when it is installed (``apt-get install
hyperfine``; ``make system-deps`` does), else from repeated ``subprocess`` runs; both give
the median wall-clock time and the user + system CPU time. Then every command runs
``--runs`` more times under ``python -X importtime``; the tables give the median import
time per top-level package (the sum of its modules' own times, so nested packages are not
counted twice) and the median of the whole import.

``--before SRC`` also times another source tree's langboot with the same inputs (an
earlier commit: ``git archive COMMIT src | tar -x -C /tmp/before``, then ``--before
/tmp/before/src``). The two trees then run alternately, run by run (``subprocess``
timing: hyperfine cannot interleave), so both meet the same load.

The machine is shared: the output starts with ``uptime``, and CPU time is printed beside
wall time because other sessions' load inflates the latter more. Nothing here asserts a
time; ``tests/cli/test_startup.py`` checks which modules the commands import.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
INSTRUCTION = "rolls the ball"
OBJECTS = ("small yellow circle", "medium green1 box")


def environment(src: Path) -> dict[str, str]:
    """The environment of the timed processes: ``src``'s langboot first on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(src), *filter(None, [env.get("PYTHONPATH")])])
    env.setdefault("MUJOCO_GL", "egl")
    return env


def commands(demo: Path) -> dict[str, list[str]]:
    """The timed commands, by name."""
    lb = [sys.executable, "-m", "langboot"]
    objects = [a for o in OBJECTS for a in ("--object", o)]
    return {
        "python -c pass": [sys.executable, "-c", "pass"],
        "import numpy": [sys.executable, "-c", "import numpy"],
        "instruct": [*lb, "instruct", "--model", str(demo / "model.json"), *objects, INSTRUCTION],
        # the physics world names the round shape "ball", the paper's data "circle"
        "act": [*lb, "act", "--model", str(demo / "model.json"), "--experience", str(demo / "data"),
                *[a.replace("circle", "ball") for a in objects], INSTRUCTION],
    }


def make_demo(where: Path, env: dict[str, str]) -> Path:
    """Run the physics demo into ``where`` (its model and experience are the inputs)."""
    subprocess.run([sys.executable, "-m", "langboot", "demo", "--world", "physics", "-o", str(where), "--json"],
                   check=True, env=env, stdout=subprocess.DEVNULL)
    return where


def hyperfine(cmds: dict[str, list[str]], runs: int, env: dict[str, str]) -> dict[str, dict[str, float]]:
    """Whole-process times with hyperfine: name -> median and mean wall time, its standard
    deviation, mean user and system CPU time (s)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "hf.json"
        names = list(cmds)
        args = ["hyperfine", "-N", "-w", "1", "-r", str(runs), "--export-json", str(out), "--style", "none"]
        for name in names:
            args += ["-n", name, shlex.join(cmds[name])]
        subprocess.run(args, check=True, env=env, stdout=subprocess.DEVNULL)
        results = json.loads(out.read_text())["results"]
    return {name: {k: float(r[k]) for k in ("median", "mean", "stddev", "user", "system")}
            for name, r in zip(names, results, strict=True)}


def _one_run(cmd: list[str], env: dict[str, str]) -> tuple[float, float, float]:
    """Wall, user and system time (s) of one run of ``cmd``."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime, after.ru_stime - before.ru_stime


def subprocess_times(cmds: dict[str, list[str]], runs: int,
                     envs: dict[str, dict[str, str]]) -> dict[str, dict[str, dict[str, float]]]:
    """Whole-process times by repeated ``subprocess`` runs, the trees of ``envs``
    alternating run by run: tree -> name -> median and mean wall time, its standard
    deviation, median user and system CPU time (s). One warm-up run each is dropped."""
    samples: dict[str, dict[str, list[tuple[float, float, float]]]] = {t: defaultdict(list) for t in envs}
    for k in range(runs + 1):
        for name, cmd in cmds.items():
            for tree, env in envs.items():
                sample = _one_run(cmd, env)
                if k:
                    samples[tree][name].append(sample)
    out: dict[str, dict[str, dict[str, float]]] = {}
    for tree, by_name in samples.items():
        out[tree] = {}
        for name, rows in by_name.items():
            walls = [r[0] for r in rows]
            out[tree][name] = {"median": statistics.median(walls), "mean": statistics.fmean(walls),
                               "stddev": statistics.stdev(walls) if len(walls) > 1 else 0.0,
                               "user": statistics.median(r[1] for r in rows),
                               "system": statistics.median(r[2] for r in rows)}
    return out


def parse_importtime(stderr: str) -> dict[str, int]:
    """Own import time (microseconds) of every module in a ``-X importtime`` log."""
    own: dict[str, int] = {}
    for line in stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        self_us, _cumulative, name = line[len("import time:"):].split("|")
        own[name.strip()] = own.get(name.strip(), 0) + int(self_us)
    return own


def by_package(own: dict[str, int]) -> dict[str, int]:
    """Own import times summed per top-level package (``langboot`` split one level down)."""
    out: dict[str, int] = defaultdict(int)
    for module, us in own.items():
        parts = module.split(".")
        key = ".".join(parts[:2]) if parts[0] == "langboot" and len(parts) > 1 else parts[0]
        out[key] += us
    return dict(out)


def import_profiles(cmds: dict[str, list[str]], runs: int,
                    envs: dict[str, dict[str, str]]) -> dict[str, dict[str, dict]]:
    """Per tree and command: the median import time (s) per package over ``runs`` runs
    (``packages``; a package a run did not load counts 0 there) and the median total."""
    per: dict[tuple[str, str], list[dict[str, int]]] = defaultdict(list)
    for _ in range(runs):
        for name, cmd in cmds.items():
            for tree, env in envs.items():
                proc = subprocess.run([cmd[0], "-X", "importtime", *cmd[1:]], env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.PIPE, text=True, check=True)
                per[tree, name].append(by_package(parse_importtime(proc.stderr)))
    out: dict[str, dict[str, dict]] = defaultdict(dict)
    for (tree, name), profiles in per.items():
        packages = set().union(*profiles)
        out[tree][name] = {
            "total": statistics.median(sum(p.values()) / 1e6 for p in profiles),
            "packages": {k: statistics.median(p.get(k, 0) / 1e6 for p in profiles) for k in packages},
        }
    return dict(out)


def _uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--demo", type=Path, help="Output folder of `langboot demo --world physics -o DIR`.")
    ap.add_argument("--runs", type=int, default=7, help="Runs per command (after one warm-up run).")
    ap.add_argument("--source-only", action="store_true",
                    help="Do not compile the trees' bytecode first (time compiling from source too).")
    ap.add_argument("--before", type=Path, help="Another source tree (its src folder), timed alternately.")
    ap.add_argument("--top", type=int, default=12, help="Packages shown per command.")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    trees = {"this": REPO / "src"} if args.before is None else {"before": args.before.resolve(), "after": REPO / "src"}
    for tree, src in trees.items():
        if not (src / "langboot" / "__init__.py").is_file():
            ap.error(f"{tree}: no langboot package in {src}")
    envs = {tree: environment(src) for tree, src in trees.items()}
    if not args.source_only:
        # An installed package has its bytecode (pip compiles it); a source tree run with
        # PYTHONDONTWRITEBYTECODE=1 would compile every module on every start instead.
        import compileall

        for src in trees.values():
            compileall.compile_dir(str(src / "langboot"), quiet=1)
    tmp = None
    if args.demo is None:
        tmp = tempfile.TemporaryDirectory()
        args.demo = make_demo(Path(tmp.name) / "demo", envs[list(envs)[-1]])
    try:
        cmds = commands(args.demo)
        uptime = _uptime()
        if len(envs) == 1 and shutil.which("hyperfine"):
            timer, times = "hyperfine", {"this": hyperfine(cmds, args.runs, envs["this"])}
        else:
            timer, times = "subprocess", subprocess_times(cmds, args.runs, envs)
        imports = import_profiles({n: cmds[n] for n in ("instruct", "act")}, args.runs, envs)
        uptime_after = _uptime()
    finally:
        if tmp is not None:
            tmp.cleanup()
    if args.json:
        print(json.dumps({"trees": {t: str(s) for t, s in trees.items()}, "uptime": [uptime, uptime_after],
                          "timer": timer, "runs": args.runs, "times": times, "imports": imports}, indent=1))
        return
    print("\n".join(f"{tree}: langboot from {src}" for tree, src in trees.items()))
    print(f"uptime before: {uptime}\nuptime after:  {uptime_after}\n")
    print(f"whole process ({timer}, {args.runs} runs after a warm-up), seconds:")
    print(f"{'command':<16} {'tree':<7} {'median':>7} {'mean':>7} {'sd':>6} {'CPU':>6}")
    for name in cmds:
        for tree in trees:
            t = times[tree][name]
            print(f"{name:<16} {tree:<7} {t['median']:7.3f} {t['mean']:7.3f} {t['stddev']:6.3f} "
                  f"{t['user'] + t['system']:6.3f}")
    for name in ("instruct", "act"):
        for tree in trees:
            prof = imports[tree][name]
            print(f"\nimports of {name}, {tree} (python -X importtime, median of {args.runs} runs): "
                  f"{prof['total']:.3f} s in all")
            for pkg, sec in sorted(prof["packages"].items(), key=lambda kv: -kv[1])[:args.top]:
                print(f"  {pkg:<28} {sec:6.3f}")


if __name__ == "__main__":
    main()
