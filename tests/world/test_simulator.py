"""The simulator follows its rules (statistics within sampling error) and its layout."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from langboot.data import Schema, read_experiments, write_experiments
from langboot.world import WorldRules, effect_concept, simulate
from langboot.world.rules import EFFECT_NODES, EFFECT_VALUES, EVENTS


def _within(k: int, n: int, p: float, z: float = 4.0) -> bool:
    return abs(k / n - p) <= z * np.sqrt(p * (1 - p) / n) + 1e-12


def test_same_seed_same_experiments_and_descriptors_do_not_change_them():
    a = simulate(100, seed=7)
    b = simulate(100, seed=7, descriptors=True)
    assert a.records == b.records and a.events == b.events
    assert a.descriptors is None and b.descriptors is not None
    c = simulate(100, seed=8)
    assert a.records != c.records


def test_accepts_a_generator():
    a = simulate(20, seed=np.random.default_rng(3))
    b = simulate(20, seed=np.random.default_rng(3))
    assert a.records == b.records


def test_share_of_successful_grasps_per_object_matches_the_rules():
    rules = WorldRules(action_probabilities={"grasp": 1.0, "tap": 0.0, "touch": 0.0})
    sim = simulate(6000, rules=rules, seed=1)
    for shape in ("circle", "box"):
        for size in ("small", "medium", "big"):
            rows = [i for i, o in enumerate(sim.objects) if (o.shape, o.size) == (shape, size)]
            if not rows:
                continue
            lifted = sum(sim.events[i] == "lift" for i in rows)
            p = rules.event_probabilities("grasp", shape, size).get("lift", 0.0)
            assert _within(lifted, len(rows), p), (shape, size, lifted / len(rows), p)


def test_effect_concepts_match_the_rules_including_sensor_glitches():
    rules = WorldRules(action_probabilities={"grasp": 0.0, "tap": 1.0, "touch": 0.0}, reading_noise=0.05)
    sim = simulate(6000, rules=rules, seed=2)
    for shape, size in (("circle", "medium"), ("box", "small"), ("box", "big")):
        rows = [r for r, o in zip(sim.records, sim.objects, strict=True) if (o.shape, o.size) == (shape, size)]
        expected = rules.concept_probabilities("tap", shape, size, noisy=True)
        for concept, p in expected.items():
            k = sum(effect_concept("tap", shape, r) == concept for r in rows)
            assert _within(k, len(rows), p), (shape, size, concept, k / len(rows), p)


def test_reading_noise_rate():
    sim = simulate(5000, rules=WorldRules(reading_noise=0.1), seed=3)
    # a reading the event cannot produce is a glitch; glitches into possible values are
    # not visible, so the visible rate is at most the noise rate
    impossible = 0
    for r, e in zip(sim.records, sim.events, strict=True):
        for n in EFFECT_NODES:
            impossible += EVENTS[e].readings[n].get(r[n], 0.0) == 0
    rate = impossible / (len(sim) * len(EFFECT_NODES))
    assert 0.05 < rate <= 0.1 + 4 * np.sqrt(0.1 * 0.9 / (len(sim) * 4))


def test_no_noise_gives_only_event_readings():
    sim = simulate(500, rules=WorldRules(reading_noise=0.0), seed=4)
    for r, e in zip(sim.records, sim.events, strict=True):
        for n in EFFECT_NODES:
            assert EVENTS[e].readings[n].get(r[n], 0.0) > 0


def test_experiments_round_trip_in_the_authors_layout(tmp_path):
    sim = simulate(30, seed=5)
    exps = sim.experiments()
    path = tmp_path / "config" / "affdata.txt"
    write_experiments(exps, path)
    assert path.read_text().splitlines()[0].split("\t") == ["Exp", *Schema.paper().affordance_names]
    back = read_experiments(path, Schema.paper())
    assert back.ids == exps.ids == tuple(str(i) for i in range(1, 31))
    assert back.dataset == exps.dataset
    for rec, row in zip(sim.records, back.dataset.records(), strict=True):
        assert [rec[n] for n in Schema.paper().affordance_names] == row
        for n, v in zip(Schema.paper().affordance_names[4:], row[4:], strict=True):
            assert v in EFFECT_VALUES[n]


@pytest.mark.parametrize("n", [0, -3, 2.5, True])
def test_bad_number_of_experiments(n):
    with pytest.raises(ValueError, match="n_experiments of simulate must be a positive integer"):
        simulate(n)


def test_bad_seed():
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        simulate(5, seed=-1)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 40), st.floats(0.0, 0.5))
def test_any_seed_gives_valid_deterministic_experiments(seed, n, noise):
    rules = WorldRules(reading_noise=noise)
    a = simulate(n, rules=rules, seed=seed)
    assert a.records == simulate(n, rules=rules, seed=seed).records
    ds = a.dataset()  # every value is one of the schema's
    assert ds.n_examples == n
    for o, r in zip(a.objects, a.records, strict=True):
        assert o in rules.objects and o.features() == {k: r[k] for k in ("Color", "Shape", "Size")}
