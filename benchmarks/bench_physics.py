"""Throughput of the physics world: experiments per second, with and without the camera.

    python benchmarks/bench_physics.py [--experiments 40] [--jobs 2] [--json]

Each experiment is what ``langboot demo --world physics`` simulates: one object put on
the table, one action (grasp, tap or touch) executed by its controller, the senses
recorded and (with the camera) the vision descriptors computed. Measured, in this run:

* ``no camera``: physics, controllers and the simulator's truth only;
* ``camera``: plus the still picture, segmentation, tracking frames and vision;
* ``camera, N jobs``: the same through ``simulate_physics(n_jobs=N)`` (worker start-up
  included, no cache);
* reference: bare ``mujoco.mj_step`` on the same model for the same number of steps
  (no controller, no Python per step), the floor any controller in Python sits on.
  Ratio = our no-camera time / the bare stepping time.

The machine is shared: the output starts with ``uptime``; read the numbers as
indications. Nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--experiments", type=int, default=40)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    import mujoco
    import numpy as np

    from langboot.experiments.physics import PhysicsSettings, _plan, _run_chunk, simulate_physics

    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    out: dict = {"uptime": load, "experiments": args.experiments}
    for camera in (False, True):
        s = PhysicsSettings(n_experiments=args.experiments, seed=0, camera=camera)
        jobs = _plan(s)
        _run_chunk(s, jobs[:1])  # warm: scene compiled, GL context made
        t = time.perf_counter()
        _run_chunk(s, jobs)
        dt = time.perf_counter() - t
        out["camera" if camera else "no camera"] = {"seconds": dt, "experiments_per_s": args.experiments / dt}
    from langboot.experiments.physics import _world

    world = _world(None, False, 1.0)
    rng = np.random.default_rng(0)
    from langboot.world.physics.objects import ALL_OBJECTS
    from langboot.world.physics.world import Placement

    steps = 0
    for i in range(6):
        ep = world.run(("grasp", "tap", "touch")[i % 3], [Placement(ALL_OBJECTS[i])], rng=rng)
        steps += ep.steps
    m, d = world.model, mujoco.MjData(world.model)
    world.reset([Placement(ALL_OBJECTS[0])], rng)  # one object on the table, as in an experiment
    d.qpos[:] = world.data.qpos
    d.ctrl[:] = world.data.ctrl  # the hand holds its home pose, the fingers open
    n = int(steps / 6 * args.experiments)
    t = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    bare = time.perf_counter() - t
    out["bare mj_step (reference)"] = {"seconds": bare, "steps": n}
    out["ratio no camera / bare stepping"] = out["no camera"]["seconds"] / bare
    s = PhysicsSettings(n_experiments=args.experiments, seed=1, camera=True)
    t = time.perf_counter()
    simulate_physics(s, n_jobs=args.jobs)
    dt = time.perf_counter() - t
    out[f"camera, {args.jobs} jobs"] = {"seconds": dt, "experiments_per_s": args.experiments / dt}
    if args.json:
        print(json.dumps(out))
        return
    print(load)
    for k, v in out.items():
        if isinstance(v, dict) and "experiments_per_s" in v:
            print(f"{k:28s} {v['experiments_per_s']:7.2f} experiments/s  ({v['seconds']:.1f} s)")
    print(f"bare mj_step reference      {n} steps in {bare:.2f} s; ours without camera: "
          f"{out['ratio no camera / bare stepping']:.1f}x the bare stepping")


if __name__ == "__main__":
    main()
