"""The demo on the physics world: the robot learns from its own MuJoCo experience.

:func:`run_physics_demo` runs (or reads from the cache) the physics experiments, perceives
them with X-means, has each described five times by what really happened, learns the
word-affordance network with and without affordances, and scores it on the built-in
instructions whose ground truth comes from the measured physics
(:func:`~langboot.experiments.physics.physics_rules`). It returns the same
:class:`~langboot.experiments.demo.DemoResult` as the symbolic demo, so everything that shows
or writes a demo (tables, the authors' layout, the report) works on it unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from langboot.data import Corpus, Dataset
from langboot.data.conditions import LABELED, Topology
from langboot.experiments._timing import Laps
from langboot.experiments.demo import DemoResult, describe_and_learn
from langboot.experiments.physics import (
    PhysicsExperiments,
    PhysicsSettings,
    describing_records,
    perceive_physics,
    physics_rules,
    simulate_physics,
)
from langboot.world.rules import WorldObject
from langboot.world.simulator import Simulation

Step = Callable[[str], None]


def as_simulation(run: PhysicsExperiments) -> Simulation:
    """A physics run seen as a :class:`~langboot.world.Simulation` (true records, events,
    objects, descriptors), for code written for the symbolic world."""
    return Simulation(
        ids=run.ids, records=run.truth, events=run.events,
        objects=tuple(WorldObject(r["Color"], r["Shape"], r["Size"]) for r in run.truth),
        descriptors=run.descriptors, rules=physics_rules(),
    )


def run_physics_demo(
    settings: PhysicsSettings | None = None,
    *,
    n_descriptions: int = 5,
    speech: Callable[[Dataset, Corpus], Dataset] | None = None,
    cache_dir: str | Path | None = None,
    n_jobs: int = 1,
    progress: Step | None = None,
    simulation_progress: Callable[[int, int], None] | None = None,
    closed_loop: bool = False,
):
    """Run the physics demo (see the module docstring).

    Returns
    -------
    result : DemoResult
        As the symbolic demo's (perception always on: the robot only has its senses).
    run : PhysicsExperiments
        The physics experiments themselves (events, physical measures).
    loop : ClosedLoopReport or None
        With ``closed_loop``: every built-in effect instruction carried out on
        :data:`~langboot.experiments.act.STUDY_TABLE` with the learned model
        (:func:`~langboot.experiments.act.closed_loop_study`).
    """
    settings = PhysicsSettings() if settings is None else settings
    if isinstance(n_descriptions, bool) or not isinstance(n_descriptions, int) or n_descriptions < 1:
        raise ValueError(f"the parameter n_descriptions of run_physics_demo must be a positive integer; "
                         f"got {n_descriptions!r} instead")
    step = progress or (lambda _: None)
    laps = Laps()
    lap, timings = laps.lap, laps.timings

    language_rng, perception_rng = np.random.default_rng(settings.seed).spawn(2)
    step("simulating physics experiments")
    run = simulate_physics(settings, cache_dir=cache_dir, n_jobs=n_jobs, progress=simulation_progress)
    lap("simulate")
    step("clustering descriptors (X-means)")
    perceived = perceive_physics(run, random_state=perception_rng)
    report = perceived.report(run.truth)
    lap("perceive")
    rules = physics_rules()
    learned = describe_and_learn(run.ids, tuple(describing_records(run)), tuple(perceived.records),
                                 n_descriptions=n_descriptions, seed=language_rng, rules=rules, speech=speech,
                                 step=step, lap=lap)
    result = DemoResult(as_simulation(run), learned.descriptions, learned.datasets, learned.instructions,
                        learned.conditions, report, learned.examples, learned.corpus, timings)
    loop = None
    if closed_loop:
        from langboot.experiments.act import EffectPerceiver, closed_loop_study
        from langboot.experiments.physics import _world

        step("closing the loop: carrying out instructions")
        assert run.descriptors is not None
        world = _world(settings.scene, True, settings.noise)
        loop = closed_loop_study(learned.conditions.model(LABELED, Topology.WITH_AFFORDANCES), world=world,
                                 perceiver=EffectPerceiver(run.descriptors, perceived.records), rules=rules,
                                 seed=settings.seed)
        lap("closed loop")
    return result, run, loop
