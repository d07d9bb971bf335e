"""Instruction following (eq. 2) and N-best rescoring (eq. 3)."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.tasks import Hypothesis, TableObject, follow_instruction, rescore, word_probabilities

TABLE = [
    "green1 big circle",
    "yellow medium circle",
    "green2 small box",
    "blue medium box",
    "blue big box",
    "green2 small circle",
]


def test_parse_objects(corpus):
    o = TableObject.parse("green2 small box", corpus.schema)
    assert o.features == (("Color", "green2"), ("Shape", "box"), ("Size", "small"))
    assert str(o) == "green2 small box"
    assert TableObject.parse("box small green2", corpus.schema) == o
    with pytest.raises(ValueError, match="unknown object feature 'cube'"):
        TableObject.parse("green2 small cube", corpus.schema)
    with pytest.raises(ValueError, match="unknown object feature 'bxo'.*did you mean 'box'"):
        TableObject.parse("green2 small bxo", corpus.schema)
    with pytest.raises(ValueError, match="does not say its Size"):
        TableObject.parse("green2 box", corpus.schema)
    with pytest.raises(ValueError, match="gives Size twice"):
        TableObject.parse("green2 box small big", corpus.schema)


def test_follow_instruction_matches_posterior(labeled_model):
    res = follow_instruction(labeled_model, TABLE, "rises yellow")
    post = labeled_model.posterior(["Action", "Color", "Shape", "Size"], words="rises yellow").probabilities[0]
    s = labeled_model.schema_
    for c in res.choices:
        cell = post[
            s.encode("Action", c.action),
            s.encode("Color", c.object.value("Color")),
            s.encode("Shape", c.object.value("Shape")),
            s.encode("Size", c.object.value("Size")),
        ]
        assert c.probability == pytest.approx(cell, abs=1e-15)
    probs = [c.probability for c in res.choices]
    assert probs == sorted(probs, reverse=True)
    assert res.best.action == "grasp" and str(res.best.object) == "yellow medium circle"
    assert len(res.choices) == 3 * len(TABLE)


def test_impossible_and_oov(labeled_model):
    res = follow_instruction(labeled_model, ["green2 small box"], "rolls the small cube")
    assert res.impossible and res.best is None
    res = follow_instruction(labeled_model, ["green2 small box"], "please rolls the ball")
    assert res.out_of_vocabulary == ("please",)
    # A ball instruction with only a box on the table: impossible in this context.
    assert res.impossible and not res.inconsistent
    res = follow_instruction(labeled_model, ["green2 small box"], "xyzzy")
    assert res.impossible and res.choices == ()
    with pytest.raises(ValueError, match="instruction is empty"):
        follow_instruction(labeled_model, ["green2 small box"], "  ")
    with pytest.raises(ValueError, match="no objects on the table"):
        follow_instruction(labeled_model, [], "grasps")


def test_word_probabilities_match_direct_query(labeled_model):
    objs = [TableObject.parse(o, labeled_model.schema_) for o in TABLE[:3]]
    pw = word_probabilities(labeled_model, objs, ["tapping", "sliding", "ball"])
    for i, o in enumerate(objs):
        for j, w in enumerate(["tapping", "sliding", "ball"]):
            post = labeled_model.posterior([w], evidence=dict(o.features)).probabilities[0]
            assert pw[i, j] == pytest.approx(post[1], abs=1e-12)


def test_rescore_eq3(labeled_model):
    hyps = ["tapping small sliding:0.1", "tapping box slides:0.07", "tapped ball rolls:0.01"]
    res = rescore(labeled_model, TABLE, hyps)
    objs = res.objects
    for h in res.hypotheses:
        pw = word_probabilities(labeled_model, objs, list(h.words))
        assert h.per_object == pytest.approx(tuple(np.prod(pw, axis=1)), abs=1e-15)
        assert h.score == pytest.approx(sum(h.per_object) * h.hypothesis.probability, abs=1e-15)
    assert res.best is max(res.hypotheses, key=lambda h: h.score)
    with pytest.raises(ValueError, match="must be 'words:probability'"):
        Hypothesis.parse("tapping small")
    with pytest.raises(ValueError, match="must be in \\[0, 1\\]"):
        Hypothesis.parse("tapping:3")
