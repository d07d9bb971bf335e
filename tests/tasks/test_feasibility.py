"""Refusal from how likely the words are (langboot.bn.refusal, langboot.tasks.feasibility)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from langboot.bn import WordAffordanceModel
from langboot.bn.refusal import WordLikelihoods, calibrate, content_words, experience_folds, request_bags
from langboot.data import Schema
from langboot.errors import ModelFormatError
from langboot.tasks import follow_instruction
from langboot.tasks.feasibility import IMPOSSIBLE, IMPOSSIBLE_HERE, NOT_UNDERSTOOD, POSSIBLE, judge, request_scores


@pytest.fixture(scope="module")
def world_data(simulation, descriptions):
    """The symbolic world's 254 experiments, five descriptions each, as a dataset."""
    return descriptions.dataset(Schema.paper(), simulation.records)


@pytest.fixture(scope="module")
def model(world_data):
    return WordAffordanceModel().fit(world_data).calibrate_refusal(world_data)


def test_calibration_sees_only_the_robots_own_descriptions(world_data, monkeypatch):
    """Every case the threshold is computed from is part of a description in the data: no
    impossible request (nor any request at all) reaches the calibration."""
    seen: list[tuple[str, ...]] = []
    original = WordLikelihoods.scores

    def spy(self, model, utterances):
        seen.extend(tuple(u) for u in utterances)
        return original(self, model, utterances)

    monkeypatch.setattr(WordLikelihoods, "scores", spy)
    m = WordAffordanceModel().fit(world_data)
    cal = calibrate(m, world_data)
    bags = [set(b) for b in world_data.bags()]
    assert len(seen) == cal.n_cases == len(world_data)
    assert all(any(set(case) <= b for b in bags) for case in seen)
    impossible = {tuple(content_words(m.words(t).words)) for t in ("rolls the big box", "slides the yellow ball")}
    # Boxes never roll and balls never slide in this world: no case is the impossible requests' words.
    assert not impossible & set(seen)


def test_threshold_refuses_the_stated_share_of_held_out_cases(world_data):
    m = WordAffordanceModel().fit(world_data)
    for rate in (0.0, 0.02, 0.1):
        cal = calibrate(m, world_data, false_refusal_rate=rate)
        # Recompute the calibration cases' scores: the share below the threshold is at most the rate.
        folds = experience_folds(world_data, cal.n_folds, cal.seed)
        bags = request_bags(world_data.word_matrix, world_data.schema.word_names, cal.seed)
        below = 0
        for k in range(cal.n_folds):
            from langboot.bn.refusal import judgement_model

            train = world_data.subset(np.flatnonzero(folds != k))
            fm = WordAffordanceModel().fit(train)
            twin = judgement_model(fm, train)
            test = np.flatnonzero(folds == k)
            S = WordLikelihoods.of(twin).scores(twin, [bags[i] for i in test])
            idx = world_data.columns(("Action", "Color", "Shape", "Size"))[test]
            below += int((S[(np.arange(len(test)),) + tuple(idx.T)] < cal.threshold).sum())
        assert below <= rate * len(world_data)
    assert calibrate(m, world_data, false_refusal_rate=0.1).threshold >= calibrate(m, world_data).threshold


def test_folds_keep_an_experiences_descriptions_together(world_data):
    # Five descriptions of each experience: rows of one record come in blocks of five
    # (identical experiences are told apart by order), and each block is in one fold.
    folds = experience_folds(world_data, 5, 0)
    aff = world_data.columns(world_data.schema.affordance_names)
    split = 0
    for row in np.unique(aff, axis=0):
        f = folds[(aff == row).all(axis=1)]
        assert len(f) % 5 == 0
        blocks = f.reshape(-1, 5)
        assert (blocks == blocks[:, :1]).all()
        split += len(set(f)) > 1
    assert split > 0  # identical experiences do not all go to one fold
    assert sorted(set(folds)) == [0, 1, 2, 3, 4]
    # Rows whose records come up a varying number of times are one experience each.
    odd = world_data.subset(np.r_[np.arange(len(world_data)), [0]])
    assert len(set(np.bincount(experience_folds(odd, 5, 0)))) <= 2


@pytest.fixture(scope="module")
def lift_data():
    """Our own small world: grasped small objects rise, grasped big ones stay (they do not
    fit the hand), tapped balls roll and tapped boxes slide; three descriptions each."""
    schema = Schema.paper()
    rng = np.random.default_rng(7)
    records, bags = [], []
    for _ in range(300):
        a = rng.choice(["grasp", "tap"])
        c, s, z = rng.choice(["green1", "green2", "yellow", "blue"]), rng.choice(["circle", "box"]), \
            rng.choice(["small", "big"])
        if a == "grasp":
            eff = ("fast", "slow", "fast", "long") if z == "small" else ("slow", "slow", "slow", "short")
            effect = "rises" if z == "small" else "still"
        else:
            eff = ("fast", "medium", "fast", "short") if s == "circle" else ("medium", "medium", "fast", "short")
            effect = "rolls" if s == "circle" else "slides"
        rec = {"Action": a, "Color": c, "Shape": s, "Size": z, "ObjVel": eff[0], "ObjHandVel": eff[1],
               "HandVel": eff[2], "Contact": eff[3]}
        for _ in range(3):
            verb = {"grasp": ["grasps", "picks"], "tap": ["taps", "pushes"]}[a][int(rng.integers(2))]
            noun = {"circle": ["ball", "sphere"], "box": ["box", "cube"]}[s][int(rng.integers(2))]
            words = ["the", "robot", verb, z, {"green1": "green", "green2": "green"}.get(c, c), noun, effect]
            records.append(rec)
            bags.append(words)
    from langboot.data import Dataset

    return Dataset.from_experiences(schema, records, bags)


def test_impossible_requests_refused_with_a_reason(lift_data):
    model = WordAffordanceModel().fit(lift_data).calibrate_refusal(lift_data)
    table = ["green2 small box", "blue big circle", "yellow small circle"]
    # Big objects never rise when grasped: the effect contradicts the object.
    r = follow_instruction(model, table, "rises the big ball")
    assert r.verdict == IMPOSSIBLE and r.impossible and r.best is None
    assert "'rises'" in r.judgement.reason and " 0 of " in r.judgement.reason
    assert r.judgement.score < r.judgement.threshold
    # The posterior alone would have carried it out: the object words pick out one object.
    assert r.choices[0].probability > 0 and r.choices[0].object_index == 1
    # Boxes never roll.
    assert follow_instruction(model, table, "rolls the small cube").verdict == IMPOSSIBLE
    # Something the robot knows would do it, but not on this table.
    r = follow_instruction(model, ["blue big circle"], "slides the small box")
    assert r.verdict == IMPOSSIBLE_HERE and "small" in r.judgement.reason and "box" in r.judgement.reason
    # What it can do, it does.
    r = follow_instruction(model, table, "rises the yellow ball")
    assert r.verdict == POSSIBLE and r.best.action == "grasp" and r.best.object_index == 2


def test_property_only_request_chooses_an_afforded_action(lift_data):
    # "the big ball": no action, no effect named. A big ball never rises when grasped, so
    # the robot does not choose a grasp, whatever the prior of grasps.
    model = WordAffordanceModel().fit(lift_data).calibrate_refusal(lift_data)
    r = follow_instruction(model, ["blue big circle", "green2 small box"], "the big ball")
    assert r.verdict == POSSIBLE and r.best.action == "tap" and r.best.afforded
    grasp = next(c for c in r.choices if c.action == "grasp" and c.object_index == 0)
    assert grasp.afforded is False
    # A small one does afford a grasp.
    r = follow_instruction(model, ["yellow small circle"], "the yellow ball")
    assert {c.action for c in r.choices if c.afforded} == {"grasp", "tap"}


def test_symbolic_world_refusals(model):
    table = ["green2 small box", "blue big circle", "yellow medium circle"]
    for text in ("rolls the small cube", "slides the yellow ball"):
        assert follow_instruction(model, table, text).verdict == IMPOSSIBLE, text


def test_possible_requests_carried_out(model):
    table = ["green2 small box", "blue big circle", "yellow medium circle"]
    for text, action, obj in [("rises the yellow ball", "grasp", "yellow medium circle"),
                              ("rolls the ball", "tap", None), ("taps the small box", "tap", "green2 small box"),
                              ("slides the small box", "tap", "green2 small box")]:
        r = follow_instruction(model, table, text)
        assert r.verdict == POSSIBLE, (text, r.judgement.reason)
        assert r.best.action == action and (obj is None or str(r.best.object) == obj)
        assert r.best.feasible


def test_only_function_words_not_understood(model):
    r = follow_instruction(model, ["blue big circle"], "the robot has just")
    assert r.verdict == NOT_UNDERSTOOD and r.impossible and r.best is None


def test_table_free_judgement(model):
    assert judge(model, model.words("rolls the box").words).verdict == IMPOSSIBLE
    assert judge(model, model.words("rolls the ball").words).verdict == POSSIBLE
    assert math.isnan(judge(model, ()).score)


def test_calibration_round_trips_and_is_checked(model, tmp_path):
    path = tmp_path / "m.json"
    model.save(path)
    back = WordAffordanceModel.load(path)
    assert back.refusal_.threshold == model.refusal_.threshold
    for a, b in zip(back.refusal_.row_counts.values(), model.refusal_.row_counts.values(), strict=True):
        assert np.array_equal(a, b)
    r1 = follow_instruction(model, ["blue big circle"], "rises the big ball")
    r2 = follow_instruction(back, ["blue big circle"], "rises the big ball")
    assert r1.judgement == r2.judgement
    d = model.to_dict()
    d["refusal"]["counts"] = [[1, 2]]
    with pytest.raises(ModelFormatError, match="refusal.counts"):
        WordAffordanceModel.from_dict(d)
    d = model.to_dict()
    d["refusal"]["row_counts"]["rolls"] = [-1]
    with pytest.raises(ModelFormatError, match="row_counts.rolls"):
        WordAffordanceModel.from_dict(d)


def test_uncalibrated_model_keeps_the_papers_rule(world_data):
    m = WordAffordanceModel().fit(world_data)
    r = follow_instruction(m, ["blue big circle"], "rises the big ball")
    assert r.judgement is None and r.verdict == ("impossible" if r.exact_zero else "possible")
    assert r.impossible == r.exact_zero
    m.calibrate_refusal(world_data)
    m.fit(world_data)  # a new fit invalidates the calibration
    assert m.refusal_ is None


@pytest.fixture(scope="module")
def rare_fall_data(lift_data):
    """``lift_data`` and one experience more: a grasped small box that slipped and fell,
    with a combination of effect values of its own (each value also seen elsewhere),
    described three times, once with "falls"."""
    from langboot.data import Dataset

    schema = lift_data.schema
    records = [dict(zip(schema.affordance_names, (schema[n].values[i] for n, i in zip(
        schema.affordance_names, row, strict=True)), strict=True))
        for row in lift_data.columns(schema.affordance_names)]
    bags = [list(b) for b in lift_data.bags()]
    fall = {"Action": "grasp", "Color": "blue", "Shape": "box", "Size": "small", "ObjVel": "medium",
            "ObjHandVel": "slow", "HandVel": "fast", "Contact": "long"}
    for effect in (["falls"], [], []):
        records.append(fall)
        bags.append(["the", "robot", "grasps", "small", "blue", "box"] + effect)
    return Dataset.from_experiences(schema, records, bags)


def test_a_word_left_without_parents_is_judged_against_its_context(rare_fall_data):
    from langboot.bn.refusal import context_counts, effect_context, smoothed_model, word_row_counts

    model = WordAffordanceModel().fit(rare_fall_data).calibrate_refusal(rare_fall_data)
    # Said in 3 of 903 descriptions: the structure gives "falls" no parents, so its
    # likelihood is the same everywhere and the model's own rows could never refuse it.
    assert model.structure_.parents_of("falls") == ()
    ctx = model.refusal_.context
    assert set(ctx) == {"falls"} and ctx["falls"].parents == effect_context(model.schema_)
    assert ctx["falls"].parents == ("Action", "ObjVel", "ObjHandVel", "HandVel", "Contact")
    assert int(ctx["falls"].counts[..., 1].sum()) == 1
    # Among the configurations the robot experienced, "falls" fits best where it fell: a
    # grasp of a small box (of any colour: the effects do not depend on it), and far worse
    # (by a likelihood ratio of more than e^2) where the action never has those effects.
    S = request_scores(model, [("falls",)])[0]
    seen = model.refusal_.counts > 0
    schema = model.schema_
    grasp, box, small = schema.encode("Action", "grasp"), schema.encode("Shape", "box"), schema.encode("Size", "small")
    where = np.zeros_like(seen)
    where[grasp, :, box, small] = True
    assert S[where].min() > S[seen & ~where].max() + 2
    r = follow_instruction(model, ["blue big circle"], "the big ball falls")
    assert r.verdict == IMPOSSIBLE and r.judgement.weakest_word == "falls" and " 0 of " in r.judgement.reason
    assert judge(model, model.words("taps the box falls").words).verdict == IMPOSSIBLE
    # Without the context rows (the old judgement) the same request was carried out.
    old = smoothed_model(model, word_row_counts(rare_fall_data, model.structure_))
    S = WordLikelihoods.of(old).scores(old, [("falls",)])[0]
    assert np.allclose(S, 0.0)
    # A word never said, and the function words, get no context rows.
    assert not context_counts(rare_fall_data.subset(np.arange(len(rare_fall_data) - 3)), model.structure_)


def test_context_rows_round_trip_and_old_files_still_load(rare_fall_data):
    model = WordAffordanceModel().fit(rare_fall_data).calibrate_refusal(rare_fall_data)
    back = WordAffordanceModel.from_dict(model.to_dict())
    assert np.array_equal(back.refusal_.context["falls"].counts, model.refusal_.context["falls"].counts)
    text = "the big ball falls"
    assert judge(model, model.words(text).words).verdict == IMPOSSIBLE
    assert judge(back, back.words(text).words) == judge(model, model.words(text).words)
    d = model.to_dict()
    d["refusal"]["context"]["falls"]["counts"] = [[-1]]
    with pytest.raises(ModelFormatError, match="context.falls.counts"):
        WordAffordanceModel.from_dict(d)
    d = model.to_dict()
    d["refusal"]["context"]["rolls"] = d["refusal"]["context"].pop("falls")
    with pytest.raises(ModelFormatError, match="context.rolls"):
        WordAffordanceModel.from_dict(d)
    # A refusal block of version 1 has no context: read, and judged as before.
    d = model.to_dict()
    d["refusal"]["format_version"] = 1
    del d["refusal"]["context"]
    old = WordAffordanceModel.from_dict(d)
    assert not old.refusal_.context
    assert judge(old, old.words(text).words).verdict == POSSIBLE
