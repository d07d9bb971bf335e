"""The demo on the physics world: the robot learns from its own MuJoCo experience.

:func:`run_physics_demo` runs (or reads from the cache) the physics experiments, perceives
them with X-means, has each described five times by what really happened, learns the
word-affordance network with and without affordances, and scores it on the built-in
instructions whose ground truth comes from the measured physics
(:func:`~langboot.experiments.physics.physics_rules`). It returns the same
:class:`~langboot.world.demo.DemoResult` as the symbolic demo, so everything that shows
or writes a demo (tables, the authors' layout, the report) works on it unchanged.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from langboot.data import Corpus, Dataset, Schema
from langboot.experiments.physics import (
    PhysicsExperiments,
    PhysicsSettings,
    describing_records,
    perceive_physics,
    physics_rules,
    simulate_physics,
)
from langboot.language.describer import describe_experiments
from langboot.world.demo import LABELED_NAME, RECOGNIZED_NAME, DemoResult, follow_examples
from langboot.world.instructions import make_instructions
from langboot.world.rules import WorldObject
from langboot.world.simulator import Simulation, records_experiments

Step = Callable[[str], None]


def as_simulation(run: PhysicsExperiments) -> Simulation:
    """A physics run seen as a :class:`~langboot.world.Simulation` (true records, events,
    objects, descriptors), for code written for the symbolic world."""
    return Simulation(
        ids=run.ids, records=run.truth, events=run.events,
        objects=tuple(WorldObject(r["Color"], r["Shape"], r["Size"]) for r in run.truth),
        descriptors=run.descriptors, rules=physics_rules(),
    )


def learn_and_score(datasets: dict[str, Dataset], instructions) -> tuple[dict, dict, dict]:
    """Learn with and without affordances on each dataset; score on ``instructions``."""
    from langboot.bn import WordAffordanceModel
    from langboot.evaluation import evaluate

    table: dict = {}
    models, evaluations = {}, {}
    for name, ds in datasets.items():
        table[name] = {}
        for cond, with_aff in (("with_affordances", True), ("without_affordances", False)):
            model = WordAffordanceModel(with_affordances=with_aff).fit(ds)
            models[(name, cond)] = model
            evaluations[(name, cond)] = evaluate(model, instructions)
            table[name][cond] = evaluations[(name, cond)].to_dict()
    return table, models, evaluations


def run_physics_demo(
    settings: PhysicsSettings | None = None,
    *,
    n_descriptions: int = 5,
    speech: Callable[[Dataset, Corpus], Dataset] | None = None,
    cache_dir: str | Path | None = None,
    n_jobs: int = 1,
    progress: Step | None = None,
    simulation_progress: Callable[[int, int], None] | None = None,
) -> tuple[DemoResult, PhysicsExperiments]:
    """Run the physics demo (see the module docstring).

    Returns
    -------
    result : DemoResult
        As the symbolic demo's (perception always on: the robot only has its senses).
    run : PhysicsExperiments
        The physics experiments themselves (events, physical measures).
    """
    settings = PhysicsSettings() if settings is None else settings
    if isinstance(n_descriptions, bool) or not isinstance(n_descriptions, int) or n_descriptions < 1:
        raise ValueError(f"the parameter n_descriptions of run_physics_demo must be a positive integer; "
                         f"got {n_descriptions!r} instead")
    step = progress or (lambda _: None)
    timings: dict[str, float] = {}
    t = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal t
        now = time.perf_counter()
        timings[name] = now - t
        t = now

    language_rng, perception_rng = np.random.default_rng(settings.seed).spawn(2)
    step("simulating physics experiments")
    run = simulate_physics(settings, cache_dir=cache_dir, n_jobs=n_jobs, progress=simulation_progress)
    lap("simulate")
    step("clustering descriptors (X-means)")
    perceived = perceive_physics(run, random_state=perception_rng)
    report = perceived.report(run.truth)
    lap("perceive")
    step("describing experiments")
    desc = describe_experiments(describing_records(run), n_descriptions, seed=language_rng)
    schema = Schema.paper()
    datasets: dict[str, Dataset] = {"labeled": desc.dataset(schema, perceived.records)}
    rules = physics_rules()
    instructions = make_instructions(rules=rules)
    experiments = records_experiments(run.ids, perceived.records, schema)
    corpus = Corpus(Path("."), schema, {LABELED_NAME: datasets["labeled"]}, experiments, instructions)
    lap("describe")
    if speech is not None:
        step("speaking and recognizing descriptions")
        datasets["recognized"] = speech(datasets["labeled"], corpus)
        corpus = Corpus(Path("."), schema, {LABELED_NAME: datasets["labeled"],
                                            RECOGNIZED_NAME: datasets["recognized"]}, experiments, instructions)
        lap("speech")
    step("learning and evaluating")
    table, models, evaluations = learn_and_score(datasets, instructions)
    lap("learn")
    step("following instructions")
    examples = follow_examples(models[("labeled", "with_affordances")])
    lap("follow")
    result = DemoResult(as_simulation(run), desc, datasets, instructions, {"table6": table}, models, report,
                        examples, corpus, timings, evaluations)
    return result, run
