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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from langboot.data import Corpus, Dataset
from langboot.data.conditions import LABELED, Topology
from langboot.experiments._timing import Laps
from langboot.experiments.act import EffectPerceiver
from langboot.experiments.demo import DemoResult, Learned, describe_and_learn
from langboot.experiments.physics import (
    PhysicsExperiments,
    PhysicsSettings,
    describing_records,
    perceive_physics,
    physics_rules,
    simulate_physics,
)
from langboot.perception.symbols import ClusterReport, Perception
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


@dataclass(frozen=True, eq=False)
class PhysicsLearning:
    """What the robot learned from a run of physics experiments.

    Attributes
    ----------
    run : PhysicsExperiments
    perception : Perception
        The X-means clusters of its descriptors (fitted: new episodes are perceived with them).
    report : ClusterReport
        The clusters against the physics' truth.
    learned : Learned
        Descriptions, training sets and the learned networks.
    """

    run: PhysicsExperiments
    perception: Perception
    report: ClusterReport
    learned: Learned

    @property
    def model(self):
        """The network learned with affordances from the labeled descriptions."""
        return self.learned.conditions.model(LABELED, Topology.WITH_AFFORDANCES)

    def perceiver(self, naming: str = "words") -> EffectPerceiver:
        """The robot's effect perception for new episodes: its clusters give the effect
        symbols, and ``naming`` says how it names the effect: ``"words"`` from its
        descriptors as its experiences were described (:class:`~langboot.tasks.perceive.WordGrounding`),
        ``"model"`` from the symbols by the learned network."""
        from langboot.experiments.act import experience_concepts, word_grounding

        assert self.run.descriptors is not None
        d = self.learned.descriptions
        concepts = experience_concepts([frozenset(s.tokens) for s in d.sentences], d.experiment.tolist(), len(self.run))
        grounding = word_grounding(self.run.descriptors, self.run.actions, concepts,
                                   [r["Shape"] for r in self.run.truth])
        return EffectPerceiver(self.run.descriptors, self.perception.records, self.perception, naming=naming,
                               grounding=grounding)


def physics_learning(
    settings: PhysicsSettings | None = None,
    *,
    n_descriptions: int = 5,
    speech: Callable[[Dataset, Corpus], Dataset] | None = None,
    cache_dir: str | Path | None = None,
    n_jobs: int = 1,
    progress: Step | None = None,
    simulation_progress: Callable[[int, int], None] | None = None,
    lap: Callable[[str], None] = lambda _: None,
) -> PhysicsLearning:
    """Simulate (or read from the cache), perceive, describe and learn: the first half of
    :func:`run_physics_demo`, with the same seeds."""
    settings = PhysicsSettings() if settings is None else settings
    if isinstance(n_descriptions, bool) or not isinstance(n_descriptions, int) or n_descriptions < 1:
        raise ValueError(f"the parameter n_descriptions of run_physics_demo must be a positive integer; "
                         f"got {n_descriptions!r} instead")
    step = progress or (lambda _: None)
    language_rng, perception_rng = np.random.default_rng(settings.seed).spawn(2)
    step("simulating physics experiments")
    run = simulate_physics(settings, cache_dir=cache_dir, n_jobs=n_jobs, progress=simulation_progress)
    lap("simulate")
    step("clustering descriptors (X-means)")
    perceived = perceive_physics(run, random_state=perception_rng)
    report = perceived.report(run.truth)
    lap("perceive")
    learned = describe_and_learn(run.ids, tuple(describing_records(run)), tuple(perceived.records),
                                 n_descriptions=n_descriptions, seed=language_rng, rules=physics_rules(),
                                 speech=speech, step=step, lap=lap)
    return PhysicsLearning(run, perceived, report, learned)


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
    step = progress or (lambda _: None)
    laps = Laps()
    lap, timings = laps.lap, laps.timings
    pl = physics_learning(settings, n_descriptions=n_descriptions, speech=speech, cache_dir=cache_dir,
                          n_jobs=n_jobs, progress=progress, simulation_progress=simulation_progress, lap=lap)
    run, learned = pl.run, pl.learned
    result = DemoResult(as_simulation(run), learned.descriptions, learned.datasets, learned.instructions,
                        learned.conditions, pl.report, learned.examples, learned.corpus, timings)
    loop = None
    if closed_loop:
        from langboot.experiments.act import closed_loop_study
        from langboot.experiments.physics import _world

        step("closing the loop: carrying out instructions")
        world = _world(settings.scene, True, settings.noise)
        loop = closed_loop_study(pl.model, world=world, perceiver=pl.perceiver(), rules=physics_rules(),
                                 seed=settings.seed)
        lap("closed loop")
    return result, run, loop
