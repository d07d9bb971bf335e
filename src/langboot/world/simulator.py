"""The tabletop simulator: experiments of a robot grasping, tapping and touching objects."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from langboot.data import Dataset, Experiments, Schema
from langboot.data.descriptors import Descriptors
from langboot.world.rules import (
    ACTIONS,
    EFFECT_NODES,
    EFFECT_VALUES,
    EVENTS,
    WorldObject,
    WorldRules,
)
from langboot.world.sensors import SensorModel


@dataclass(frozen=True, eq=False)
class Simulation:
    """The outcome of a run of experiments.

    Attributes
    ----------
    ids : tuple of str
        Experiment ids ``"1"``, ``"2"``, ...
    records : tuple of dict
        The true affordance values of each experiment (the 8 nodes of the paper).
    events : tuple of str
        What happened in each experiment (see :mod:`langboot.world.rules`).
    objects : tuple of WorldObject
        The object of each experiment.
    descriptors : Descriptors or None
        The continuous sensory descriptors, when requested.
    rules : WorldRules
        The rules the experiments followed.
    """

    ids: tuple[str, ...]
    records: tuple[Mapping[str, str], ...]
    events: tuple[str, ...]
    objects: tuple[WorldObject, ...]
    descriptors: Descriptors | None
    rules: WorldRules

    def __len__(self) -> int:
        return len(self.ids)

    def dataset(self, schema: Schema | None = None) -> Dataset:
        """The affordance values as a dataset over the schema's affordance nodes."""
        return records_experiments(self.ids, self.records, schema).dataset

    def experiments(self, schema: Schema | None = None) -> Experiments:
        """The experiments in the layout of the authors' ``affdata.txt``."""
        return records_experiments(self.ids, self.records, schema)


def records_experiments(
    ids: Sequence[str], records: Sequence[Mapping[str, str]], schema: Schema | None = None
) -> Experiments:
    """Experiments (``affdata.txt`` layout) from per-experiment affordance values.

    ``records`` may be the simulator's true values or what perception made of them.
    """
    if len(ids) != len(records):
        raise ValueError(f"got {len(ids)} ids for {len(records)} records")
    schema = Schema.paper() if schema is None else schema
    aff = schema.subschema(schema.affordance_names)
    return Experiments(tuple(ids), Dataset.from_records(aff, ([r[n] for n in aff.names] for r in records)))


def _check_seed(seed: int | np.random.Generator | None) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (isinstance(seed, int | np.integer) and not isinstance(seed, bool) and seed >= 0):
        return np.random.default_rng(seed)
    raise ValueError(f"the parameter seed must be a non-negative integer or a numpy Generator; got {seed!r} instead")


def simulate(
    n_experiments: int = 254,
    *,
    rules: WorldRules | None = None,
    seed: int | np.random.Generator | None = 0,
    descriptors: bool = False,
    sensors: SensorModel | None = None,
) -> Simulation:
    """Run ``n_experiments`` manipulation experiments in the simulated world.

    Each experiment: the experimenter puts one object of ``rules.objects`` in front of
    the robot (uniformly), the robot performs an action (drawn from
    ``rules.action_probabilities``), the world picks an event with the rules'
    probabilities for that action and object, the effect readings are drawn from the
    event and pass through the sensor glitches.

    Parameters
    ----------
    n_experiments : int
        Number of experiments (>= 1).
    rules : WorldRules, optional
        The world (default: the documented rules).
    seed : int or numpy.random.Generator
        Randomness; the same seed gives the same experiments.
    descriptors : bool
        Also draw the continuous sensory descriptors. They use their own random
        stream, so asking for them does not change the experiments.
    sensors : SensorModel, optional
        The sensors' noise (default: :class:`SensorModel()`).

    Returns
    -------
    Simulation
    """
    if isinstance(n_experiments, bool) or not isinstance(n_experiments, int | np.integer) or n_experiments < 1:
        raise ValueError(
            f"the parameter n_experiments of simulate must be a positive integer; got {n_experiments!r} instead"
        )
    rules = WorldRules() if rules is None else rules
    rng = _check_seed(seed)
    world_rng, sensor_rng = rng.spawn(2)
    p_action = np.array([rules.action_probabilities[a] for a in ACTIONS])
    records, events, objects = [], [], []
    for _ in range(int(n_experiments)):
        obj = rules.objects[int(world_rng.integers(len(rules.objects)))]
        action = ACTIONS[int(world_rng.choice(len(ACTIONS), p=p_action))]
        probs = rules.event_probabilities(action, obj.shape, obj.size)
        names = list(probs)
        event = EVENTS[names[int(world_rng.choice(len(names), p=np.array([probs[e] for e in names])))]]
        rec = {"Action": action, "Color": obj.color, "Shape": obj.shape, "Size": obj.size}
        for node in EFFECT_NODES:
            values = EFFECT_VALUES[node]
            value = values[int(world_rng.choice(len(values), p=event.distribution(node)))]
            if rules.reading_noise > 0 and world_rng.random() < rules.reading_noise:
                others = [v for v in values if v != value]
                value = others[int(world_rng.integers(len(others)))]
            rec[node] = value
        records.append(rec)
        events.append(event.name)
        objects.append(obj)
    desc = None
    if descriptors:
        desc = (SensorModel() if sensors is None else sensors).measure(records, sensor_rng)
    return Simulation(
        ids=tuple(str(i) for i in range(1, n_experiments + 1)),
        records=tuple(records),
        events=tuple(events),
        objects=tuple(objects),
        descriptors=desc,
        rules=rules,
    )
