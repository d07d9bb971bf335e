"""Choosing experiments by what the model would learn (langboot.tasks.explore), on hand-made experience."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.bn import WordAffordanceModel
from langboot.tasks.explore import (
    EFFECT_NODE,
    OUTCOME_NODES,
    AffordanceBelief,
    Trial,
    choose,
    explore_schema,
    trials,
)
from langboot.tasks.objects import TableObject

EFFECT = {"grasp": "rises", "tap": "rolls"}


def _record(action: str, color: str, effect: str | None = None) -> dict[str, str]:
    moved = action == "tap"
    return {"Action": action, "Color": color, "Shape": "circle", "Size": "small",
            "ObjVel": "fast" if moved else "slow", "ObjHandVel": "medium", "HandVel": "fast",
            "Contact": "long" if action == "grasp" else "short", EFFECT_NODE: effect or EFFECT[action]}


def _ball(color: str) -> TableObject:
    return TableObject((("Color", color), ("Shape", "circle"), ("Size", "small")))


@pytest.fixture(scope="module")
def belief():
    """40 grasps and 40 taps of blue and yellow small balls, always the same effect; never a touch."""
    recs = [_record(a, c) for a in ("grasp", "tap") for c in ("blue", "yellow") for _ in range(20)]
    return AffordanceBelief.fit(recs)


def test_schema_is_the_affordances_then_the_effect():
    schema = explore_schema()
    assert schema.names[:8] == ("Action", "Color", "Shape", "Size", "ObjVel", "ObjHandVel", "HandVel", "Contact")
    assert schema.names[8] == EFFECT_NODE and "falls" in schema[EFFECT_NODE].values
    assert OUTCOME_NODES == ("ObjVel", "ObjHandVel", "HandVel", "Contact", EFFECT_NODE)


def test_an_action_never_tried_is_worth_more_than_a_sampled_deterministic_one(belief):
    assert "Action" in belief.model.structure_.parents_of("ObjVel")
    gain = {a: belief.information_gain(Trial(a, _ball("blue"))) for a in ("grasp", "tap", "touch")}
    assert gain["touch"] > 10 * max(gain["grasp"], gain["tap"])
    ent = {a: belief.entropy(Trial(a, _ball("blue"))) for a in ("grasp", "tap", "touch")}
    assert ent["touch"] > ent["grasp"]


def test_symmetric_candidates_tie_exactly(belief):
    # Colour is no parent of any effect (both colours did the same): blue and yellow tie,
    # and so does green1, never seen.
    for strategy in ("info", "entropy"):
        s = belief.scores(trials([_ball("blue"), _ball("yellow"), _ball("green1")]), strategy)
        for a in range(3):
            assert s[3 * a] == s[3 * a + 1] == s[3 * a + 2]
    assert not belief.scores(trials([_ball("blue")]), "random").any()


def test_scores_follow_the_strategy_and_reject_an_unknown_one(belief):
    cands = trials([_ball("blue")])
    info = belief.scores(cands, "info")
    assert [str(cands[i]) for i in np.argsort(-info)][0] == "touch the blue small circle"
    with pytest.raises(ValueError, match="strategy must be one of info, entropy, random; got 'greedy'"):
        belief.scores(cands, "greedy")


def test_effect_distribution_averages_the_colours_and_sums_to_one(belief):
    p = belief.effect_distribution("tap", {"Shape": "circle", "Size": "small"})
    assert sum(p.values()) == pytest.approx(1.0)
    assert max(p, key=p.get) == "rolls" and p["rolls"] > 0.9
    one = belief.effect_distribution("tap", {"Shape": "circle", "Size": "small", "Color": "blue"})
    assert one == pytest.approx(p)  # colour is no parent: every colour predicts the same


def test_fit_names_a_missing_node_and_needs_records():
    rec = _record("grasp", "blue")
    del rec["Contact"]
    with pytest.raises(ValueError, match="experience record 0 has no value for Contact"):
        AffordanceBelief.fit([rec])
    with pytest.raises(ValueError, match="at least one experience record"):
        AffordanceBelief.fit([])


def test_fit_uses_the_estimators_settings():
    recs = [_record(a, "blue") for a in ("grasp", "tap") for _ in range(3)]
    est = WordAffordanceModel(structure_score="k2")
    b = AffordanceBelief.fit(recs, estimator=est)
    assert b.model.settings_["structure_score"] == "k2" and not hasattr(est, "network_")


def test_choose_breaks_ties_with_the_generator_only():
    scores = np.array([0.2, 0.7, 0.1, 0.7, 0.7])
    picks = {choose(scores, np.random.default_rng(seed)) for seed in range(40)}
    assert picks == {1, 3, 4}
    assert choose(scores, np.random.default_rng(5)) == choose(scores, np.random.default_rng(5))
    assert choose(np.array([0.2, 0.9, 0.1]), np.random.default_rng(0)) == 1
    with pytest.raises(ValueError, match="non-empty vector"):
        choose(np.array([]), np.random.default_rng(0))
