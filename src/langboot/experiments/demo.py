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
from langboot.data.conditions import LABELED, RECOGNIZED, Topology
from langboot.experiments._timing import Laps
from langboot.experiments.conditions import ConditionsResult, run_conditions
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
    probability: float = field(metadata={"json": "p"})
    impossible: bool
    ranking: tuple[tuple[str, str, float], ...] = field(metadata={"json": False})
    verdict: str = "possible"
    reason: str | None = None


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
    conditions : ConditionsResult
        The networks learned with and without affordances and their scores.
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
    conditions: ConditionsResult
    cluster_report: ClusterReport | None
    examples: tuple[FollowExample, ...]
    corpus: Corpus
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def models(self) -> Mapping[tuple[str, str], WordAffordanceModel]:
        """The fitted networks by (descriptions, topology)."""
        return self.conditions.models

    @property
    def evaluations(self) -> Mapping[tuple[str, str], Evaluation]:
        """The per-instruction evaluations by (descriptions, topology)."""
        return self.conditions.evaluations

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

    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"the parameter seed of run_demo must be a non-negative integer; got {seed!r} instead")
    n_experiments = _positive_int("n_experiments", n_experiments)
    n_descriptions = _positive_int("n_descriptions", n_descriptions)
    step = progress or (lambda _: None)
    laps = Laps()
    lap, timings = laps.lap, laps.timings

    world_rng, language_rng, perception_rng = np.random.default_rng(seed).spawn(3)
    step("simulating experiments")
    sim = simulate(n_experiments, rules=rules, seed=world_rng, descriptors=perception)
    lap("simulate")
    records = sim.records
    report = None
    if perception:
        from langboot.perception import perceive
        from langboot.world.sensors import SensorModel

        step("clustering descriptors (X-means)")
        assert sim.descriptors is not None
        perceived = perceive(sim.descriptors, [r["Action"] for r in sim.records],
                             prototypes=SensorModel().prototype_table(),
                             random_state=perception_rng)
        report = perceived.report(sim.records)
        records = perceived.records
        lap("perceive")
    # People describe what really happened; the robot pairs the words with what it perceived.
    learned = describe_and_learn(sim.ids, sim.records, records, n_descriptions=n_descriptions, seed=language_rng,
                                 rules=rules, speech=speech, step=step, lap=lap)
    return DemoResult(sim, learned.descriptions, learned.datasets, learned.instructions, learned.conditions, report,
                      learned.examples, learned.corpus, timings)


@dataclass(frozen=True, eq=False)
class Learned:
    """What :func:`describe_and_learn` made: descriptions, training sets, networks, choices."""

    descriptions: Descriptions
    datasets: dict[str, Dataset]
    instructions: Instructions
    corpus: Corpus
    conditions: ConditionsResult
    examples: tuple[FollowExample, ...]


def describe_and_learn(
    ids: tuple[str, ...],
    described: tuple[Mapping[str, str], ...],
    perceived: tuple[Mapping[str, str], ...],
    *,
    n_descriptions: int,
    seed: np.random.Generator,
    rules=None,
    speech: Callable[[Dataset, Corpus], Dataset] | None = None,
    step: Progress = lambda _: None,
    lap: Callable[[str], None] = lambda _: None,
) -> Learned:
    """The demo's second half, for any world: describe, (speak,) learn, follow.

    ``described`` are the experiments as they happened (what people describe);
    ``perceived`` what the robot perceived of them (what it pairs the words with).
    ``rules`` give the built-in instructions' ground truth (default: the symbolic world's).
    """
    step("describing experiments")
    desc = describe_experiments(described, n_descriptions, seed=seed)
    schema = Schema.paper()
    datasets: dict[str, Dataset] = {LABELED: desc.dataset(schema, perceived)}
    instructions = make_instructions(rules=rules)
    experiments = records_experiments(ids, perceived, schema)
    corpus = Corpus(Path("."), schema, {LABELED_NAME: datasets[LABELED]}, experiments, instructions)
    lap("describe")
    if speech is not None:
        step("speaking and recognizing descriptions")
        datasets[RECOGNIZED] = speech(datasets[LABELED], corpus)
        corpus = Corpus(Path("."), schema, {LABELED_NAME: datasets[LABELED],
                                            RECOGNIZED_NAME: datasets[RECOGNIZED]}, experiments, instructions)
        lap("speech")
    step("learning and evaluating")
    conditions = run_conditions(datasets, instructions)
    for (name, _), model in conditions.models.items():
        # Refusal threshold from the robot's own held-out descriptions (docs/refusal.md).
        model.calibrate_refusal(datasets[name])
    lap("learn")
    step("following instructions")
    examples = follow_examples(conditions.model(LABELED, Topology.WITH_AFFORDANCES))
    lap("follow")
    return Learned(desc, datasets, instructions, corpus, conditions, examples)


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
            verdict=r.verdict,
            reason=r.refusal if r.refusal is not None or r.judgement is None else r.judgement.reason,
        ))
    return tuple(out)


def summary(result: DemoResult) -> dict:
    """What the demo measured, as plain JSON-able data."""
    from langboot._json import to_jsonable

    parents = {
        name: model.structure_.to_dict() for (name, cond), model in result.models.items()
        if cond == Topology.WITH_AFFORDANCES
    }
    return {
        "n_experiments": len(result.simulation),
        "n_descriptions": len(result.descriptions),
        "n_instructions": len(result.instructions),
        "table6": table6(result.conditions),
        "by_kind": {name: result.accuracy_by_kind(name) for name in result.datasets},
        "clusters": to_jsonable(result.cluster_report),
        "structure_with_affordances": parents,
        "examples": to_jsonable(result.examples),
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
    from langboot.data.descriptors import write_descriptors

    root = Path(root)
    write_corpus(result.corpus, root)
    write_text_atomic(root / "data" / "sentences.txt", "".join(t + "\n" for t in result.descriptions.texts))
    write_text_atomic(root / "demo.json", json.dumps(summary(result), indent=1) + "\n")
    sim = result.simulation
    if sim.descriptors is not None:
        write_descriptors(sim.descriptors, sim.ids, root / "perception" / "descriptors.txt")
    return root


def table6(conditions: ConditionsResult) -> dict[str, dict[str, dict[str, float]]]:
    """``{descriptions: {topology: {"soft", "hard"}}}`` (the layout of the demo's JSON)."""
    return {d: {t.value: {"soft": conditions.get(d, t).soft, "hard": conditions.get(d, t).hard}
                for t in conditions.topologies} for d in conditions.descriptions}


def speech_pipeline(cache_dir: Path, jobs: int, progress: Callable[[int, int], None] | None = None):
    """The real speech pipeline for :func:`run_demo` (espeak-ng + pocketsphinx, cached in ``cache_dir``)."""
    from langboot.speech.corpus import build_corpus

    def run(labeled: Dataset, corpus: Corpus) -> Dataset:
        return build_corpus(labeled, None, n_jobs=jobs, cache_dir=cache_dir, corpus=corpus,
                            progress=progress).recognized

    return run


@dataclass(frozen=True)
class SimulatedCorpus:
    """What :func:`simulate_corpus` wrote."""

    output: str
    n_experiments: int
    n_descriptions: int
    n_instructions: int
    descriptors: bool


def simulate_corpus(
    root: str | Path, *, seed: int = 0, n_experiments: int = 254, n_descriptions: int = 5, descriptors: bool = False
) -> SimulatedCorpus:
    """Simulate experiments, describe them and write them with the built-in instructions
    in the authors' layout (``langboot world simulate``); plus ``data/sentences.txt`` and,
    with ``descriptors``, ``perception/descriptors.txt``."""
    from langboot._io import write_text_atomic
    from langboot.data.descriptors import write_descriptors

    root = Path(root)
    world_rng, language_rng = np.random.default_rng(seed).spawn(2)
    sim = simulate(n_experiments, seed=world_rng, descriptors=descriptors)
    desc = describe_experiments(sim.records, n_descriptions, seed=language_rng)
    schema = Schema.paper()
    corpus = Corpus(root, schema, {LABELED_NAME: desc.dataset(schema)}, sim.experiments(schema), make_instructions())
    write_corpus(corpus, root)
    write_text_atomic(root / "data" / "sentences.txt", "".join(t + "\n" for t in desc.texts))
    if sim.descriptors is not None:
        write_descriptors(sim.descriptors, sim.ids, root / "perception" / "descriptors.txt")
    return SimulatedCorpus(str(root), len(sim), len(desc), len(corpus.instructions or ()), descriptors)
