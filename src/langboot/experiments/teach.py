"""Teach mode: the robot acts, a person says what happened, the robot relearns at once.

A *learner* is a robot being taught (:class:`langboot.store.Learner`). Its experiences
(what it did and perceived) and the descriptions people gave of them live in the
teaching store (:mod:`langboot.store`); this module composes the store with the physics
world, the robot's perception, the network and the tasks:

* :meth:`Teacher.act` runs one action in MuJoCo (:func:`langboot.experiments.physics.run_one_on_table`)
  on objects the person chose, or on the trial the robot is least sure about
  (:meth:`Teacher.choose`, :class:`langboot.tasks.explore.AffordanceBelief`). The robot's
  own perception names the effect (:class:`RobotSenses`): that is the experience's
  ``record``; the simulator's readings are kept apart as ``truth`` and never learned from.
  The camera's still and the clip of the action are stored with it.
* :meth:`Teacher.describe` stores a typed description, :meth:`Teacher.describe_spoken` a
  spoken one (the recognizer's N-best list, the hypothesis chosen in context with the
  learner's current model by :func:`langboot.tasks.rescore`, the audio). After each,
  the learner's model is learned again (:func:`learn`: structure and parameters,
  :class:`~langboot.bn.WordAffordanceModel`, over the words the learner's descriptions
  use) and saved as a new model version; the answer says what changed
  (:func:`model_changes`).
* :meth:`Teacher.undo` and :meth:`Teacher.correct` change the descriptions; the model
  follows.

Relearning is fast enough to do in full after every description: a structure search
and every table over 120 descriptions and 49 words takes a few milliseconds
(docs/teach.md), so there is no background fit.

Where a learner starts (``origin``):

``empty``
    no experience, no model: instructing it needs at least one description.
``model``
    a model file (``langboot learn``). A model file holds its settings, structure and
    tables but not the examples it was fitted on (:mod:`langboot.bn.persistence`), so
    its network is the learner's model version 0, used until the first description;
    from then on the model is learned from the learner's own descriptions, with the
    file's settings.
``authors``
    the authors' data (or any folder in their layout): every experience and description
    imported (:func:`langboot.store.import_learner`) and learned from at once.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from langboot._io import parse_json
from langboot._json import to_jsonable
from langboot.bn.model import WordAffordanceModel
from langboot.data.schema import AFFORDANCE_NODES, OBJECT_FEATURES, Schema
from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES, tokenize

#: The effect nodes the robot's perception names after each action.
EFFECT_NODES = ("ObjVel", "ObjHandVel", "HandVel", "Contact")
#: The actions a person can ask for.
ACTIONS: tuple[str, ...] = tuple(PAPER_AFFORDANCE_VALUES["Action"])
#: How many physics experiments the robot's perception is fitted on by default.
PERCEPTION_EXPERIMENTS = 30
#: Every how many simulation frames the clip keeps one.
CLIP_FRAME_STEP = 2


# -- learning ------------------------------------------------------------------------------
def vocabulary_of(texts: Sequence[str]) -> tuple[str, ...]:
    """The words of ``texts`` in first-use order (:func:`langboot.data.vocabulary.tokenize`).

    Examples
    --------
    >>> vocabulary_of(["The robot taps the ball", "the ball rolls"])
    ('the', 'robot', 'taps', 'ball', 'rolls')
    """
    seen: dict[str, None] = {}
    for t in texts:
        for w in tokenize(t):
            seen.setdefault(w, None)
    return tuple(seen)


def descriptions_schema(texts: Sequence[str]) -> Schema:
    """The paper's affordance nodes and one word node per word ``texts`` use (what a
    learner's model is learned over; :func:`langboot.store.learner_schema` is the
    affordance schema its experiences are stored in)."""
    return Schema.paper(vocabulary_of(texts))


def learn(records: Sequence[Mapping[str, str]], texts: Sequence[str], *,
          estimator: WordAffordanceModel | None = None) -> WordAffordanceModel | None:
    """Structure and parameters from described experiences: one row per description.

    Parameters
    ----------
    records : sequence of mapping
        The perceived affordance values (the eight nodes) of the experience each
        description describes.
    texts : sequence of str
        The descriptions, as many as ``records``.
    estimator : WordAffordanceModel, optional
        Its settings (default: the paper's); it is not modified.

    Returns
    -------
    WordAffordanceModel or None
        None without descriptions (nothing to learn from).
    """
    if len(records) != len(texts):
        raise ValueError(f"learn got {len(records)} records for {len(texts)} descriptions")
    if not texts:
        return None
    from langboot.data import Dataset

    schema = descriptions_schema(texts)
    data = Dataset.from_experiences(schema, [dict(r) for r in records], list(texts))
    params = estimator.get_params() if estimator is not None else {}
    return WordAffordanceModel(**params).fit(data)


@dataclass(frozen=True)
class TableRow:
    """One configuration of a word's parents, and the probability that the word is said there."""

    values: tuple[str, ...]
    p: float


@dataclass(frozen=True)
class DescriptionCandidate:
    """One recognizer hypothesis of a spoken description, scored in context (eq. 3): its
    text, the recognizer's probability and p(W) times the word probabilities of the
    experience's object (:class:`langboot.tasks.ScoredHypothesis`'s score; 0 without a model)."""

    text: str
    asr_p: float
    score: float


@dataclass(frozen=True)
class WordTable:
    """p(word | its parents): one row per configuration of the parents' values.

    Attributes
    ----------
    word : str
    parents : tuple of str
    rows : tuple of (tuple of str, float)
        The parents' values, and the probability that the word is said.
    """

    word: str
    parents: tuple[str, ...]
    rows: tuple[TableRow, ...]


def word_table(model: WordAffordanceModel | None, word: str) -> WordTable | None:
    """The learned table of ``word`` (None when the model has no such word)."""
    if model is None or word not in model.schema_.word_names:
        return None
    import itertools

    parents = tuple(model.structure_.parents_of(word))
    cpt = np.asarray(model.network_.cpt(word))
    schema = model.schema_
    on = schema[word].values.index("1") if "1" in schema[word].values else -1
    rows = []
    for idx in itertools.product(*(range(len(schema[p].values)) for p in parents)):
        values = tuple(schema[p].values[i] for p, i in zip(parents, idx, strict=True))
        rows.append(TableRow(values, float(cpt[idx][on])))
    return WordTable(word, parents, tuple(rows))


@dataclass(frozen=True)
class WordChange:
    """A word whose parents changed: ``before`` is None for a word the model did not have."""

    word: str
    before: tuple[str, ...] | None
    after: tuple[str, ...] | None


def model_changes(before: WordAffordanceModel | None, after: WordAffordanceModel | None) -> tuple[WordChange, ...]:
    """The words whose parents differ between two models (new and lost words included), in
    ``after``'s word order, then the words ``after`` lost."""
    def parents(m: WordAffordanceModel | None) -> dict[str, tuple[str, ...]]:
        if m is None:
            return {}
        return {w: tuple(m.structure_.parents_of(w)) for w in m.schema_.word_names}

    b, a = parents(before), parents(after)
    out = [WordChange(w, b.get(w), p) for w, p in a.items() if b.get(w) != p]
    out += [WordChange(w, p, None) for w, p in b.items() if w not in a]
    return tuple(out)


def linked_words(model: WordAffordanceModel | None) -> dict[str, tuple[str, ...]]:
    """Every word with at least one parent, and its parents."""
    if model is None:
        return {}
    return {w: tuple(model.structure_.parents_of(w)) for w in model.schema_.word_names
            if model.structure_.parents_of(w)}


def model_summary(model: WordAffordanceModel | None) -> dict:
    """What a model version's summary holds: examples, words, and the linked words' parents."""
    if model is None:
        return {"n_examples": 0, "n_words": 0, "links": {}}
    return {"n_examples": int(model.n_examples_), "n_words": len(model.schema_.word_names),
            "links": {w: list(p) for w, p in linked_words(model).items()}}


# -- perception and acting --------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class RobotSenses:
    """The robot's effect perception: X-means clusters of its own earlier experiments.

    The robot first explores alone (``n_experiments`` physics experiments, no words),
    clusters what its senses recorded (:func:`langboot.experiments.physics.perceive_physics`)
    and from then on perceives each new action's effect as the symbols of the nearest
    clusters (:meth:`langboot.perception.Perception.symbols`). The objects' features are
    known: the person named the objects it acts on.
    """

    perception: Any  # langboot.perception.Perception
    n_experiments: int
    seed: int

    @classmethod
    def learn(cls, n_experiments: int = PERCEPTION_EXPERIMENTS, *, seed: int = 0,
              cache_dir: str | Path | None = None, n_jobs: int = 1) -> RobotSenses:
        """Simulate (or read from ``cache_dir``) the exploration and cluster it."""
        from langboot.experiments.physics import PhysicsSettings, perceive_physics, simulate_physics

        run = simulate_physics(PhysicsSettings(n_experiments=n_experiments, seed=seed), cache_dir=cache_dir,
                               n_jobs=n_jobs)
        return cls(perceive_physics(run, random_state=seed), n_experiments, seed)

    def readings(self, descriptors: Mapping[str, np.ndarray]) -> dict[str, str]:
        """The effect symbols of one episode's descriptors."""
        return dict(self.perception.symbols(descriptors, EFFECT_NODES))


@dataclass(frozen=True)
class Performed:
    """One action carried out in the physics world, as the robot perceived it and as it was."""

    action: str
    object: str
    record: dict[str, str]
    truth: dict[str, str]
    event: str
    params: dict[str, float]
    descriptors: dict[str, tuple[float, ...]]
    still: bytes
    clip: bytes


def perform(world, senses: RobotSenses, table: Sequence[Any], action: str, target: int,
            rng: np.random.Generator) -> Performed:
    """Carry out ``action`` on ``table[target]`` in ``world`` and perceive it.

    Parameters
    ----------
    world : PhysicsWorld
        With a camera.
    senses : RobotSenses
    table : sequence of PhysicalObject
        The objects on the table (each kind once), put on the table's slots in order.
    action : str
    target : int
    rng : numpy.random.Generator

    Raises
    ------
    ValueError
        For an unknown action, a target off the table, or an object the camera could not see.
    """
    from langboot.experiments.act import placements
    from langboot.experiments.physics import run_one_on_table
    from langboot.world.physics.media import GIF_MIN_DELAY, gif_bytes, still_bytes

    if action not in ACTIONS:
        raise ValueError(f"action {action!r} is not one of {', '.join(ACTIONS)}")
    if not 0 <= target < len(table):
        raise ValueError(f"target {target} is not an object of the table (0-{len(table) - 1})")
    ep, out, desc = run_one_on_table(world, action, placements(table), target, rng, video=True, strict=False)
    obj = table[target]
    if desc is None:
        raise ValueError(f"the robot's camera could not see the {obj} (hidden behind another object); "
                         "nothing was recorded: move it or choose another")
    record = {"Action": action, **obj.features(), **senses.readings(desc)}
    truth = {"Action": action, **obj.features(), **dict(out.readings)}
    frames = ep.video[::CLIP_FRAME_STEP] if ep.video is not None and len(ep.video) else ep.still_image[None]
    # a lone still (no video) has no frame time of its own: the shortest delay
    clip = gif_bytes(np.asarray(frames, dtype=np.uint8), frame_dt=max(GIF_MIN_DELAY, ep.video_dt * CLIP_FRAME_STEP))
    return Performed(action, str(obj), record, truth, str(out.event), {k: float(v) for k, v in ep.params.items()},
                     {n: tuple(float(x) for x in np.ravel(v)) for n, v in desc.items()}, still_bytes(ep.still_image),
                     clip)


def choose_trial(records: Sequence[Mapping[str, str]], table: Sequence[Any], rng: np.random.Generator,
                 *, strategy: str = "info") -> tuple[str, int, float]:
    """The (action, object index) the robot is least sure about, and its score.

    Its belief is the affordance network of its experience so far
    (:class:`langboot.tasks.explore.AffordanceBelief` over the eight affordance nodes);
    with no experience every trial is as uncertain as any other and ``rng`` picks one.
    """
    from langboot.tasks import TableObject
    from langboot.tasks.explore import AffordanceBelief, choose, trials

    objects = [TableObject.from_mapping(o.features(), OBJECT_FEATURES) for o in table]
    candidates = trials(objects, ACTIONS)
    if records:
        belief = AffordanceBelief.fit([{n: r[n] for n in AFFORDANCE_NODES} for r in records],
                                      schema=Schema.paper(()))
        scores = belief.scores(candidates, strategy)
    else:
        scores = np.zeros(len(candidates))
    k = choose(scores, rng)
    return candidates[k].action, objects.index(candidates[k].object), float(scores[k])


# -- sessions ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Relearned:
    """What one change to a learner's descriptions did to its model.

    Attributes
    ----------
    learner : Learner
        The learner after the change (its new version).
    description : Description or None
        The description written (None for an undo).
    changes : tuple of WordChange
        Words whose parents changed.
    word : str or None
        The word whose table is shown (the one asked for, else the first changed word,
        else the description's first known word).
    before, after : WordTable or None
        That word's table before and after.
    seconds : float
        How long the relearning took.
    rescored : tuple, optional
        For a spoken description: each hypothesis, its recognizer probability and context score.
    """

    learner: Any
    description: Any
    changes: tuple[WordChange, ...]
    word: str | None
    before: WordTable | None
    after: WordTable | None
    seconds: float
    rescored: tuple[DescriptionCandidate, ...] = ()


@dataclass
class _Cached:
    version: int
    model: WordAffordanceModel | None


class Teacher:
    """Teaching sessions over one store: every learner's acting, describing and relearning.

    Thread-safe: writes to one learner are serialised by a lock per learner (the store's
    versioned writes guard against other processes).

    Parameters
    ----------
    store : TeachStore
    senses : RobotSenses or callable returning one, optional
        The robot's perception (made on first use when a callable: it simulates).
    run_in_world : callable, optional
        ``run_in_world(fn)`` calls ``fn(world)`` with a physics world (with a camera) and
        returns its result (the service's :class:`~langboot.service.physics.SharedWorld.run`);
        without it the session cannot act.
    on_model : callable, optional
        ``on_model(name, model)`` after every new model version (the service registers it).
    """

    def __init__(self, store, *, senses: RobotSenses | Callable[[], RobotSenses] | None = None,
                 run_in_world: Callable[[Callable[[Any], Any]], Any] | None = None,
                 on_model: Callable[[str, WordAffordanceModel | None], None] | None = None) -> None:
        self.store = store
        self._senses = senses
        self.run_in_world = run_in_world
        self.on_model = on_model
        self._locks: dict[str, threading.Lock] = {}
        self._locks_lock = threading.Lock()
        self._models: dict[str, _Cached] = {}
        self._previous: dict[str, _Cached] = {}
        self._records: dict[str, dict[int, dict[str, str]]] = {}
        self._senses_lock = threading.Lock()

    # -- learners --------------------------------------------------------------------------
    def _lock(self, name: str) -> threading.Lock:
        with self._locks_lock:
            return self._locks.setdefault(name, threading.Lock())

    @property
    def senses(self) -> RobotSenses:
        """The robot's perception (learned on first use)."""
        with self._senses_lock:
            if self._senses is None:
                self._senses = RobotSenses.learn()
            elif not isinstance(self._senses, RobotSenses):
                # On the world's thread when there is one: the exploration renders, and a GL
                # context belongs to the thread that made it.
                factory = self._senses
                self._senses = factory() if self.run_in_world is None else self.run_in_world(lambda _: factory())
            return self._senses

    def create(self, name: str, *, origin: str = "empty", model_path: str | Path | None = None,
               model: WordAffordanceModel | None = None, authors_root: str | Path | None = None, note: str = ""):
        """A new learner: ``origin`` "empty", "model" (``model_path`` or a fitted ``model``) or
        "authors" (``authors_root``).

        Returns
        -------
        Learner
        """
        if origin == "empty":
            learner = self.store.create_learner(name, origin="empty", note=note)
        elif origin == "model":
            if model is None:
                if model_path is None:
                    raise ValueError("a learner from a model needs the model file or the model")
                model = WordAffordanceModel.load(model_path)
                note = note or Path(model_path).name
            from langboot.bn.persistence import settings_to_json

            learner = self.store.create_learner(name, origin="model", note=note)
            self.store.save_model(name, version=0, model_json=json.dumps(model.to_dict()),
                                  summary={**model_summary(model), "from": note,
                                           "settings": settings_to_json(model.settings_)})
        elif origin == "authors":
            if authors_root is None:
                raise ValueError("a learner from the authors' data needs their folder")
            from langboot.store import import_learner

            learner = import_learner(self.store, authors_root, name=name)
            self._relearn_and_save(name)
            learner = self.store.learner(name)
        else:
            raise ValueError(f"origin {origin!r} is not one of empty, model, authors")
        self.model(name)
        return learner

    # -- the model -------------------------------------------------------------------------
    def training(self, name: str) -> tuple[list[dict[str, str]], list[str]]:
        """The records and texts the learner's model is learned from (one per active description)."""
        descriptions = self.store.descriptions(name)
        # Experiences never change once stored: read again only when one is new here.
        known = self._records.setdefault(name, {})
        if any(d.experience_id not in known for d in descriptions):
            known.update({e.id: dict(e.record) for e in self.store.experiences(name)})
        return [dict(known[d.experience_id]) for d in descriptions], [d.text for d in descriptions]

    def _estimator(self, name: str) -> WordAffordanceModel | None:
        """The settings a learner from a model file learns with (the file's, kept with model version 0)."""
        first = next((m for m in self.store.models(name) if m.version == 0), None)
        settings = None if first is None else first.summary.get("settings")
        if not settings:
            return None
        return WordAffordanceModel.from_params(settings)

    def _stored_model(self, name: str) -> WordAffordanceModel | None:
        mv = self.store.latest_model(name)
        if mv is None or not mv.model_json:
            return None
        where = f"the database's model of learner {name!r}, version {mv.version}"
        return WordAffordanceModel.from_dict(parse_json(mv.model_json, where))

    def model(self, name: str) -> WordAffordanceModel | None:
        """The learner's current model (None for a learner that has learned nothing)."""
        learner = self.store.learner(name)
        cached = self._models.get(name)
        if cached is not None and cached.version == learner.version:
            return cached.model
        latest = self.store.latest_model(name)
        if latest is not None and latest.version == learner.version:
            model = self._stored_model(name)
            self._remember(name, learner.version, model)
            return model
        with self._lock(name):
            return self._relearn_and_save(name)

    def _remember(self, name: str, version: int, model: WordAffordanceModel | None) -> None:
        old = self._models.get(name)
        if old is not None and old.version != version:
            self._previous[name] = old
        self._models[name] = _Cached(version, model)
        if self.on_model is not None:
            self.on_model(name, model)

    def _relearn_and_save(self, name: str) -> WordAffordanceModel | None:
        """Learn the model of the learner's current descriptions and save it under its version."""
        learner = self.store.learner(name)
        records, texts = self.training(name)
        if not texts and learner.origin == "model":
            model = self._stored_model(name)  # the file's network until the first description
        else:
            model = learn(records, texts, estimator=self._estimator(name))
            if model is not None:  # nothing described: no model to keep
                self.store.save_model(name, version=learner.version, model_json=json.dumps(model.to_dict()),
                                      summary=model_summary(model))
        self._remember(name, learner.version, model)
        return model

    # -- acting ----------------------------------------------------------------------------
    def choose(self, name: str, table: Sequence[Any], *, seed: int = 0) -> tuple[str, int, float]:
        """The trial the learner is least sure about on ``table`` (:func:`choose_trial`)."""
        records = [e.record for e in self.store.experiences(name)]
        rng = np.random.default_rng([seed, len(records)])
        return choose_trial(records, table, rng)

    def act(self, name: str, table: Sequence[Any], *, action: str | None = None, target: int | None = None,
            seed: int = 0):
        """Carry out an action and store it as the learner's next experience.

        ``action`` and ``target`` None: the robot chooses (:meth:`choose`).

        Returns
        -------
        Experience
        """
        if self.run_in_world is None:
            raise RuntimeError("this teaching session has no physics world to act in")
        self.store.learner(name)  # unknown learner: fail before acting
        if (action is None) != (target is None):
            raise ValueError("give both the action and the object, or neither (the robot chooses)")
        if action is None or target is None:
            action, target, _ = self.choose(name, table, seed=seed)
        senses = self.senses
        n = len(self.store.experiences(name))
        rng = np.random.default_rng([seed, n])
        act_action, act_target = action, target
        done: Performed = self.run_in_world(lambda world: perform(world, senses, table, act_action, act_target, rng))
        return self.store.add_experience(
            name, action=done.action, object=done.object, record=done.record, truth=done.truth, event=done.event,
            params=done.params, descriptors=done.descriptors, stills=[done.still], clip=done.clip,
            clip_type="image/gif")

    # -- describing ------------------------------------------------------------------------
    def _after_write(self, name: str, before: WordAffordanceModel | None, description, word: str | None,
                     started: float, rescored=()) -> Relearned:
        model = self._relearn_and_save(name)
        seconds = time.perf_counter() - started
        changes = model_changes(before, model)
        if word is None:
            # The first word that gained or lost a parent, else the description's first linked
            # word, else its first known word.
            linked = [c.word for c in changes if c.after or c.before]
            said = [] if description is None or model is None else \
                [w for w in tokenize(description.text) if w in model.schema_.word_names]
            with_parents = [w for w in said if model is not None and model.structure_.parents_of(w)]
            word = next(iter(linked + with_parents + said + [c.word for c in changes]), None)
        return Relearned(self.store.learner(name), description, changes, word,
                         word_table(before, word) if word else None, word_table(model, word) if word else None,
                         seconds, tuple(rescored))

    def describe(self, name: str, experience_id: int, text: str, *, expected_version: int | None = None,
                 request_id: str | None = None, word: str | None = None) -> Relearned:
        """Store a typed description of an experience and relearn.

        A retry with the same ``request_id`` returns the stored description and relearns
        nothing new. ``expected_version`` that is not the learner's raises the store's
        StaleVersionError.
        """
        with self._lock(name):
            before = self.model(name)
            started = time.perf_counter()
            d = self.store.add_description(name, experience_id, text=text, source="typed",
                                           expected_version=expected_version, request_id=request_id)
            return self._after_write(name, before, d, word, started)

    def choose_hypothesis(self, name: str, experience_id: int,
                          nbest: Sequence[tuple[str, float]]) -> tuple[str, tuple[DescriptionCandidate, ...]]:
        """The hypothesis of the N-best list the learner's current model finds likeliest for
        the experience's object (paper eq. 3, :func:`langboot.tasks.rescore`), and every
        hypothesis (:class:`DescriptionCandidate`: text, recognizer p, score). Without a
        model, or when no hypothesis has a word the model knows, the recognizer's first."""
        if not nbest:
            raise ValueError("the recognizer heard nothing: no hypothesis to describe with")
        model = self.model(name)
        exp = self.store.experience(name, experience_id)
        if model is not None:
            from langboot.tasks import TableObject, rescore

            obj = TableObject.from_mapping({n: exp.record[n] for n in OBJECT_FEATURES}, OBJECT_FEATURES)
            result = rescore(model, [obj], list(nbest))
            scored = tuple(DescriptionCandidate(h.hypothesis.text, h.hypothesis.probability, h.score)
                           for h in result.hypotheses)
            best = result.best_by_score
            if best is not None and best.score > 0:
                return best.hypothesis.text, scored
            return nbest[0][0], scored
        return nbest[0][0], tuple(DescriptionCandidate(t, p, 0.0) for t, p in nbest)

    def describe_spoken(self, name: str, experience_id: int, nbest: Sequence[tuple[str, float]], *,
                        audio: bytes | None = None, audio_type: str | None = None,
                        expected_version: int | None = None, request_id: str | None = None,
                        word: str | None = None) -> Relearned:
        """Store a spoken description (the chosen hypothesis, the N-best list, the audio) and relearn."""
        with self._lock(name):
            before = self.model(name)
            text, scored = self.choose_hypothesis(name, experience_id, nbest)
            started = time.perf_counter()
            d = self.store.add_description(name, experience_id, text=text, source="spoken", audio=audio,
                                           audio_type=audio_type, nbest=list(nbest),
                                           expected_version=expected_version, request_id=request_id)
            return self._after_write(name, before, d, word, started, scored)

    def undo(self, name: str, *, expected_version: int | None = None) -> Relearned:
        """Undo the learner's newest description and relearn."""
        with self._lock(name):
            before = self.model(name)
            started = time.perf_counter()
            d = self.store.undo_last(name, expected_version=expected_version)
            return self._after_write(name, before, d, None, started)

    def correct(self, name: str, description_id: int, text: str, *, expected_version: int | None = None,
                word: str | None = None) -> Relearned:
        """Replace a (misheard) description's text and relearn."""
        with self._lock(name):
            before = self.model(name)
            started = time.perf_counter()
            d = self.store.correct(name, description_id, text, expected_version=expected_version)
            return self._after_write(name, before, d, word, started)

    def diff(self, name: str, word: str) -> dict:
        """A word's table in the learner's current model and in the one before its last change
        (``before`` None when this process has not seen an earlier version)."""
        now = self.model(name)
        learner = self.store.learner(name)
        prev = self._previous.get(name)
        a = word_table(prev.model, word) if prev is not None else None
        b = word_table(now, word)
        return {"word": word, "since": None if prev is None else prev.version, "version": learner.version,
                "before": to_jsonable(a), "after": to_jsonable(b)}




def witnessed_record(truth: Mapping[str, str], event: str) -> dict[str, str]:
    """What a person who watched an experience's clip saw happen, as a record the
    describer can put in words (:func:`langboot.experiments.physics.describing_record` of
    the simulator's truth and the event's concept). For simulated teachers (tests,
    benchmarks): the robot never learns from the truth itself."""
    from langboot.experiments.physics import describing_record
    from langboot.world.physics.outcome import EVENT_CONCEPT

    concept = EVENT_CONCEPT[event]
    if concept is None:  # a touch that pushed the object
        concept = "rolls" if truth["Shape"] == "circle" else "slides"
    return describing_record(truth, concept)


__all__ = [
    "ACTIONS", "EFFECT_NODES", "Performed", "Relearned", "RobotSenses", "Teacher", "WordChange", "WordTable",
    "choose_trial", "descriptions_schema", "learn", "linked_words", "model_changes", "model_summary", "perform",
    "vocabulary_of", "witnessed_record", "word_table",
]
