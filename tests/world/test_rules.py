"""The world's rules: exact probabilities and their documented regularities."""

import numpy as np
import pytest

from langboot.world import WorldObject, WorldRules, effect_concept
from langboot.world.rules import ACTIONS, CONCEPTS, EVENT_PROBABILITIES, EVENTS, SHAPES, SIZES


def test_event_tables_are_distributions():
    for (action, shape, size), probs in EVENT_PROBABILITIES.items():
        assert np.isclose(sum(probs.values()), 1.0), (action, shape, size)
        for event in probs:
            assert EVENTS[event].action == action


def test_joint_sums_to_one_and_effect_distributions_are_normalised():
    rules = WorldRules()
    names, p = rules.joint()
    assert names[:4] == ("Action", "Color", "Shape", "Size")
    assert p.shape == (3, 4, 2, 3, 3, 3, 2, 2)
    assert np.isclose(p.sum(), 1.0)
    for a in ACTIONS:
        for s in SHAPES:
            for z in SIZES:
                assert np.isclose(rules.effect_distribution(a, s, z).sum(), 1.0)
                assert np.isclose(sum(rules.concept_probabilities(a, s, z).values()), 1.0)


def test_documented_regularities():
    rules = WorldRules()
    # touching leaves the object still, with long contact
    for s in SHAPES:
        for z in SIZES:
            assert rules.concept_probabilities("touch", s, z)["still"] == 1.0
    # tapping a ball makes it roll, tapping a box makes it slide; never the other way
    assert rules.concept_probabilities("tap", "circle", "small")["rolls"] > 0.9
    assert rules.concept_probabilities("tap", "box", "small")["slides"] > 0.5
    assert rules.concept_probabilities("tap", "circle", "small")["slides"] == 0
    assert rules.concept_probabilities("tap", "box", "medium")["rolls"] == 0
    # grasping lifts small objects and fails on big ones (big balls never rise)
    assert rules.concept_probabilities("grasp", "circle", "small")["rises"] > 0.8
    assert rules.concept_probabilities("grasp", "circle", "big")["rises"] == 0
    assert not rules.possible("grasp", "circle", "big", "rises")
    # big boxes are too heavy to push
    assert not rules.possible("tap", "box", "big", "slides")


def test_effect_concept_covers_every_reading():
    for a in ACTIONS:
        for s in SHAPES:
            for ov in ("slow", "medium", "fast"):
                for c in ("short", "long"):
                    assert effect_concept(a, s, {"ObjVel": ov, "Contact": c}) in CONCEPTS


def test_noise_matrix_rows_sum_to_one():
    m = WorldRules(reading_noise=0.1).noise_matrix("ObjVel")
    assert np.allclose(m.sum(axis=1), 1.0)
    assert np.allclose(np.diag(m), 0.9)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"objects": ()}, "objects of WorldRules must hold at least one"),
        ({"action_probabilities": {"grasp": 0.5, "tap": 0.2}}, "sum to 1"),
        ({"action_probabilities": {"kick": 1.0}}, "keys among grasp, tap, touch"),
        ({"reading_noise": 1.5}, r"reading_noise of WorldRules must be in \[0, 1\)"),
    ],
)
def test_rules_reject_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        WorldRules(**kwargs)


def test_world_object_rejects_unknown_values():
    with pytest.raises(ValueError, match="color of WorldObject must be one of"):
        WorldObject("red", "box", "small")
    assert WorldObject("blue", "box", "small").features() == {"Color": "blue", "Shape": "box", "Size": "small"}
