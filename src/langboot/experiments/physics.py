"""Physics experiments end to end: MuJoCo world -> vision -> X-means -> the authors' layout.

:func:`simulate_physics` runs manipulation experiments in the MuJoCo world
(:mod:`langboot.world.physics`): the experimenter puts one object on the table, the
robot grasps, taps or touches it, its camera, joints and touch sensors record what
happened, and its vision (:mod:`langboot.perception.vision`) turns that into the
paper's continuous descriptors. The simulator's true state gives, apart, the world's
truth (:mod:`langboot.world.physics.outcome`). Runs are cached on disk by their
settings (JSON; a run with the same settings is read back instead of simulated).

:func:`perceive_physics` clusters the descriptors with the existing X-means perception
(:func:`langboot.perception.perceive`). The clusters are *named* (what the authors did
by hand) with nominal descriptors: the paints' hues for colour, an ideal disc and
square for shape; for the ordered nodes (size, speeds, contact) clusters are named in
the order of their descriptors, against evenly spaced quantiles of the data
(:class:`PhysicsNaming`). Naming never sees the truth.

:func:`effect_statistics` measures P(event | action, shape, size) from many episodes;
:func:`physics_rules` turns such a table into :class:`~langboot.world.WorldRules`, so the
built-in instructions get their ground truth (which effects are possible on which
objects) from measured physics instead of the symbolic world's rules.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from langboot import __version__
from langboot._io import read_input_bytes, read_input_json, write_text_atomic
from langboot.data import Experiments, Schema
from langboot.data.descriptors import PERCEIVED_NODES, Descriptors
from langboot.world.physics.objects import ALL_OBJECTS, PhysicalObject

ACTIONS = ("grasp", "tap", "touch")
#: How often the experimenter has the robot grasp, tap or touch (as in the symbolic world).
ACTION_PROBABILITIES = (0.42, 0.42, 0.16)
#: Events of the outcome, and the symbolic world's event that has the same effect concept.
EVENT_TO_RULE_EVENT = {"lift": "lift", "drop": "drop", "miss": "miss", "roll": "roll", "slide": "slide",
                       "stay": "stay", "rest": "rest", "moved": "rest"}
CACHE_VERSION = 1

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class PhysicsSettings:
    """What a run of physics experiments depends on (its cache key).

    Parameters
    ----------
    n_experiments : int
    seed : int
    camera : bool
        Render the camera and compute the visual descriptors (needed for perception).
    noise : float
        Scales every random perturbation of the world (1: the default world).
    objects : tuple of str
        The object kinds the experimenter chooses from (uniformly), as ``str(obj)``;
        default: all 24.
    scene : str or None
        An MJCF scene file (default: langboot's own).
    """

    n_experiments: int = 254
    seed: int = 0
    camera: bool = True
    noise: float = 1.0
    objects: tuple[str, ...] = field(default_factory=lambda: tuple(str(o) for o in ALL_OBJECTS))
    scene: str | None = None

    def __post_init__(self) -> None:
        if isinstance(self.n_experiments, bool) or not isinstance(self.n_experiments, int) or self.n_experiments < 1:
            raise ValueError(f"the parameter n_experiments of PhysicsSettings must be a positive integer; "
                             f"got {self.n_experiments!r} instead")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"the parameter seed of PhysicsSettings must be a non-negative integer; "
                             f"got {self.seed!r} instead")
        if len(self.objects) == 0:
            from langboot.world.physics.errors import SceneError

            raise SceneError("the parameter objects of PhysicsSettings must name at least one object; got none")
        object.__setattr__(self, "objects", tuple(str(PhysicalObject.parse(o)) for o in self.objects))

    def kinds(self) -> tuple[PhysicalObject, ...]:
        """The object kinds of the world, parsed."""
        return tuple(PhysicalObject.parse(o) for o in self.objects)

    def key(self) -> str:
        """A digest of the settings, the scene file's content, the source of the code that
        simulates and perceives (so a changed world is never read from an old cache) and
        langboot's version."""
        import langboot.perception.vision as vision
        import langboot.world.physics as physics_pkg
        from langboot.world.physics.scene import DEFAULT_SCENE

        scene = Path(self.scene) if self.scene else DEFAULT_SCENE
        h = hashlib.sha256(json.dumps(asdict(self), sort_keys=True).encode())
        h.update(read_input_bytes(scene, what="scene file") if os.path.lexists(scene) else b"missing")
        for src in sorted(Path(physics_pkg.__file__).parent.glob("*.py")) + [Path(vision.__file__), Path(__file__)]:
            h.update(read_input_bytes(src, what="source file"))
        h.update(f"{__version__}/{CACHE_VERSION}".encode())
        return h.hexdigest()[:16]


@dataclass(frozen=True, eq=False)
class PhysicsExperiments:
    """A run of physics experiments.

    Attributes
    ----------
    settings : PhysicsSettings
    ids : tuple of str
    truth : tuple of dict
        True values of the 8 affordance nodes per experiment (the outcome's readings).
    events, concepts : tuple of str
        What really happened (:mod:`langboot.world.physics.outcome`).
    measures : dict of name -> ndarray of shape (n,)
        The outcomes' physical measures (travel, rise, speeds, contact).
    descriptors : Descriptors or None
        The robot's visual/tactile descriptors (None without camera).
    params : tuple of dict
        Each action's drawn parameters.
    """

    settings: PhysicsSettings
    ids: tuple[str, ...]
    truth: tuple[Mapping[str, str], ...]
    events: tuple[str, ...]
    concepts: tuple[str, ...]
    measures: Mapping[str, np.ndarray]
    descriptors: Descriptors | None
    params: tuple[Mapping[str, float], ...]

    def __len__(self) -> int:
        return len(self.ids)

    @property
    def actions(self) -> tuple[str, ...]:
        """The action of each experiment, in order."""
        return tuple(r["Action"] for r in self.truth)

    def experiments(self, records: Sequence[Mapping[str, str]] | None = None,
                    schema: Schema | None = None) -> Experiments:
        """The experiments in the authors' ``affdata.txt`` layout (true or given records)."""
        from langboot.world.simulator import records_experiments

        return records_experiments(self.ids, self.truth if records is None else records, schema)

    # -- JSON (the cache) -------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-ready cache content (format and langboot versions, settings, results)."""
        return {
            "format_version": CACHE_VERSION, "langboot_version": __version__, "settings": asdict(self.settings),
            "ids": list(self.ids), "truth": [dict(r) for r in self.truth], "events": list(self.events),
            "concepts": list(self.concepts), "measures": {k: v.tolist() for k, v in self.measures.items()},
            "descriptors": None if self.descriptors is None else {
                n: self.descriptors[n].tolist() for n in PERCEIVED_NODES},
            "params": [dict(p) for p in self.params],
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> PhysicsExperiments:
        """The experiments of :meth:`to_dict`.

        Raises
        ------
        ValueError
            For another cache ``format_version``.
        """
        if d.get("format_version") != CACHE_VERSION:
            raise ValueError(f"unknown physics cache format_version {d.get('format_version')!r}")
        s = dict(d["settings"])
        s["objects"] = tuple(s["objects"])
        desc = d["descriptors"]
        return cls(
            settings=PhysicsSettings(**s), ids=tuple(d["ids"]), truth=tuple(d["truth"]), events=tuple(d["events"]),
            concepts=tuple(d["concepts"]), measures={k: np.asarray(v, dtype=float) for k, v in d["measures"].items()},
            descriptors=None if desc is None else Descriptors(
                {n: np.asarray(desc[n], dtype=float).reshape(len(d["ids"]), -1) for n in PERCEIVED_NODES}),
            params=tuple(d["params"]),
        )


# -- one experiment (also run in worker processes) -----------------------------------------
_WORLDS: dict = {}


def _world(scene: str | None, camera: bool, noise: float):
    from langboot.world.physics.world import PhysicsWorld

    key = (scene, camera, noise)
    if key not in _WORLDS:
        _WORLDS[key] = PhysicsWorld(scene, camera=camera, noise=noise)
    return _WORLDS[key]


def run_one(world, action: str, obj: PhysicalObject, rng: np.random.Generator, *, video: bool = False):
    """One experiment: put ``obj`` near the table centre, act, perceive. Returns
    (episode, outcome, descriptors or None)."""
    from langboot.world.physics.world import CENTRE, Placement

    n = world.noise
    place = Placement(obj, x=CENTRE[0] + rng.normal(0.0, 0.025 * n), y=CENTRE[1] + rng.normal(0.0, 0.025 * n),
                      yaw=float(rng.normal(0.0, 0.25 * n)))  # people set a box roughly square to them
    return run_one_on_table(world, action, [place], 0, rng, video=video)


def run_one_on_table(world, action: str, placements, target: int, rng: np.random.Generator, *,
                     video: bool = False, strict: bool = True, effects_only: bool = False, colour: bool = True):
    """Execute ``action`` on ``placements[target]``; returns (episode, outcome, descriptors
    or None without camera). With ``strict=False`` an object the camera cannot see (hidden
    behind another) gives None descriptors instead of a VisionError; with ``effects_only``
    the descriptors are the effect nodes' only (:func:`perceive_episode`), and with
    ``colour=False`` (only with ``effects_only``) no colour still is taken
    (:meth:`~langboot.world.physics.world.PhysicsWorld.run`; the same episode)."""
    from langboot.world.physics.outcome import outcome

    if not colour and not effects_only:
        raise ValueError("the object's descriptors need the colour still: colour=False goes with effects_only=True")
    ep = world.run(action, list(placements), target, rng=rng, video=video, colour=colour)
    out = outcome(ep)
    return ep, out, perceive_episode(ep, strict=strict, effects_only=effects_only) if world.camera else None


def perceive_episode(episode, *, strict: bool = True, effects_only: bool = False):
    """The robot's descriptors of one episode (:func:`langboot.perception.vision.describe`,
    the embodied layout): only what its camera (colour, masks, depth), its joints and its
    touch sensors recorded, never the simulator's state. With ``strict=False`` an object
    the camera cannot see gives None instead of a VisionError; with ``effects_only`` only
    the effect nodes' descriptors (what perceiving the effect needs)."""
    from langboot.perception.vision import Camera, VisionError, describe

    ep = episode
    try:
        return describe(ep.still_image, ep.still_mask, ep.masks, ep.hand_pixels, ep.touch, ep.touch_dt,
                        depth=ep.still_depth, focal_length=ep.still_focal, track_depth=ep.track_depth,
                        camera=Camera(ep.camera_position, ep.camera_rotation, ep.track_focal),
                        frame_every=int(round(ep.frame_dt / ep.touch_dt)), effects_only=effects_only)
    except VisionError:
        if strict:
            raise
        return None


def _run_chunk(settings: PhysicsSettings, jobs: list[tuple[int, str, int, np.random.SeedSequence]]) -> list:
    world = _world(settings.scene, settings.camera, settings.noise)
    kinds = settings.kinds()
    rows = []
    for i, action, k, seq in jobs:
        ep, out, desc = run_one(world, action, kinds[k], np.random.default_rng(seq))
        rows.append((i, action, k, out, desc, ep.params))
    return rows


def _plan(settings: PhysicsSettings) -> list[tuple[int, str, int, np.random.SeedSequence]]:
    """Which object and action each experiment has, and its own seed (independent of how
    the run is split among processes)."""
    root = np.random.SeedSequence(settings.seed)
    choose_seq, *seqs = root.spawn(settings.n_experiments + 1)
    rng = np.random.default_rng(choose_seq)
    kinds = settings.kinds()
    out = []
    for i in range(settings.n_experiments):
        k = int(rng.integers(len(kinds)))
        a = ACTIONS[int(rng.choice(3, p=ACTION_PROBABILITIES))]
        out.append((i, a, k, seqs[i]))
    return out


def simulate_physics(
    settings: PhysicsSettings | None = None,
    *,
    cache_dir: str | Path | None = None,
    n_jobs: int | None = 1,
    progress: Progress | None = None,
) -> PhysicsExperiments:
    """Run (or read from the cache) the physics experiments of ``settings``.

    Parameters
    ----------
    settings : PhysicsSettings, optional
    cache_dir : path-like, optional
        Folder of cached runs (``physics-<key>.json``); None: no cache.
    n_jobs : int or None
        Worker processes, joblib's convention (:mod:`langboot._parallel`: -1 = all cores,
        1 = none, None = the caller's ``joblib.parallel_config``). Results do not depend on it.
    progress : callable(done, total), optional
    """
    from langboot._parallel import check_n_jobs

    n_jobs = check_n_jobs(n_jobs, "simulate_physics")
    settings = PhysicsSettings() if settings is None else settings
    cache = None if cache_dir is None else Path(cache_dir) / f"physics-{settings.key()}.json"
    if cache is not None and os.path.lexists(cache):
        try:  # hardened reader: a FIFO, a huge or deeply nested file is an entry simulated again
            result = PhysicsExperiments.from_dict(read_input_json(cache, what="physics cache"))
        except (ValueError, KeyError, TypeError, AttributeError):
            result = None  # a stale or damaged cache entry is simulated again
        if result is not None:
            if progress:
                progress(len(result), len(result))
            return result
    jobs = _plan(settings)
    total = len(jobs)
    size = 8
    chunks = [jobs[i:i + size] for i in range(0, total, size)]
    rows: list = []
    from langboot._parallel import effective_workers

    if effective_workers(n_jobs) == 1 or len(chunks) == 1:
        for c in chunks:
            rows += _run_chunk(settings, c)
            if progress:
                progress(len(rows), total)
    else:
        from langboot._parallel import Parallel, delayed

        par = Parallel(n_jobs=n_jobs, return_as="generator_unordered")
        for part in par(delayed(_run_chunk)(settings, c) for c in chunks):
            rows += part
            if progress:
                progress(len(rows), total)
    rows.sort(key=lambda r: r[0])
    kinds = settings.kinds()
    truth, events, concepts, descs = [], [], [], []
    meas: dict[str, list[float]] = {k: [] for k in ("travel", "rise", "end_rise", "object_speed", "relative_speed",
                                                    "hand_speed", "contact")}
    params = []
    for _i, action, k, out, desc, drawn in rows:
        obj = kinds[k]
        truth.append({"Action": action, **obj.features(), **out.readings})
        events.append(out.event)
        concepts.append(out.concept)
        for name in meas:
            meas[name].append(getattr(out, name))
        descs.append(desc)
        params.append(dict(drawn))
    descriptors = None
    if settings.camera:
        descriptors = Descriptors({n: np.array([d[n] for d in descs]) for n in PERCEIVED_NODES})
    result = PhysicsExperiments(
        settings=settings, ids=tuple(str(i + 1) for i in range(total)), truth=tuple(truth), events=tuple(events),
        concepts=tuple(concepts), measures={k: np.asarray(v) for k, v in meas.items()}, descriptors=descriptors,
        params=tuple(params),
    )
    if cache is not None:
        write_text_atomic(cache, json.dumps(result.to_dict()))
    return result


# -- perception -------------------------------------------------------------------------------
class PhysicsNaming:
    """Nominal descriptors that name the X-means clusters of physics data (module docstring).

    Parameters
    ----------
    descriptors : Descriptors
        The run being perceived (only its quantiles, for the ordered nodes).
    """

    def __init__(self, descriptors: Descriptors) -> None:
        self.descriptors = descriptors

    def prototypes(self, node: str) -> np.ndarray:
        """Reference descriptors of each value of ``node``, to name the discovered clusters."""
        from scipy.stats import norm

        from langboot.data.descriptors import N_HUE_BINS
        from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES
        from langboot.perception.vision import shape_descriptors
        from langboot.world.physics.objects import HUE

        values = PAPER_AFFORDANCE_VALUES[node]
        if node == "Color":
            edges = np.linspace(0.0, 360.0, N_HUE_BINS + 1)
            out = []
            for v in values:
                mass = sum(np.diff(norm.cdf(edges + w, loc=HUE[v], scale=8.0)) for w in (-360.0, 0.0, 360.0))
                out.append(mass / mass.sum())
            return np.array(out)
        if node == "Shape":
            yy, xx = np.mgrid[-20:21, -20:21]
            disc = xx**2 + yy**2 <= 15**2
            a = math.radians(20)
            u, w = xx * math.cos(a) + yy * math.sin(a), -xx * math.sin(a) + yy * math.cos(a)
            square = (np.abs(u) <= 12) & (np.abs(w) <= 12)
            return np.array([shape_descriptors(disc if v == "circle" else square) for v in values])
        X = np.asarray(self.descriptors[node], dtype=float)
        k = len(values)
        qs = (np.arange(k) + 0.5) / k
        return np.quantile(X, qs, axis=0)


def perceive_physics(experiments: PhysicsExperiments, *, random_state: int | np.random.Generator | None = 0):
    """X-means perception of a physics run (see :class:`PhysicsNaming`); returns a
    :class:`~langboot.perception.Perception`."""
    from langboot.perception import perceive

    if experiments.descriptors is None:
        from langboot.world.physics.errors import RenderingUnavailableError

        raise RenderingUnavailableError("perception needs the camera's descriptors; this run had camera=False")
    naming = PhysicsNaming(experiments.descriptors)
    return perceive(experiments.descriptors, list(experiments.actions),
                    prototypes={n: naming.prototypes(n) for n in PERCEIVED_NODES}, random_state=random_state)


def describing_records(experiments: PhysicsExperiments) -> tuple[dict[str, str], ...]:
    """Records for the describer whose effect concept is what really happened.

    The describer names the effect from an experiment's readings
    (:func:`langboot.data.lexicon.effect_concept`); people describe what they saw, so each
    record's ObjVel and Contact are set to the readings that the event's concept implies
    (long contact for a lift, a still object for a miss, ...). Everything else is the truth.
    """
    return tuple(describing_record(rec, concept)
                 for rec, concept in zip(experiments.truth, experiments.concepts, strict=True))


def describing_record(truth: Mapping[str, str], concept: str) -> dict[str, str]:
    """One record of :func:`describing_records`: the truth, with ObjVel and Contact set to
    the readings that ``concept`` (what really happened) implies."""
    r = dict(truth)
    if concept == "rises":
        r["Contact"] = "long"
    else:
        r["Contact"] = "short" if r["Action"] == "grasp" else r["Contact"]
        if concept == "still":
            r["ObjVel"] = "slow"
        elif r["ObjVel"] == "slow":
            r["ObjVel"] = "medium"
    return r


# -- effect statistics ------------------------------------------------------------------------
def effect_statistics(
    n_per_cell: int = 20, *, seed: int = 0, noise: float = 1.0, scene: str | None = None, n_jobs: int = 1,
    progress: Progress | None = None,
) -> dict:
    """Measure what each action does to each shape and size (camera off: truth only).

    Every colour is used in turn. Returns ``{"n_per_cell": n, "cells": {"action/shape/size":
    {"events": {event: rate}, "concepts": {concept: rate}, "travel": mean m, "rise": mean m,
    "contact": mean s, "object_speed": mean m/s}}}``.
    """
    from langboot.world.physics.objects import COLORS, SHAPE_NOUN, SHAPES, SIZES

    objects = tuple(str(PhysicalObject(c, s, z)) for s in SHAPES for z in SIZES for c in COLORS)
    table: dict = {}
    cells = [(a, s, z) for a in ACTIONS for s in SHAPES for z in SIZES]
    done = 0
    for ci, (a, s, z) in enumerate(cells):
        kinds = [o for o in objects if o.endswith(f"{SHAPE_NOUN[s]}") and o.startswith(z)]
        settings = PhysicsSettings(n_experiments=n_per_cell, seed=seed * 1000 + ci, camera=False, noise=noise,
                                   objects=tuple(kinds), scene=scene)
        jobs = [(i, a, i % len(kinds), sq) for i, (_, _, _, sq) in enumerate(_plan(settings))]
        rows = _run_chunk(settings, jobs)
        outs = [r[3] for r in rows]
        ev: dict[str, float] = {}
        co: dict[str, float] = {}
        for o in outs:
            ev[o.event] = ev.get(o.event, 0.0) + 1 / len(outs)
            co[o.concept] = co.get(o.concept, 0.0) + 1 / len(outs)
        table[f"{a}/{s}/{z}"] = {
            "events": ev, "concepts": co,
            **{m: float(np.mean([getattr(o, m) for o in outs])) for m in ("travel", "rise", "contact",
                                                                          "object_speed")},
        }
        done += n_per_cell
        if progress:
            progress(done, n_per_cell * len(cells))
    return {"n_per_cell": n_per_cell, "seed": seed, "noise": noise, "cells": table}


#: The measured statistics shipped with langboot (``langboot world physics-stats``).
STATISTICS_FILE = Path(__file__).with_name("physics_effects.json")


def physics_rules(statistics: Mapping | None = None):
    """:class:`~langboot.world.WorldRules` whose event probabilities are measured physics.

    Parameters
    ----------
    statistics : mapping, optional
        From :func:`effect_statistics` (default: the table shipped with langboot,
        :data:`STATISTICS_FILE`).
    """
    from langboot.world.rules import WorldObject, WorldRules

    if statistics is None:
        statistics = read_input_json(STATISTICS_FILE, what="effect statistics")
    table = {}
    for key, cell in statistics["cells"].items():
        a, s, z = key.split("/")
        probs: dict[str, float] = {}
        for ev, p in cell["events"].items():
            e = EVENT_TO_RULE_EVENT[ev]
            probs[e] = probs.get(e, 0.0) + p
        total = sum(probs.values())
        table[(a, s, z)] = {e: p / total for e, p in probs.items()}
    objects = tuple(WorldObject(o.color, o.shape, o.size) for o in ALL_OBJECTS)
    return WorldRules(objects=objects, reading_noise=0.0, event_probabilities_table=table,
                      action_probabilities=dict(zip(ACTIONS, ACTION_PROBABILITIES, strict=True)))
