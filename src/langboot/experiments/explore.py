"""Active exploration in the physics world, and its learning curve against random actions.

:func:`explore_physics` is the loop of ``langboot explore``: the robot starts from a
few random experiments (the same for every strategy with the same seed), fits its
affordance network (:class:`langboot.tasks.explore.AffordanceBelief`), scores every
action on every object kind (:mod:`langboot.tasks.explore`), executes the best in
MuJoCo (:func:`langboot.experiments.physics.run_one`, camera off: the world's true
readings, so nothing here depends on vision), adds what happened to its experience,
refits and repeats.

:func:`effect_error` measures how close the model's predictions are to the measured
effect statistics (:data:`langboot.experiments.physics.STATISTICS_FILE`, 30 episodes
per action, shape and size, every colour in turn): for each of the 18 cells
(action, shape, size), the model's P(Effect | action, shape, size), the mean over the
four colours of its P(Effect | action, colour, shape, size) (effect readings
marginalised by the network), against the measured P(concept | action, shape, size);
the distance of a cell is the total variation ``0.5 * sum |p - q|``, averaged over the
cells. The measured table is itself an estimate from 30 episodes per cell, so even a
perfect model stays a few hundredths away from it.

:func:`explore_curve` runs the strategies with the same seeds and records that distance
after every ``every`` experiences, with how many falls (the rare grasp that lifts an
object and drops it) the robot has seen and the model's P(falls | grasp, box, medium),
the only cell where falls happen (10% in the measured table).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from langboot.bn.model import WordAffordanceModel
from langboot.bn.scores import SCORES
from langboot.experiments.physics import ACTIONS, PhysicsExperiments, PhysicsSettings
from langboot.tasks.explore import EFFECT_NODE, STRATEGIES, AffordanceBelief, Trial, choose, trials
from langboot.tasks.objects import TableObject
from langboot.world.physics.objects import ALL_OBJECTS, PhysicalObject

Progress = Callable[[int, int], None]

#: The rare effect the curve follows, and the event that brings it.
RARE_CONCEPT = "falls"
RARE_EVENT = "drop"


@dataclass(frozen=True)
class ExploreSettings:
    """What an exploration run depends on.

    Parameters
    ----------
    n_experiments : int
        Experiments in all, the initial random ones included.
    seed : int
    strategy : {"info", "entropy", "random"}
        See :mod:`langboot.tasks.explore`.
    n_initial : int
        Experiments chosen uniformly at random before the strategy takes over (the same
        ones, with the same outcomes, for every strategy with the same seed).
    objects : tuple of str
        The object kinds the robot may choose (``str(PhysicalObject)``); default all 24.
    structure_score : {"bdeu", "bic", "k2"}
        The K2 structure score of the robot's network. Default BDeu (ESS 1), the Bayesian
        score that matches the BDeu CPT posteriors the information gain is computed from;
        the paper's BIC leaves the effect node with a single parent at these sizes (see
        docs/explore.md).
    noise : float
        The world's perturbations (1: the default world).
    scene : str or None
        An MJCF scene file (default: langboot's own).
    """

    n_experiments: int = 150
    seed: int = 0
    strategy: str = "info"
    n_initial: int = 6
    objects: tuple[str, ...] = field(default_factory=lambda: tuple(str(o) for o in ALL_OBJECTS))
    structure_score: str = "bdeu"
    noise: float = 1.0
    scene: str | None = None

    def __post_init__(self) -> None:
        for name in ("n_experiments", "n_initial", "seed"):
            v = getattr(self, name)
            low = 1 if name == "n_experiments" else 0
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ValueError(f"the parameter {name} of ExploreSettings must be an integer >= {low}; "
                                 f"got {v!r} instead")
        if self.strategy not in STRATEGIES:
            raise ValueError(f"the parameter strategy of ExploreSettings must be one of {', '.join(STRATEGIES)}; "
                             f"got {self.strategy!r} instead")
        if self.strategy != "random" and self.n_initial < 1:
            raise ValueError("the parameter n_initial of ExploreSettings must be >= 1 for a model-based strategy "
                             "(the model needs some experience to fit)")
        if self.structure_score not in SCORES:
            raise ValueError(f"the parameter structure_score of ExploreSettings must be one of {', '.join(SCORES)}; "
                             f"got {self.structure_score!r} instead")
        if len(self.objects) == 0:
            raise ValueError("the parameter objects of ExploreSettings must name at least one object; got none")
        object.__setattr__(self, "objects", tuple(str(PhysicalObject.parse(o)) for o in self.objects))

    def kinds(self) -> tuple[PhysicalObject, ...]:
        """The object kinds, parsed."""
        return tuple(PhysicalObject.parse(o) for o in self.objects)

    def estimator(self) -> WordAffordanceModel:
        """The (unfitted) network estimator the robot refits after every experiment."""
        return WordAffordanceModel(structure_score=self.structure_score)


@dataclass(frozen=True)
class ExploredExperiment:
    """One experiment of an exploration run, as its JSON lists it (:attr:`ExploreRun.experiment_rows`)."""

    id: str
    action: str
    object: str
    chosen_by: str
    score: float | None
    tied: int
    event: str
    effect: str


@dataclass(frozen=True, eq=False)
class ExploreRun:
    """The experience an exploration gathered, in order.

    Attributes
    ----------
    settings : ExploreSettings
    trials : tuple of Trial
        What the robot did in each experiment.
    records : tuple of dict
        The 8 affordance nodes' true values and the :data:`EFFECT_NODE` of each experiment.
    events : tuple of str
        What happened (:mod:`langboot.world.physics.outcome`).
    chosen_by : tuple of str
        ``"initial"`` for the random start, else the strategy.
    scores : tuple of float or None
        The chosen trial's score (None for the initial ones).
    n_tied : tuple of int
        How many candidates shared the best score (0 for the initial ones).
    measures : dict of name -> ndarray of shape (n,)
    params : tuple of dict
        Each action's drawn parameters.
    """

    # JSON: what the robot chose and what happened, one row per experiment.
    __json_properties__ = ("strategy", "seed", "n_initial", ("experiments", "experiment_rows"))

    settings: ExploreSettings = field(metadata={"json": False})
    trials: tuple[Trial, ...] = field(metadata={"json": False})
    records: tuple[Mapping[str, str], ...] = field(metadata={"json": False})
    events: tuple[str, ...] = field(metadata={"json": False})
    chosen_by: tuple[str, ...] = field(metadata={"json": False})
    scores: tuple[float | None, ...] = field(metadata={"json": False})
    n_tied: tuple[int, ...] = field(metadata={"json": False})
    measures: Mapping[str, np.ndarray] = field(metadata={"json": False})
    params: tuple[Mapping[str, float], ...] = field(metadata={"json": False})

    @property
    def strategy(self) -> str:
        """The settings' strategy."""
        return self.settings.strategy

    @property
    def seed(self) -> int:
        """The settings' seed."""
        return self.settings.seed

    @property
    def n_initial(self) -> int:
        """The settings' number of initial random experiments."""
        return self.settings.n_initial

    @property
    def experiment_rows(self) -> tuple[ExploredExperiment, ...]:
        """Each experiment: its id, the trial, why it was chosen, its score and ties, what happened."""
        return tuple(
            ExploredExperiment(str(i + 1), t.action, str(t.object), by, sc, nt, ev, r[EFFECT_NODE])
            for i, (t, r, ev, by, sc, nt) in enumerate(zip(self.trials, self.records, self.events, self.chosen_by,
                                                           self.scores, self.n_tied, strict=True)))

    def __len__(self) -> int:
        return len(self.trials)

    @property
    def concepts(self) -> tuple[str, ...]:
        """The effect concept of each experiment."""
        return tuple(r[EFFECT_NODE] for r in self.records)

    def physics_experiments(self) -> PhysicsExperiments:
        """The run as :class:`~langboot.experiments.physics.PhysicsExperiments` (camera off), to be
        written in the authors' layout like ``langboot world simulate --engine physics``.

        Its ``settings`` describe the world (seed, noise, objects, no camera); which object
        and action each experiment had is this run's, not ``PhysicsSettings``' random plan.
        """
        s = self.settings
        truth = tuple({k: v for k, v in r.items() if k != EFFECT_NODE} for r in self.records)
        return PhysicsExperiments(
            settings=PhysicsSettings(n_experiments=len(self), seed=s.seed, camera=False, noise=s.noise,
                                     objects=s.objects, scene=s.scene),
            ids=tuple(str(i + 1) for i in range(len(self))), truth=truth, events=self.events,
            concepts=self.concepts, measures=self.measures, descriptors=None, params=self.params)



def _table_object(obj: PhysicalObject) -> TableObject:
    return TableObject.from_mapping(obj.features())


def explore_physics(settings: ExploreSettings | None = None, *, progress: Progress | None = None) -> ExploreRun:
    """Run an exploration (module docstring).

    Random numbers: the seed's :class:`numpy.random.SeedSequence` gives one stream for
    the initial trials, one for the strategy's tie breaks (and the random strategy's
    choices) and one seed per experiment for the world, by position; so with one seed
    every strategy starts with the same experiments and outcomes.

    Parameters
    ----------
    settings : ExploreSettings, optional
    progress : callable(done, total), optional
    """
    from langboot.experiments.physics import _world, run_one

    settings = ExploreSettings() if settings is None else settings
    kinds = settings.kinds()
    candidates = trials([_table_object(o) for o in kinds], ACTIONS)
    kind_of = {str(_table_object(o)): o for o in kinds}
    initial_seq, choose_seq, world_seq = np.random.SeedSequence(settings.seed).spawn(3)
    initial_rng, choose_rng = np.random.default_rng(initial_seq), np.random.default_rng(choose_seq)
    episode_seqs = world_seq.spawn(settings.n_experiments)
    world = _world(settings.scene, False, settings.noise)
    estimator = settings.estimator()
    done: list[Trial] = []
    records: list[dict[str, str]] = []
    events: list[str] = []
    by: list[str] = []
    scores: list[float | None] = []
    tied: list[int] = []
    params: list[dict[str, float]] = []
    meas: dict[str, list[float]] = {k: [] for k in ("travel", "rise", "end_rise", "object_speed", "relative_speed",
                                                    "hand_speed", "contact")}
    for i in range(settings.n_experiments):
        if i < settings.n_initial:
            trial = candidates[int(initial_rng.integers(len(candidates)))]
            by.append("initial")
            scores.append(None)
            tied.append(0)
        else:
            if settings.strategy == "random":
                s = np.zeros(len(candidates))
            else:
                s = AffordanceBelief.fit(records, estimator=estimator).scores(candidates, settings.strategy)
            k = choose(s, choose_rng)
            trial = candidates[k]
            by.append(settings.strategy)
            scores.append(float(s[k]))
            tied.append(int(np.sum(s >= s[k] - 1e-9 * max(abs(s[k]), 1e-300))))
        ep, out, _ = run_one(world, trial.action, kind_of[str(trial.object)], np.random.default_rng(episode_seqs[i]))
        done.append(trial)
        records.append({"Action": trial.action, **dict(trial.object.features), **out.readings,
                        EFFECT_NODE: out.concept})
        events.append(out.event)
        params.append(dict(ep.params))
        for name in meas:
            meas[name].append(getattr(out, name))
        if progress:
            progress(i + 1, settings.n_experiments)
    return ExploreRun(settings=settings, trials=tuple(done), records=tuple(records), events=tuple(events),
                      chosen_by=tuple(by), scores=tuple(scores), n_tied=tuple(tied),
                      measures={k: np.asarray(v) for k, v in meas.items()}, params=tuple(params))


def measured_concepts(statistics: Mapping | None = None) -> dict[tuple[str, str, str], dict[str, float]]:
    """The measured P(concept | action, shape, size) per cell (default: the shipped table)."""

    from langboot.experiments.physics import STATISTICS_FILE

    if statistics is None:
        from langboot._io import read_input_json

        statistics = read_input_json(STATISTICS_FILE, what="effect statistics")
    out = {}
    for key, cell in statistics["cells"].items():
        a, s, z = key.split("/")
        out[(a, s, z)] = dict(cell["concepts"])
    return out


def effect_error(belief: AffordanceBelief, measured: Mapping[tuple[str, str, str], Mapping[str, float]],
                 colors: Sequence[str] | None = None) -> dict:
    """How far the model's effect predictions are from the measured ones (module docstring).

    Parameters
    ----------
    belief : AffordanceBelief
    measured : mapping (action, shape, size) -> {concept: probability}
        E.g. :func:`measured_concepts`.
    colors : sequence of str, optional
        The colours to average over (default: all; the measured table used each in turn).

    Returns
    -------
    dict
        ``{"mean_tv": float, "cells": {"action/shape/size": tv}, "predicted":
        {"action/shape/size": {concept: p}}}``.
    """
    cells, predicted = {}, {}
    avg = {} if colors is None else {"Color": tuple(colors)}
    for (a, s, z), q in measured.items():
        p = belief.effect_distribution(a, {"Shape": s, "Size": z}, avg)
        keys = set(p) | set(q)
        unknown = set(q) - set(p)
        if unknown:
            raise ValueError(f"the measured cell {a}/{s}/{z} has concepts the model does not know: {sorted(unknown)}")
        cells[f"{a}/{s}/{z}"] = 0.5 * sum(abs(p.get(c, 0.0) - q.get(c, 0.0)) for c in keys)
        predicted[f"{a}/{s}/{z}"] = p
    return {"mean_tv": float(np.mean(list(cells.values()))), "cells": cells, "predicted": predicted}


def curve_points(n_experiments: int, every: int, n_initial: int) -> list[int]:
    """The experience sizes at which the curve is measured: every ``every`` from the
    first multiple not below ``n_initial``, and ``n_experiments``."""
    if every < 1:
        raise ValueError(f"the parameter every must be >= 1; got {every!r}")
    start = max(every, -(-max(n_initial, 1) // every) * every)
    pts = list(range(start, n_experiments + 1, every))
    if not pts or pts[-1] != n_experiments:
        pts.append(n_experiments)
    return pts


def run_curve(run: ExploreRun, points: Sequence[int], measured: Mapping | None = None, *,
              structure_score: str | None = None) -> list[dict]:
    """The distance to the measured statistics after each of ``points`` experiences of ``run``,
    with the run's structure score (or ``structure_score``: e.g. the random run's experience judged by
    another model; the random choices do not depend on the model)."""
    measured = measured_concepts() if measured is None else measured
    score = run.settings.structure_score if structure_score is None else structure_score
    estimator = WordAffordanceModel(structure_score=score)
    out = []
    for n in points:
        belief = AffordanceBelief.fit(run.records[:n], estimator=estimator)
        err = effect_error(belief, measured)
        rare_cell = err["predicted"].get("grasp/box/medium", {})
        out.append({
            "strategy": run.settings.strategy, "structure_score": score, "seed": run.settings.seed, "n": n,
            "mean_tv": err["mean_tv"],
            "falls_seen": sum(e == RARE_EVENT for e in run.events[:n]),
            "falls_p_grasp_box_medium": rare_cell.get(RARE_CONCEPT),
            "effect_parents": list(belief.model.structure_.parents_of(EFFECT_NODE)),
        })
    return out


def explore_curve(
    *, seeds: Sequence[int] = (0, 1, 2), strategies: Sequence[str] = ("info", "random"), n_experiments: int = 150,
    every: int = 10, n_initial: int = 6, objects: Sequence[str] | None = None,
    structure_score: str = "bdeu",
    random_also: Sequence[str] = (), progress: Progress | None = None,
) -> dict:
    """Learning curves of several strategies with the same seeds (module docstring).

    Parameters
    ----------
    seeds, strategies : sequences
        Every strategy runs once per seed.
    n_experiments, every, n_initial, objects, structure_score
        As :class:`ExploreSettings` and :func:`curve_points`.
    random_also : sequence of str
        Structure scores under which the random runs' experience is judged too (free:
        random choices do not depend on the model), e.g. ``("bic",)`` for the paper's score.
    progress : callable(done, total), optional

    Returns
    -------
    dict
        ``{"rows": [...], "summary": [...], "settings": {...}, "choices": [...]}``: one row per
        strategy, structure score, seed and size (:func:`run_curve`); the summary averages them
        over the seeds per strategy, structure score and size (mean TV, its min and max over seeds, mean falls
        seen, mean P(falls | grasp, box, medium)); the choices count each run's experiments
        per action, shape and size.
    """
    measured = measured_concepts()
    pts = curve_points(n_experiments, every, n_initial)
    rows: list[dict] = []
    runs: list[ExploreRun] = []
    total = len(seeds) * len(strategies) * n_experiments
    done = 0
    for seed in seeds:
        for strategy in strategies:
            settings = ExploreSettings(n_experiments=n_experiments, seed=seed, strategy=strategy,
                                       n_initial=n_initial, structure_score=structure_score)
            if objects is not None:
                settings = dataclasses.replace(settings, objects=tuple(objects))
            run = explore_physics(settings, progress=None if progress is None else _offset(progress, done, total))
            done += n_experiments
            runs.append(run)
            rows += run_curve(run, pts, measured)
            if strategy == "random":
                for other in random_also:
                    rows += run_curve(run, pts, measured, structure_score=other)
    summary = []
    for strategy, sc in dict.fromkeys((r["strategy"], r["structure_score"]) for r in rows):
        for n in pts:
            sel = [r for r in rows if r["strategy"] == strategy and r["structure_score"] == sc and r["n"] == n]
            tv = [r["mean_tv"] for r in sel]
            summary.append({"strategy": strategy, "structure_score": sc, "n": n, "mean_tv": float(np.mean(tv)),
                            "min_tv": min(tv), "max_tv": max(tv),
                            "falls_seen": float(np.mean([r["falls_seen"] for r in sel])),
                            "falls_p": float(np.mean([r["falls_p_grasp_box_medium"] for r in sel]))})
    return {"settings": {"seeds": list(seeds), "strategies": list(strategies), "n_experiments": n_experiments,
                         "every": every, "n_initial": n_initial, "structure_score": structure_score,
                         "random_also": list(random_also)}, "rows": rows, "summary": summary,
            "choices": [{"strategy": r.settings.strategy, "seed": r.settings.seed,
                         "cells": _cell_counts(r)} for r in runs]}


def _offset(progress: Progress, base: int, total: int) -> Progress:
    """A run's progress as part of the whole curve's."""
    return lambda d, _n: progress(base + d, total)


def _cell_counts(run: ExploreRun) -> dict[str, int]:
    """How many experiments the run spent on each action/shape/size."""
    out: dict[str, int] = {}
    for t in run.trials:
        key = f"{t.action}/{t.object.value('Shape')}/{t.object.value('Size')}"
        out[key] = out.get(key, 0) + 1
    return dict(sorted(out.items()))
