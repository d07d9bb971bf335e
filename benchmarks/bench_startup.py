"""Start-up of the CLI: whole-process times of ``langboot instruct`` and ``langboot act``,
and where their imports go.

    python benchmarks/bench_startup.py [--demo DIR] [--runs 7] [--src DIR] [--json]

``--demo`` is the output folder of ``langboot demo --world physics -o DIR`` (its
``model.json`` and ``data/``); without it the script makes one in a temporary folder
first (simulated experiments come from the physics cache when they are there).

Measured, each command run as its own process (``python -m langboot ...``):

* ``instruct``: a typed instruction on two objects with the physics demo's model;
* ``act``: the same instruction carried out in MuJoCo with the demo's experience
  (``--experience``: the robot also perceives the effect), no video;
* ``python -c pass`` and ``import numpy``: the floor any Python command sits on.

The whole-process times come from hyperfine when it is installed (``apt-get install
hyperfine``; wall-clock mean, median, and user + system CPU time), else from repeated
``subprocess`` runs (median). Then every command runs ``--runs`` more times under
``python -X importtime``; the table gives the median import time per top-level package
(the sum of its modules' own times, so nested packages are not counted twice) and the
median of the whole import.

``--src`` times another source tree's langboot (e.g. an earlier commit, ``git archive
COMMIT src | tar -x -C /tmp/before``, then ``--src /tmp/before/src``) with the same
inputs, for a before/after under the same load.

The machine is shared: the output starts with ``uptime``, and CPU time (user + system)
is printed beside wall time because other sessions' load inflates the latter. Nothing
here asserts a time; ``tests/cli/test_startup.py`` checks which modules get imported.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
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
        "act": [*lb, "act", "--model", str(demo / "model.json"), "--experience", str(demo / "data"),
                *[a.replace("circle", "ball") for a in objects], INSTRUCTION],
    }


def make_demo(where: Path, env: dict[str, str]) -> Path:
    """Run the physics demo into ``where`` (its model and experience are the inputs)."""
    subprocess.run([sys.executable, "-m", "langboot", "demo", "--world", "physics", "-o", str(where), "--json"],
                   check=True, env=env, stdout=subprocess.DEVNULL)
    return where


def hyperfine(cmds: dict[str, list[str]], runs: int, env: dict[str, str]) -> dict[str, dict[str, float]]:
    """Whole-process times with hyperfine: name -> mean, median, stddev, user, system (s)."""
    import shlex

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "hf.json"
        names = list(cmds)
        args = ["hyperfine", "-N", "-w", "1", "-r", str(runs), "--export-json", str(out), "--style", "none"]
        for name in names:
            args += ["-n", name, shlex.join(cmds[name])]
        subprocess.run(args, check=True, env=env, stdout=subprocess.DEVNULL)
        results = json.loads(out.read_text())["results"]
    return {name: {k: float(r[k]) for k in ("mean", "median", "stddev", "user", "system")}
            for name, r in zip(names, results, strict=True)}


def subprocess_times(cmds: dict[str, list[str]], runs: int, env: dict[str, str]) -> dict[str, dict[str, float]]:
    """Whole-process times by repeated ``subprocess`` runs: name -> median wall, user and system (s)."""
    import resource
    import time

    out = {}
    for name, cmd in cmds.items():
        walls, users, systems = [], [], []
        for k in range(runs + 1):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - t0
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            if k:  # the first run warms the file cache
                walls.append(wall)
                users.append(after.ru_utime - before.ru_utime)
                systems.append(after.ru_stime - before.ru_stime)
        out[name] = {"mean": statistics.fmean(walls), "median": statistics.median(walls),
                     "stddev": statistics.stdev(walls) if len(walls) > 1 else 0.0,
                     "user": statistics.median(users), "system": statistics.median(systems)}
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


def import_profile(cmd: list[str], runs: int, env: dict[str, str]) -> tuple[dict[str, float], float]:
    """Median import time (s) per package over ``runs`` runs, and the median total."""
    per: dict[str, list[float]] = defaultdict(list)
    totals = []
    for _ in range(runs):
        proc = subprocess.run([cmd[0], "-X", "importtime", *cmd[1:]], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True, check=True)
        packages = by_package(parse_importtime(proc.stderr))
        totals.append(sum(packages.values()) / 1e6)
        for name, us in packages.items():
            per[name].append(us / 1e6)
    # a package missing from some runs counts 0 there (it is never missing: same command)
    return {name: statistics.median(v + [0.0] * (runs - len(v))) for name, v in per.items()}, \
        statistics.median(totals)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--demo", type=Path, help="Output folder of `langboot demo --world physics -o DIR`.")
    ap.add_argument("--runs", type=int, default=7, help="Runs per command (after one warm-up run).")
    ap.add_argument("--top", type=int, default=12, help="Packages shown per command.")
    ap.add_argument("--src", type=Path, default=REPO / "src", help="The source tree whose langboot is timed.")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    src = args.src.resolve()
    if not (src / "langboot" / "__init__.py").is_file():
        ap.error(f"--src {args.src}: no langboot package there")
    env = environment(src)
    tmp = None
    if args.demo is None:
        tmp = tempfile.TemporaryDirectory()
        args.demo = make_demo(Path(tmp.name) / "demo", env)
    try:
        cmds = commands(args.demo)
        uptime = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
        timer = "hyperfine" if shutil.which("hyperfine") else "subprocess"
        times = (hyperfine if timer == "hyperfine" else subprocess_times)(cmds, args.runs, env)
        imports = {name: import_profile(cmds[name], args.runs, env) for name in ("instruct", "act")}
        uptime_after = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    finally:
        if tmp is not None:
            tmp.cleanup()
    if args.json:
        print(json.dumps({"src": str(src), "uptime": [uptime, uptime_after], "timer": timer, "times": times,
                          "imports": {n: {"total": t, "packages": p} for n, (p, t) in imports.items()}}, indent=1))
        return
    print(f"langboot from {src}\nuptime before: {uptime}\nuptime after:  {uptime_after}\n")
    print(f"whole process ({timer}, {args.runs} runs after a warm-up), seconds:")
    print(f"{'command':<16} {'median':>7} {'mean':>7} {'sd':>6} {'user+sys':>9}")
    for name, t in times.items():
        print(f"{name:<16} {t['median']:7.3f} {t['mean']:7.3f} {t['stddev']:6.3f} {t['user'] + t['system']:9.3f}")
    for name, (packages, total) in imports.items():
        print(f"\nimports of {name} (python -X importtime, median of {args.runs} runs): {total:.3f} s in all")
        for pkg, sec in sorted(packages.items(), key=lambda kv: -kv[1])[:args.top]:
            print(f"  {pkg:<28} {sec:6.3f}")


if __name__ == "__main__":
    main()
