"""Learning curves on physics experience: does more data close the gap? (the paper's question)

:func:`learning_curve` takes a run of physics experiments and, for growing numbers of
experiments (up to ten times the paper's 254), perceives them with X-means, describes
each experiment ``n_descriptions`` times, learns the network with and without
affordances and scores both on the built-in instructions (ground truth: measured
physics). Smaller sizes are drawn ``repetitions`` times at random (without replacement),
so each point is a mean over different experiences. ``speech`` (optional) turns the
labeled descriptions into recognized ones, for the spoken curve.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from langboot.data import Corpus, Dataset, Schema
from langboot.data.conditions import LABELED, RECOGNIZED
from langboot.experiments.conditions import run_conditions
from langboot.experiments.demo import LABELED_NAME
from langboot.experiments.physics import PhysicsExperiments, describing_records, perceive_physics, physics_rules
from langboot.language.describer import describe_experiments
from langboot.world.instructions import make_instructions
from langboot.world.simulator import records_experiments


def subset(run: PhysicsExperiments, index: Sequence[int] | np.ndarray) -> PhysicsExperiments:
    """The experiments of ``run`` at ``index`` (renumbered 1..n)."""
    from langboot.data.descriptors import PERCEIVED_NODES, Descriptors

    idx = np.asarray(index, dtype=int)
    desc = None if run.descriptors is None else Descriptors({n: run.descriptors[n][idx] for n in PERCEIVED_NODES})
    return PhysicsExperiments(
        settings=run.settings, ids=tuple(str(i + 1) for i in range(len(idx))),
        truth=tuple(run.truth[i] for i in idx), events=tuple(run.events[i] for i in idx),
        concepts=tuple(run.concepts[i] for i in idx), measures={k: v[idx] for k, v in run.measures.items()},
        descriptors=desc, params=tuple(run.params[i] for i in idx),
    )


def learning_curve(
    run: PhysicsExperiments,
    sizes: Sequence[int],
    *,
    n_descriptions: int = 5,
    repetitions: int = 3,
    seed: int = 0,
    speech: Callable[[Dataset, Corpus], Dataset] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict]:
    """Soft and hard accuracy with and without affordances per training size.

    Returns
    -------
    list of dict
        One row per (size, repetition, descriptions, topology): ``{"experiments", "examples",
        "repetition", "descriptions", "topology", "soft", "hard"}``.
    """
    if any(s < 2 or s > len(run) for s in sizes):
        raise ValueError(f"the parameter sizes of learning_curve must be within 2..{len(run)}; got {list(sizes)}")
    rng = np.random.default_rng(seed)
    rules = physics_rules()
    instructions = make_instructions(rules=rules)
    schema = Schema.paper()
    rows: list[dict] = []
    plan = [(s, r) for s in sizes for r in range(1 if s == len(run) else repetitions)]
    for done, (size, rep) in enumerate(plan, start=1):
        idx = np.arange(len(run)) if size == len(run) else np.sort(rng.choice(len(run), size, replace=False))
        part = subset(run, idx)
        p_rng, l_rng = rng.spawn(2)
        perceived = perceive_physics(part, random_state=p_rng)
        desc = describe_experiments(describing_records(part), n_descriptions, seed=l_rng)
        datasets = {LABELED: desc.dataset(schema, perceived.records)}
        if speech is not None:
            exps = records_experiments(part.ids, perceived.records, schema)
            corpus = Corpus(Path("."), schema, {LABELED_NAME: datasets[LABELED]}, exps, instructions)
            datasets[RECOGNIZED] = speech(datasets[LABELED], corpus)
        cond = run_conditions(datasets, instructions)
        for sc in cond.scores:
            rows.append({"experiments": size, "examples": size * n_descriptions, "repetition": rep,
                         "descriptions": sc.descriptions, "topology": str(sc.topology.value),
                         "soft": sc.soft, "hard": sc.hard})
        if progress:
            progress(done, len(plan))
    return rows
