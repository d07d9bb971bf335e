"""Closing the loop: choose with the learned model, execute in MuJoCo, perceive, check.

Given objects on the table and a verbal instruction, :func:`act`

1. chooses (action, object) with the learned model (paper eq. 2,
   :func:`langboot.tasks.follow_instruction`); an instruction the model finds impossible
   on this table is answered as impossible and not executed;
2. executes the action on that object in the physics world;
3. perceives the outcome with the robot's own senses (:class:`EffectPerceiver`): the
   episode's descriptors (:mod:`langboot.perception.vision`) take the symbols of the
   X-means clusters the robot perceived its experiences with, and the learned model names
   the effect those symbols show, with the action and the object, in the robot's own
   words (:func:`langboot.tasks.perceive.name_effect`);
4. reports whether the effect the instruction asked for happened (by what the robot
   perceived, and by the simulator's truth).

:func:`closed_loop_study` runs every built-in instruction that asks for an effect on a
table and reports the share of possible requests whose effect happened and how well
impossible requests were refused.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from langboot._frozen import FrozenMapping
from langboot._json import name, names
from langboot.data.descriptors import Descriptors, layout_of
from langboot.data.lexicon import EFFECT_WORD_CONCEPTS, effect_concept
from langboot.data.reading import read_words
from langboot.data.vocabulary import PAPER_VOCABULARY
from langboot.experiments.physics import run_one_on_table
from langboot.perception.symbols import Perception, transform
from langboot.tasks.perceive import EffectNaming, WordGrounding, description_concepts
from langboot.world.physics.objects import PhysicalObject
from langboot.world.physics.world import Placement

EFFECT_NODES = ("ObjVel", "ObjHandVel", "HandVel", "Contact")

#: Where the objects of a table go (x, y), in order: front row left to right, then back row.
TABLE_SLOTS: tuple[tuple[float, float], ...] = ((-0.2, 0.0), (0.0, 0.0), (0.2, 0.0), (-0.1, 0.2), (0.1, 0.2),
                                                 (-0.25, 0.2), (0.25, 0.2))

#: The table of the closed-loop study (our own choice: both shapes in every size).
STUDY_TABLE: tuple[PhysicalObject, ...] = (
    PhysicalObject("yellow", "circle", "small"), PhysicalObject("green2", "box", "small"),
    PhysicalObject("blue", "circle", "medium"), PhysicalObject("green1", "box", "medium"),
    PhysicalObject("yellow", "box", "big"), PhysicalObject("green1", "circle", "big"),
)


def effect_features(descriptors: Mapping[str, np.ndarray] | Descriptors,
                    like: Descriptors | None = None) -> np.ndarray:
    """One row (or rows) of the effect nodes' descriptors, as clustered
    (:func:`langboot.perception.clustering.transform`), side by side; with ``like``, in its
    layout (the first columns of each node)."""
    parts = []
    for node in EFFECT_NODES:
        raw = np.atleast_2d(np.asarray(descriptors[node], dtype=np.float64))
        if like is not None:
            raw = raw[:, :like[node].shape[1]]
        parts.append(transform(node, raw))
    out = np.concatenate(parts, axis=1)
    return out[0] if np.ndim(descriptors[EFFECT_NODES[0]]) == 1 else out


def experience_concepts(bags: Sequence[frozenset[str]], experiment: Sequence[int],
                        n_experiments: int) -> tuple[dict[str, float], ...]:
    """What the descriptions of each experience named (:func:`description_concepts`,
    averaged over its descriptions): ``experiment[i]`` is the experience of ``bags[i]``."""
    sums: list[dict[str, float]] = [{} for _ in range(n_experiments)]
    counts = [0] * n_experiments
    for bag, e in zip(bags, experiment, strict=True):
        for c, w in description_concepts(bag).items():
            sums[int(e)][c] = sums[int(e)].get(c, 0.0) + w
        counts[int(e)] += 1
    return tuple({c: v / counts[i] for c, v in s.items()} if counts[i] else {} for i, s in enumerate(sums))


def word_grounding(descriptors: Descriptors, actions: Sequence[str], concepts,
                   shapes: Sequence[str] | None = None) -> WordGrounding:
    """The robot's effect words as classifiers of its effect descriptors
    (:class:`~langboot.tasks.perceive.WordGrounding`, its default settings), from its
    described experiences; with ``shapes`` (of each experience's object) a percept is
    compared with experiences of the same action on the same shape."""
    return WordGrounding(tuple(actions), effect_features(descriptors), tuple(concepts),
                         shapes=None if shapes is None else tuple(shapes))


@dataclass(frozen=True)
class EffectPerceiver:
    """What the robot saw happen in a new episode, in its own terms.

    Two steps. The episode's effect descriptors become symbols of the effect nodes: with
    ``perception`` (the fitted X-means clusters of the experiences) each descriptor takes
    the name of its nearest cluster centre, the rule k-means labelled the experiences by;
    without it, the symbol of the nearest experience in the same (clustering) space. Then
    the symbols, with the action and the object's features, are named with the learned
    words (:func:`langboot.tasks.perceive.name_effect`); without a model, or with
    ``naming="rule"``, by the describer's hand-written rule
    (:func:`langboot.data.lexicon.effect_concept`). With ``naming="words"`` and a
    ``grounding`` the effect is named from the continuous descriptors themselves, like the
    experiences they resemble most were described
    (:class:`langboot.tasks.perceive.WordGrounding`); the symbols are still computed (they
    are what the robot records as experience).

    Parameters
    ----------
    descriptors : Descriptors
        The descriptors of the experiences the robot learned from.
    records : sequence of dict
        What it perceived in each (its X-means symbols).
    perception : Perception, optional
        The clustering that made ``records`` (from :func:`langboot.perception.perceive`).
    naming : {"model", "rule", "words"}
    grounding : WordGrounding, optional
        Needed by ``naming="words"`` (:func:`word_grounding`).
    """

    descriptors: Descriptors
    records: tuple[Mapping[str, str], ...]
    perception: Perception | None = None
    naming: str = "model"
    grounding: WordGrounding | None = None
    _space: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.naming not in ("model", "rule", "words"):
            raise ValueError(f"the parameter naming of EffectPerceiver must be 'model', 'rule' or 'words'; "
                             f"got {self.naming!r} instead")
        if self.naming == "words" and self.grounding is None:
            raise ValueError("EffectPerceiver with naming='words' needs a grounding (word_grounding(...))")
        if len(self.records) != len(self.descriptors):
            raise ValueError(f"EffectPerceiver got {len(self.records)} records for {len(self.descriptors)} "
                             f"experiences' descriptors")
        for node in EFFECT_NODES:
            self._space[node] = transform(node, self.descriptors[node])

    def readings(self, descriptors: Mapping[str, np.ndarray]) -> dict[str, str]:
        """The effect symbol of each effect node for one episode's descriptors."""
        if self.perception is not None and all(n in self.perception.clusters for n in EFFECT_NODES):
            return self.perception.symbols(descriptors, EFFECT_NODES)
        out = {}
        for node in EFFECT_NODES:
            X = self._space[node]
            raw, width = np.atleast_2d(descriptors[node]), self.descriptors[node].shape[1]
            if raw.shape[1] > width and layout_of(node, raw.shape[1])[:width] == layout_of(node, width):
                raw = raw[:, :width]  # experiences perceived in a layout this one begins with (the paper's)
            x = transform(node, raw)
            if x.shape[1] != X.shape[1]:
                raise ValueError(f"the episode's {node} descriptors have {x.shape[1]} columns, the experiences' "
                                 f"{X.shape[1]}")
            i = int(((X - x) ** 2).sum(axis=1).argmin())
            out[node] = self.records[i][node]
        return out

    def perceive(self, model, action: str, obj: PhysicalObject,
                 descriptors: Mapping[str, np.ndarray]) -> tuple[str | None, dict[str, str], EffectNaming | None]:
        """What the robot saw: (effect concept, effect symbols, the model's naming or None).

        Parameters
        ----------
        model : WordAffordanceModel or None
            The learned model that names the effect (None: the rule).
        action : str
            The action executed.
        obj : PhysicalObject
            The object acted on (its features are evidence with the action).
        descriptors : mapping of node -> ndarray
            The episode's descriptors.
        """
        readings = self.readings(descriptors)
        if self.naming == "words" and self.grounding is not None:
            feats = effect_features(descriptors, self.descriptors)
            return self.grounding.concept(action, feats, obj.shape), readings, None
        if model is None or self.naming == "rule":
            return effect_concept(action, obj.shape, readings), readings, None
        from itertools import combinations

        from langboot.tasks.perceive import name_effect

        # Symbols the model has never seen together (evidence of probability 0) say
        # nothing: leave out as few effect nodes as needed, in node order.
        named = None
        for k in range(len(EFFECT_NODES), -1, -1):
            for kept in combinations(EFFECT_NODES, k):
                named = name_effect(model, {"Action": action, **obj.features(), **{n: readings[n] for n in kept}})
                if named.concept is not None:
                    return named.concept, readings, named
        return None, readings, named


@dataclass(frozen=True)
class Attempt:
    """One action the robot carried out for a request, and what came of it.

    Attributes
    ----------
    action : str
    object : PhysicalObject
    object_index : int
    probability : float
        p(action, F_o | W) of the pair.
    perceived_effect : str or None
        What the robot saw (None without a perceiver or when the object was out of view).
    true_effect, event : str
        What really happened (the simulator's truth, for scoring only).
    readings : tuple of (node, value)
        The effect symbols the robot perceived (empty without a perceiver).
    descriptors : mapping node -> ndarray, or None
        Its continuous descriptors (with a camera).
    params : tuple of (name, value)
        The action's parameters as executed.
    """

    action: str
    object: PhysicalObject = field(metadata={"json_value": name})
    object_index: int
    probability: float
    perceived_effect: str | None
    true_effect: str
    event: str
    readings: tuple[tuple[str, str], ...] = field(default=(), metadata={"json_value": dict})
    descriptors: Mapping[str, np.ndarray] | None = field(default=None, compare=False, repr=False,
                                                         metadata={"json": False})
    params: tuple[tuple[str, float], ...] = field(default=(), metadata={"json_value": dict})

    def record(self) -> dict[str, str] | None:
        """The experience as the robot perceived it (action, object, effect symbols), or None
        when it perceived no effect symbols."""
        if not self.readings:
            return None
        return {"Action": self.action, **self.object.features(), **dict(self.readings)}


@dataclass(frozen=True)
class ActResult:
    """What the robot did with one instruction.

    Attributes
    ----------
    instruction : str
    table : tuple of PhysicalObject
    refused : bool
        The model found the request impossible on this table: nothing was executed.
    action : str or None
    object : PhysicalObject or None
    probability : float
        p(action, F_o | W) of the choice.
    requested : frozenset of str
        The effect concepts the instruction asks for (empty: no effect word).
    perceived_effect, true_effect : str or None
        What the robot perceived happened, and what really happened.
    event : str or None
        The simulator's event (lift, drop, roll, ...).
    video : ndarray or None
        Frames of the action (with ``video=True``).
    mapped, ignored, suggestions, refusal
        How the instruction's words were read, as in
        :class:`langboot.tasks.InstructionResult` (docs/language.md).
    verdict, reason : str
        The judgement of the request (:mod:`langboot.tasks.feasibility`).
    attempts : tuple of Attempt
        Every action carried out, in order (the fields above are the last one's).
    """

    __json_properties__ = ("achieved", "perceived_achieved")

    instruction: str
    table: tuple[PhysicalObject, ...] = field(metadata={"json_value": names})
    refused: bool
    action: str | None
    object: PhysicalObject | None = field(metadata={"json_value": name})
    probability: float
    requested: frozenset[str]
    perceived_effect: str | None = None
    true_effect: str | None = None
    event: str | None = None
    ranking: tuple[tuple[str, str, float], ...] = ()
    video: np.ndarray | None = field(default=None, metadata={"json": False})
    video_dt: float = field(default=0.0, metadata={"json": False})
    still: np.ndarray | None = field(default=None, metadata={"json": False})
    mapped: Mapping[str, tuple[str, ...]] = field(default_factory=FrozenMapping)
    ignored: tuple[str, ...] = ()
    suggestions: Mapping[str, tuple[str, ...]] = field(default_factory=FrozenMapping)
    refusal: str | None = None
    verdict: str = "possible"
    reason: str | None = None
    attempts: tuple[Attempt, ...] = ()

    @property
    def achieved(self) -> bool | None:
        """Whether the requested effect really happened in one of the attempts (None: nothing
        requested, or refused)."""
        if self.refused or not self.requested:
            return None
        if self.attempts:
            return any(a.true_effect in self.requested for a in self.attempts)
        return self.true_effect in self.requested

    @property
    def perceived_achieved(self) -> bool | None:
        """Whether the robot saw the requested effect happen (in one of the attempts)."""
        if self.refused or not self.requested:
            return None
        if self.attempts:
            return any(a.perceived_effect in self.requested for a in self.attempts)
        return self.perceived_effect in self.requested



def requested_effects(text: str) -> frozenset[str]:
    """The effect concepts an instruction asks for: its effect words, and the effect words
    its other forms stand for ("make it roll": rolls; docs/language.md).

    Examples
    --------
    >>> sorted(requested_effects("make it roll"))
    ['rolls']
    """
    r = read_words(text, PAPER_VOCABULARY)
    out: frozenset[str] = frozenset()
    for w in r.words + tuple(w for g in r.groups for w in g):
        if w in EFFECT_WORD_CONCEPTS:
            out |= EFFECT_WORD_CONCEPTS[w]
    return out


def placements(table: Sequence[PhysicalObject]) -> tuple[Placement, ...]:
    """The objects put on the table's slots in order (:data:`TABLE_SLOTS`)."""
    from langboot.world.physics.errors import SceneError

    if len(table) == 0:
        raise SceneError("a scene needs at least one object on the table; got none")
    if len(table) > len(TABLE_SLOTS):
        raise SceneError(f"at most {len(TABLE_SLOTS)} objects fit on the table; got {len(table)}")
    return tuple(Placement(o, x, y) for o, (x, y) in zip(table, TABLE_SLOTS, strict=False))


def act(
    model,
    table: Sequence[PhysicalObject],
    instruction: str,
    *,
    world,
    perceiver: EffectPerceiver | None = None,
    seed: int | np.random.Generator | None = 0,
    video: bool = False,
    attempts: int = 1,
    object_descriptors: bool = True,
    still: bool = True,
) -> ActResult:
    """Follow ``instruction`` on ``table`` in ``world`` (see the module docstring).

    The robot carries out the most probable pair it judges feasible. When the request asks
    for an effect and the robot *sees* (its own perception, never the simulator's truth)
    that it did not happen, it tries the next feasible pair, up to ``attempts`` actions
    (the same pair again when it is the only one).

    Parameters
    ----------
    model : WordAffordanceModel
        Fitted (and calibrated, for the calibrated refusal: docs/refusal.md).
    table : sequence of PhysicalObject
        The objects on the table (each kind at most once).
    instruction : str
    world : PhysicsWorld
    perceiver : EffectPerceiver, optional
        Needed to report what the robot perceived (and a camera); without it only the
        truth is reported, and the robot cannot notice a failure to try again.
    seed : int or numpy.random.Generator
    video : bool
        Keep the frames of the executed action (the last one).
    attempts : int >= 1
    object_descriptors : bool
        Also describe the object (colour, shape and size descriptors, as
        :func:`record_experience` needs them); False: the effect nodes' descriptors only,
        all that perceiving the effect takes (``Attempt.descriptors`` then has those only).
    still : bool
        Keep the colour still picture (``ActResult.still``); without it and without the
        object's descriptors the camera takes none (the episode is the same).
    """
    from langboot.tasks import TableObject, follow_instruction

    if isinstance(attempts, bool) or not isinstance(attempts, int) or attempts < 1:
        raise ValueError(f"the parameter attempts of act must be a positive integer; got {attempts!r} instead")
    table = tuple(table)
    places = placements(table)
    objects = [TableObject.from_mapping(o.features()) for o in table]
    r = follow_instruction(model, objects, instruction)
    requested = requested_effects(instruction)
    ranking = tuple((c.action, str(table[c.object_index]), c.probability) for c in r.choices[:3])
    reason = r.refusal if r.refusal is not None or r.judgement is None else r.judgement.reason
    refused = ActResult(instruction, table, True, None, None, 0.0, requested, ranking=ranking, mapped=dict(r.mapped),
                        ignored=r.ignored, suggestions=dict(r.suggestions), refusal=r.refusal, verdict=r.verdict,
                        reason=reason)
    choices = r.feasible_choices()
    if r.impossible or not choices:
        return refused
    if requested and r.judgement is not None:
        # Asked for an effect, the robot does what most likely brings it: the feasible pairs
        # by the likelihood of the request's words there, p(W | a, F_o) (the posterior of eq. 2
        # also weighs how often each action was chosen while it learned), ties by eq. 2.
        scores = r.judgement.table_scores
        actions = model.schema_["Action"].values
        choices = tuple(sorted(choices, key=lambda c: -scores[c.object_index][actions.index(c.action)]))
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    done: list[Attempt] = []
    ep = None
    for k in range(attempts):
        c = choices[k % len(choices)]
        obj = table[c.object_index]
        ep, out, desc = run_one_on_table(world, c.action, places, c.object_index, rng, video=video, strict=False,
                                         effects_only=not object_descriptors, colour=object_descriptors or still)
        perceived: str | None = None
        readings: dict[str, str] = {}
        if perceiver is not None and desc is not None:
            perceived, readings, _ = perceiver.perceive(model, c.action, obj, desc)
        done.append(Attempt(c.action, obj, c.object_index, c.probability, perceived, out.concept, out.event,
                            tuple(readings.items()), desc, tuple(ep.params.items())))
        if not requested or perceived is None or perceived in requested:
            break  # nothing asked, nothing seen to be wrong, or done
    last = done[-1]
    assert ep is not None
    return replace(refused, refused=False, action=last.action, object=last.object, probability=last.probability,
                   perceived_effect=last.perceived_effect, true_effect=last.true_effect, event=last.event,
                   video=ep.video, video_dt=ep.video_dt, still=ep.still_image, attempts=tuple(done))


def possible_on_table(text: str, table: Sequence[PhysicalObject], rules) -> bool:
    """Whether some object on ``table`` that fits the instruction's words can show the
    requested effect under some allowed action (``rules``: measured physics).

    The words are read as the robot reads them (:func:`langboot.data.reading.read_words`:
    "roll" stands for rolls/rolling); words nobody taught it constrain nothing.
    """
    from langboot.world.instructions import ground_truth

    reading = read_words(text, PAPER_VOCABULARY)
    words = list(reading.words) + [g[0] for g in reading.groups]
    base_text = " ".join(w for w in words if w not in EFFECT_WORD_CONCEPTS)
    if base_text:
        base = ground_truth(base_text, rules)
    else:
        from langboot.data.schema import QUERY_NODES
        from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES

        base = {n: frozenset(PAPER_AFFORDANCE_VALUES[n]) for n in QUERY_NODES}
    concepts = requested_effects(text)
    return any(
        rules.possible(a, o.shape, o.size, c)
        for o in table if o.color in base["Color"] and o.shape in base["Shape"] and o.size in base["Size"]
        for a in base["Action"] for c in concepts
    )


@dataclass(frozen=True)
class ClosedLoopReport:
    """The closed-loop study.

    Attributes
    ----------
    results : tuple of ActResult
    possible : tuple of bool
        Whether each instruction is possible on the table (measured physics).
    """

    results: tuple[ActResult, ...]
    possible: tuple[bool, ...]

    def summary(self) -> dict:
        """Counts and rates over the instructions: executed, refused, effects obtained."""
        pos = [r for r, p in zip(self.results, self.possible, strict=True) if p]
        imp = [r for r, p in zip(self.results, self.possible, strict=True) if not p]
        executed = [r for r in pos if not r.refused]
        return {
            "n_possible": len(pos),
            "n_impossible": len(imp),
            "achieved_share": sum(bool(r.achieved) for r in pos) / max(1, len(pos)),
            "perceived_share": sum(bool(r.perceived_achieved) for r in pos) / max(1, len(pos)),
            "achieved_share_of_executed": sum(bool(r.achieved) for r in executed) / max(1, len(executed)),
            "possible_refused": sum(r.refused for r in pos),
            "impossible_refused": sum(r.refused for r in imp),
            "impossible_refused_share": sum(r.refused for r in imp) / max(1, len(imp)),
            "perception_agrees": sum(a.perceived_effect == a.true_effect for r in self.results for a in r.attempts)
            / max(1, sum(len(r.attempts) for r in self.results)),
        }


def closed_loop_study(model, *, world, perceiver: EffectPerceiver | None, rules, table=STUDY_TABLE,
                      instructions: Sequence[str] | None = None, seed: int = 0, progress=None,
                      attempts: int = 2) -> ClosedLoopReport:
    """Run every built-in instruction that asks for an effect on ``table`` (``attempts``
    actions at most each, :func:`act`)."""
    from langboot.world.instructions import BUILTIN_INSTRUCTIONS

    if instructions is None:
        instructions = [t for t, _ in BUILTIN_INSTRUCTIONS if requested_effects(t)]
    seqs = np.random.SeedSequence(seed).spawn(len(instructions))
    results, possible = [], []
    for i, (text, sq) in enumerate(zip(instructions, seqs, strict=True)):
        results.append(act(model, table, text, world=world, perceiver=perceiver, seed=np.random.default_rng(sq),
                           attempts=attempts))
        possible.append(possible_on_table(text, table, rules))
        if progress:
            progress(i + 1, len(instructions))
    return ClosedLoopReport(tuple(results), tuple(possible))


def record_experience(root, results: Sequence[ActResult], schema=None) -> int:
    """Append every executed attempt of ``results`` to the robot's experience at ``root``.

    The authors' layout (docs/method.md#data-layout): ``config/networkDefinition.txt`` (the
    schema), ``config/affdata.txt`` (each experience's action, object and the effect
    symbols the robot perceived) and ``perception/descriptors.txt`` (its continuous
    descriptors). Ids continue after the experiences already there. Attempts the robot
    perceived no effect of (no camera, or the object out of view) are not experience.
    Every file is written atomically.

    Returns
    -------
    int
        How many experiences were added.
    """
    from pathlib import Path

    from langboot.data import Schema
    from langboot.data.descriptors import read_descriptors, write_descriptors
    from langboot.data.io import read_experiments, write_experiments, write_schema
    from langboot.world.simulator import records_experiments

    root = Path(root)
    schema = Schema.paper() if schema is None else schema
    new = [a for r in results for a in r.attempts if a.record() is not None and a.descriptors is not None]
    if not new:
        return 0
    aff_file, desc_file = root / "config" / "affdata.txt", root / "perception" / "descriptors.txt"
    ids: list[str] = []
    records: list[dict[str, str]] = []
    old_desc = None
    if aff_file.is_file():
        old = read_experiments(aff_file, schema)
        ids = list(old.ids)
        records = [dict(zip(old.dataset.schema.names, row, strict=True)) for row in old.dataset.records()]
        if desc_file.is_file():
            d_ids, old_desc = read_descriptors(desc_file)
            if list(d_ids) != ids:
                raise ValueError(f"{root}: perception/descriptors.txt and config/affdata.txt list different "
                                 "experiments")
    start = 1 + max((int(i) for i in ids if i.isdigit()), default=0)
    for k, a in enumerate(new):
        ids.append(str(start + k))
        rec = a.record()
        assert rec is not None
        records.append(rec)
    feats = {}
    descs = [a.descriptors for a in new if a.descriptors is not None]
    for node in descs[0]:
        rows = [np.atleast_2d(d[node]) for d in descs]
        if old_desc is not None:
            rows.insert(0, old_desc[node])
        feats[node] = np.concatenate(rows)
    write_schema(schema, root / "config" / "networkDefinition.txt")
    write_experiments(records_experiments(ids, records, schema), aff_file)
    write_descriptors(Descriptors(feats), ids, desc_file)
    return len(new)
