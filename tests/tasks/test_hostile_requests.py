"""Requests that used to be answered silently wrong: now answered as impossible, or refused with an error."""

from __future__ import annotations

import pytest

from langboot.tasks import TableObject, rescore


def test_an_all_out_of_vocabulary_hypothesis_cannot_win(labeled_model):
    objs = ["green1 small circle", "yellow big box"]
    res = rescore(labeled_model, objs, ["please hurry now:0.9", "grasps the ball:0.1"])
    oov, real = res.hypotheses
    assert oov.words == () and oov.out_of_vocabulary == ("please", "hurry", "now") and oov.score == 0
    assert real.score > 0 and res.best is real
    only = rescore(labeled_model, objs, ["please hurry:1.0"])
    assert only.best is None  # nothing fits: "impossible in this context", not a confident answer


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("Action=grasp green1 small circle", "'Action' is not an object feature"),
        ("grasp green1 small circle", "'grasp' is a value of Action, not an object feature"),
    ],
)
def test_the_action_is_not_an_object_feature(labeled_model, text, match):
    with pytest.raises(ValueError, match=match):
        TableObject.parse(text, labeled_model.schema_)
    assert str(TableObject.parse("Color=green1 small circle", labeled_model.schema_)) == "green1 small circle"


def test_no_objects_or_no_words_raise_the_projects_error(labeled_model):
    from langboot.errors import InvalidRequestError, LangbootError
    from langboot.tasks import follow_instruction

    for call, match in [
        (lambda: follow_instruction(labeled_model, [], "grasp the ball"), "no objects on the table"),
        (lambda: follow_instruction(labeled_model, ["green1 small circle"], ""), "the instruction is empty"),
        (lambda: rescore(labeled_model, [], ["grasps the ball:1.0"]), "no objects on the table"),
    ]:
        with pytest.raises(InvalidRequestError, match=match) as info:
            call()
        assert isinstance(info.value, LangbootError) and isinstance(info.value, ValueError)  # callers catching either
