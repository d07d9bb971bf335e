"""Naming a percept's effect with the learned words (langboot.tasks.perceive)."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.bn import WordAffordanceModel
from langboot.data import Schema
from langboot.data.lexicon import CONCEPTS, effect_concept
from langboot.language.describer import describe_experiments
from langboot.tasks import name_effect


@pytest.fixture(scope="module")
def model():
    """Grasps whose fingers always rest long on the object (Contact long) but whose hand
    moved fast only when it lifted it: the words follow HandVel, not the rule's Contact."""
    rng = np.random.default_rng(0)
    described, perceived = [], []
    for _ in range(160):
        action = str(rng.choice(["grasp", "tap"]))
        obj = {"Color": str(rng.choice(["yellow", "blue"])), "Shape": str(rng.choice(["circle", "box"])),
               "Size": str(rng.choice(["small", "big"]))}
        happened = bool(rng.random() < 0.5)  # lifted (grasp) or moved away (tap)
        moved = "fast" if happened else "slow"
        effects = {"ObjVel": moved, "ObjHandVel": "medium", "HandVel": "slow", "Contact": "short"}
        if action == "grasp":
            described.append({"Action": action, **obj, **effects, "Contact": "long" if happened else "short",
                              "ObjVel": "medium" if happened else "slow"})
            perceived.append({"Action": action, **obj, **effects, "ObjVel": "slow", "HandVel": moved,
                              "Contact": "long"})
        else:
            described.append({"Action": action, **obj, **effects})
            perceived.append({"Action": action, **obj, **effects})
    desc = describe_experiments(described, 4, seed=np.random.default_rng(1))
    return WordAffordanceModel().fit(desc.dataset(Schema.paper(), perceived))


def test_name_effect_returns_the_effect_the_model_learned(model):
    lifted = {"Action": "grasp", "Color": "blue", "Shape": "box", "Size": "small", "ObjVel": "slow",
              "HandVel": "fast", "Contact": "long"}
    missed = {**lifted, "HandVel": "slow"}
    got = name_effect(model, lifted)
    assert got.concept == "rises" and got.concept_probabilities["rises"] > 0.8
    assert name_effect(model, missed).concept == "still"
    # the hand-written rule reads Contact only and calls the missed grasp a lift
    assert effect_concept("grasp", "box", missed) == "rises"
    assert sum(got.concept_probabilities.values()) == pytest.approx(1.0)
    assert set(got.concept_probabilities) == set(CONCEPTS)
    assert 0 < got.word_probabilities["rises"] < 1 and got.evidence_probability > 0


def test_name_effect_tells_rolling_balls_from_sliding_cubes(model):
    tap = {"Action": "tap", "Color": "yellow", "Size": "big", "ObjVel": "fast", "ObjHandVel": "medium",
           "HandVel": "slow", "Contact": "short"}
    assert name_effect(model, {**tap, "Shape": "circle"}).concept == "rolls"
    assert name_effect(model, {**tap, "Shape": "box"}).concept == "slides"
    assert name_effect(model, {**tap, "Shape": "box", "ObjVel": "slow"}).concept == "still"


def test_name_effect_needs_a_percept(model):
    with pytest.raises(ValueError, match="Action"):
        name_effect(model, {"Shape": "box"})
    with pytest.raises(ValueError, match="not words"):
        name_effect(model, {"Action": "tap", "rolls": "rolls"})
    with pytest.raises(ValueError, match="nknown"):
        name_effect(model, {"Action": "tap", "Shape": "cube"})
