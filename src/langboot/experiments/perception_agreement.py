"""Does the robot see what it did? Its perceived effects against the physics' truth.

:func:`perception_agreement` perceives every episode of a run of physics experiments that
the robot did not learn from, the way :func:`~langboot.experiments.act.act` perceives an
executed action, and counts per (action, true event) how often the effect concept it saw
is the one that really happened (:attr:`~langboot.world.physics.outcome.Outcome.concept`).
Two perceptions are compared, both learned from the same training run only:

``before``
    The paper's descriptors (one speed per effect node, the seconds of contact), each
    new episode taking the symbols of its nearest training experience, and the effect
    named by the describer's hand-written rule
    (:func:`~langboot.data.lexicon.effect_concept`).
``symbols``
    The embodied descriptors (:data:`~langboot.data.descriptors.EMBODIED_COLUMNS`), the
    symbols of the fitted X-means clusters, the effect named by the learned network.
``after``
    The embodied descriptors named as the experiences they resemble most were described
    (:class:`~langboot.tasks.perceive.WordGrounding`: the effect words as classifiers of
    the robot's percepts).
``benchmarks/perception_agreement.py`` prints the table over fresh runs.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from langboot.experiments.act import EffectPerceiver
from langboot.experiments.physics import PhysicsExperiments, perceive_physics
from langboot.experiments.physics_demo import PhysicsLearning
from langboot.world.physics.objects import PhysicalObject

#: The perceptions compared, in order (module docstring).
METHODS: tuple[str, ...] = ("before", "symbols", "after")


@dataclass(frozen=True)
class AgreementRow:
    """One (action, true event): how many episodes, and in how many each perception agreed."""

    action: str
    event: str
    n: int
    agree: Mapping[str, int]

    def share(self, method: str) -> float:
        """The share of this row's episodes where ``method`` saw what happened."""
        return self.agree[method] / self.n if self.n else float("nan")


@dataclass(frozen=True)
class AgreementTable:
    """Perception agreement per (action, true event), rows in action then event order."""

    __json_properties__ = ("n", ("share", "shares"))

    rows: tuple[AgreementRow, ...]
    methods: tuple[str, ...] = field(default=METHODS, metadata={"json": False})

    @property
    def shares(self) -> dict[str, float]:
        """:meth:`share` of each method."""
        return {m: self.share(m) for m in self.methods}

    @property
    def n(self) -> int:
        """Episodes in all."""
        return sum(r.n for r in self.rows)

    def share(self, method: str) -> float:
        """The share of all episodes where ``method`` saw what happened."""
        return sum(r.agree[method] for r in self.rows) / self.n if self.n else float("nan")



def perceived_concepts(run: PhysicsExperiments, perceiver: EffectPerceiver, model, *,
                       layout: str = "embodied") -> tuple[str | None, ...]:
    """The effect concept the robot perceives in each episode of ``run``.

    Parameters
    ----------
    run : PhysicsExperiments
        With the camera's descriptors (in the embodied layout).
    perceiver : EffectPerceiver
    model : WordAffordanceModel or None
        Names the effect (None: the perceiver's rule).
    layout : str
        The descriptor layout the perceiver was built on (``"paper"``: the first columns
        of each node's embodied descriptors).
    """
    if run.descriptors is None:
        from langboot.world.physics.errors import RenderingUnavailableError

        raise RenderingUnavailableError("perceiving needs the camera's descriptors; this run had camera=False")
    desc = run.descriptors.in_layout(layout)
    out = []
    for i, r in enumerate(run.truth):
        obj = PhysicalObject(r["Color"], r["Shape"], r["Size"])
        row = {n: desc[n][i] for n in desc.features}
        out.append(perceiver.perceive(model, r["Action"], obj, row)[0])
    return tuple(out)


def agreement_table(run: PhysicsExperiments, perceived: Mapping[str, Sequence[str | None]]) -> AgreementTable:
    """Count, per (action, true event), the episodes whose perceived concept (per method)
    is the true one."""
    for m, p in perceived.items():
        if len(p) != len(run):
            raise ValueError(f"method {m!r} perceived {len(p)} episodes of a run of {len(run)}")
    keys = sorted({(a, e) for a, e in zip(run.actions, run.events, strict=True)})
    rows = []
    for a, e in keys:
        idx = [i for i in range(len(run)) if run.actions[i] == a and run.events[i] == e]
        rows.append(AgreementRow(a, e, len(idx), {m: sum(p[i] == run.concepts[i] for i in idx)
                                                    for m, p in perceived.items()}))
    return AgreementTable(tuple(rows), tuple(perceived))


def before_perceiver(training: PhysicsLearning) -> EffectPerceiver:
    """The perception before the embodied percepts, learned from ``training``'s run: its
    paper-layout descriptors clustered as the demo clustered them (same random stream),
    the nearest experience's symbols, the hand-written rule."""
    run = training.run
    assert run.descriptors is not None
    paper = dataclasses.replace(run, descriptors=run.descriptors.in_layout("paper"))
    perceived = perceive_physics(paper, random_state=np.random.default_rng(run.settings.seed).spawn(2)[1])
    assert paper.descriptors is not None
    return EffectPerceiver(paper.descriptors, perceived.records, naming="rule")


def perception_agreement(training: PhysicsLearning, test: PhysicsExperiments) -> AgreementTable:
    """Perception agreement on ``test`` (episodes not learned from) of the perceptions
    before and after (module docstring), both learned from ``training`` only."""
    return agreement_table(test, {
        "before": perceived_concepts(test, before_perceiver(training), None, layout="paper"),
        "symbols": perceived_concepts(test, training.perceiver(naming="model"), training.model),
        "after": perceived_concepts(test, training.perceiver(), training.model),
    })
