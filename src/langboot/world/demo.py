"""The whole method on data the project makes itself (what ``langboot demo`` runs).

:func:`run_demo` simulates experiments, describes each several times, optionally
perceives them through X-means instead of reading the true categories and routes the
descriptions through the speech pipeline, learns the word-affordance model with and
without affordances, scores both on the built-in instructions and follows a few
instructions on a table of objects. It returns everything in a :class:`DemoResult`
and prints nothing (the CLI does).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from langboot.data import Corpus, Dataset, Instructions, Schema, write_corpus
from langboot.language.describer import Descriptions, describe_experiments
from langboot.world.instructions import make_instructions
from langboot.world.rules import WorldObject, WorldRules
from langboot.world.simulator import Simulation, records_experiments, simulate

#: Objects on the table of the instruction-following examples.
DEMO_TABLE: tuple[WorldObject, ...] = (
    WorldObject("yellow", "circle", "small"),
    WorldObject("green2", "box", "small"),
    WorldObject("blue", "circle", "medium"),
    WorldObject("green1", "box", "medium"),
    WorldObject("yellow", "box", "big"),
)
#: Instructions of the instruction-following examples.
DEMO_INSTRUCTIONS: tuple[str, ...] = (
    "rises the ball", "rolling", "sliding the green", "taps the small green box", "moves the big",
    "rolls the big box",
)
LABELED_NAME = "sim_lab"
RECOGNIZED_NAME = "sim_asr"

if TYPE_CHECKING:
    from langboot.bn import WordAffordanceModel
    from langboot.evaluation import Evaluation
    from langboot.perception import ClusterReport

Progress = Callable[[str], None]


@dataclass(frozen=True, eq=False)
class FollowExample:
    """The robot's choice for one instruction on :data:`DEMO_TABLE`."""

    instruction: str
    action: str | None
    object: str | None
    probability: float
    impossible: bool
    ranking: tuple[tuple[str, str, float], ...]


@dataclass(frozen=True, eq=False)
class DemoResult:
    """Everything the demo computed.

    Attributes
    ----------
    simulation : Simulation
    descriptions : Descriptions
    datasets : dict of name -> Dataset
        ``"labeled"`` (and ``"recognized"`` with speech): the bag-of-words training sets.
    instructions : Instructions
    table : dict
        ``{"table6": {data: {condition: {"soft": s, "hard": h}}}}``, the layout of
        :func:`langboot.evaluation.reproduce`.
    models : dict of (data, condition) -> WordAffordanceModel
    cluster_report : ClusterReport or None
        With perception: how the X-means clusters match the true categories.
    examples : tuple of FollowExample
    corpus : Corpus
        The simulated data in the authors' layout.
    """

    simulation: Simulation
    descriptions: Descriptions
    datasets: Mapping[str, Dataset]
    instructions: Instructions
    table: dict
    models: Mapping[tuple[str, str], WordAffordanceModel]
    cluster_report: ClusterReport | None
    examples: tuple[FollowExample, ...]
    corpus: Corpus
    timings: dict[str, float] = field(default_factory=dict)
    evaluations: Mapping[tuple[str, str], Evaluation] = field(default_factory=dict)

    def accuracy_by_kind(self, data: str = "labeled") -> dict[str, dict[str, dict[str, float]]]:
        """Mean soft and hard accuracy per instruction kind (complete, effect, ...)."""
        from langboot.world.instructions import kinds

        kind_of = kinds()
        labels = [kind_of.get(t, "other") for t in self.instructions.texts]
        out: dict[str, dict[str, dict[str, float]]] = {}
        for kind in dict.fromkeys(labels):
            rows = np.array([k == kind for k in labels])
            out[kind] = {
                cond: {"n": int(rows.sum()), "soft": float(ev.soft_scores[rows].mean()),
                       "hard": float(ev.hard_scores[rows].mean())}
                for (name, cond), ev in self.evaluations.items() if name == data
            }
        return out


def _positive_int(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"the parameter {name} of run_demo must be a positive integer; got {value!r} instead")
    return int(value)


def run_demo(
    *,
    seed: int = 0,
    n_experiments: int = 254,
    n_descriptions: int = 5,
    perception: bool = False,
    speech: Callable[[Dataset, Corpus], Dataset] | None = None,
    rules: WorldRules | None = None,
    progress: Progress | None = None,
) -> DemoResult:
    """Run the demo (see the module docstring).

    Parameters
    ----------
    seed : int
        Seeds everything (simulation, descriptions, clustering).
    n_experiments, n_descriptions : int
        Experiments simulated and descriptions per experiment (the paper: 254 and 5).
    perception : bool
        Train on the symbols X-means discovers from the continuous descriptors
        instead of the simulator's true categories.
    speech : callable(labeled, corpus) -> recognized Dataset, optional
        The speech pipeline; its output becomes the "recognized" training set.
    rules : WorldRules, optional
    progress : callable(step), optional
        Called with the name of each step as it starts.
    """
    import time

    from langboot.bn import WordAffordanceModel
    from langboot.evaluation import evaluate

    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"the parameter seed of run_demo must be a non-negative integer; got {seed!r} instead")
    n_experiments = _positive_int("n_experiments", n_experiments)
    n_descriptions = _positive_int("n_descriptions", n_descriptions)
    step = progress or (lambda _: None)
    timings: dict[str, float] = {}
    t = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal t
        now = time.perf_counter()
        timings[name] = now - t
        t = now

    world_rng, language_rng, perception_rng = np.random.default_rng(seed).spawn(3)
    step("simulating experiments")
    sim = simulate(n_experiments, rules=rules, seed=world_rng, descriptors=perception)
    lap("simulate")
    records = sim.records
    report = None
    if perception:
        from langboot.perception import perceive

        step("clustering descriptors (X-means)")
        assert sim.descriptors is not None
        perceived = perceive(sim.descriptors, [r["Action"] for r in sim.records], random_state=perception_rng)
        report = perceived.report(sim.records)
        records = perceived.records
        lap("perceive")
    step("describing experiments")
    # People describe what really happened; the robot pairs the words with what it perceived.
    desc = describe_experiments(sim.records, n_descriptions, seed=language_rng)
    schema = Schema.paper()
    datasets: dict[str, Dataset] = {"labeled": desc.dataset(schema, records)}
    instructions = make_instructions(rules=rules)
    experiments = records_experiments(sim.ids, records, schema)
    corpus = Corpus(Path("."), schema, {LABELED_NAME: datasets["labeled"]}, experiments, instructions)
    lap("describe")
    if speech is not None:
        step("speaking and recognizing descriptions")
        datasets["recognized"] = speech(datasets["labeled"], corpus)
        corpus = Corpus(Path("."), schema, {LABELED_NAME: datasets["labeled"],
                                            RECOGNIZED_NAME: datasets["recognized"]}, experiments, instructions)
        lap("speech")
    step("learning and evaluating")
    table: dict[str, dict[str, dict[str, float]]] = {}
    models = {}
    evaluations = {}
    for name, ds in datasets.items():
        table[name] = {}
        for cond, with_aff in (("with_affordances", True), ("without_affordances", False)):
            model = WordAffordanceModel(with_affordances=with_aff).fit(ds)
            models[(name, cond)] = model
            evaluations[(name, cond)] = evaluate(model, instructions)
            table[name][cond] = evaluations[(name, cond)].to_dict()
    lap("learn")
    step("following instructions")
    examples = follow_examples(models[("labeled", "with_affordances")])
    lap("follow")
    return DemoResult(sim, desc, datasets, instructions, {"table6": table}, models, report, examples, corpus,
                      timings, evaluations)


def follow_examples(
    model: WordAffordanceModel,
    instructions: tuple[str, ...] = DEMO_INSTRUCTIONS,
    table: tuple[WorldObject, ...] = DEMO_TABLE,
) -> tuple[FollowExample, ...]:
    """The robot's best (action, object) for each instruction on ``table``."""
    from langboot.tasks import TableObject, follow_instruction

    objects = [TableObject.from_mapping(o.features()) for o in table]
    out = []
    for text in instructions:
        r = follow_instruction(model, objects, text)
        best = r.best
        out.append(FollowExample(
            instruction=text,
            action=None if best is None else best.action,
            object=None if best is None else str(table[best.object_index]),
            probability=0.0 if best is None else best.probability,
            impossible=r.impossible,
            ranking=tuple((c.action, str(table[c.object_index]), c.probability) for c in r.choices[:3]),
        ))
    return tuple(out)


def summary(result: DemoResult) -> dict:
    """What the demo measured, as plain JSON-able data."""
    parents = {
        name: model.structure_.to_dict() for (name, cond), model in result.models.items()
        if cond == "with_affordances"
    }
    return {
        "n_experiments": len(result.simulation),
        "n_descriptions": len(result.descriptions),
        "n_instructions": len(result.instructions),
        "table6": result.table["table6"],
        "by_kind": {name: result.accuracy_by_kind(name) for name in result.datasets},
        "clusters": None if result.cluster_report is None else result.cluster_report.to_dict(),
        "structure_with_affordances": parents,
        "examples": [
            {"instruction": e.instruction, "action": e.action, "object": e.object, "p": e.probability,
             "impossible": e.impossible}
            for e in result.examples
        ],
        "seconds": result.timings,
    }


def write_demo_corpus(result: DemoResult, root: str | Path) -> Path:
    """Write the demo's data in the authors' layout (``--data ROOT`` works everywhere).

    Besides the authors' files: ``data/sentences.txt`` (the ordered sentences, one per
    row of the labeled bag file), ``demo.json`` (:func:`summary`) and, with perception,
    ``perception/descriptors.txt`` (the continuous descriptors, true experiment order).
    """
    import json

    from langboot._io import write_text_atomic
    from langboot.world.sensors import write_descriptors

    root = Path(root)
    write_corpus(result.corpus, root)
    write_text_atomic(root / "data" / "sentences.txt", "".join(t + "\n" for t in result.descriptions.texts))
    write_text_atomic(root / "demo.json", json.dumps(summary(result), indent=1) + "\n")
    sim = result.simulation
    if sim.descriptors is not None:
        write_descriptors(sim.descriptors, sim.ids, root / "perception" / "descriptors.txt")
    return root
