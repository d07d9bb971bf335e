"""Built-in instructions: kinds, ground truth from the rules, the judgement layout."""

import numpy as np
import pytest

from langboot.data import Schema, read_instructions, tokenize, write_instructions
from langboot.data.vocabulary import PAPER_VOCABULARY
from langboot.errors import UnknownValueError
from langboot.world import BUILTIN_INSTRUCTIONS, WorldRules, ground_truth, is_impossible, make_instructions


def test_at_least_fifty_instructions_of_every_kind_in_the_vocabulary():
    texts = [t for t, _ in BUILTIN_INSTRUCTIONS]
    assert len(texts) >= 50 and len(set(texts)) == len(texts)
    kinds = {k for _, k in BUILTIN_INSTRUCTIONS}
    assert {"complete", "incomplete", "effect", "impossible", "property"} <= kinds
    for t in texts:
        assert set(tokenize(t)) <= set(PAPER_VOCABULARY), t


def test_impossible_kind_is_what_the_rules_say():
    for text, kind in BUILTIN_INSTRUCTIONS:
        assert is_impossible(text) == (kind == "impossible"), text


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("taps the small green box", {"Action": {"tap"}, "Color": {"green1", "green2"}, "Shape": {"box"},
                                      "Size": {"small"}}),
        # balls rise when grasped, but big balls do not fit the hand
        ("rises the ball", {"Action": {"grasp"}, "Shape": {"circle"}, "Size": {"small", "medium"}}),
        # boxes do not roll: keep the object, take the action that makes things roll
        ("rolls the big box", {"Action": {"tap"}, "Shape": {"box"}, "Size": {"big"}}),
        # "moves": rising, rolling or sliding; a big box only moves when grasped
        ("moves the big box", {"Action": {"grasp"}, "Shape": {"box"}, "Size": {"big"}}),
        ("moving the small", {"Action": {"grasp", "tap"}, "Size": {"small"}}),
        ("yellow", {"Action": {"grasp", "tap", "touch"}, "Color": {"yellow"}, "Size": {"small", "medium", "big"}}),
        ("taps the small big", {"Action": {"tap"}, "Size": {"small", "big"}}),
    ],
)
def test_ground_truth_examples(text, expected):
    truth = ground_truth(text)
    for node, values in expected.items():
        assert truth[node] == values, (text, node)


def test_ground_truth_follows_the_rules_not_a_fixed_table():
    # a world where big balls fit the hand: "rises the big ball" becomes possible
    from langboot.world.rules import EVENT_PROBABILITIES

    table = dict(EVENT_PROBABILITIES)
    table[("grasp", "circle", "big")] = {"lift": 0.5, "miss": 0.5}
    rules = WorldRules(event_probabilities_table=table)
    assert is_impossible("rises the big ball")
    assert not is_impossible("rises the big ball", rules)
    assert ground_truth("rises the ball", rules)["Size"] == {"small", "medium", "big"}


def test_bad_event_table():
    from langboot.world.rules import EVENT_PROBABILITIES

    table = dict(EVENT_PROBABILITIES)
    table[("tap", "box", "big")] = {"lift": 1.0}
    with pytest.raises(ValueError, match="probabilities of events of 'tap' summing to 1"):
        WorldRules(event_probabilities_table=table)


def test_unknown_word_is_an_error():
    with pytest.raises(UnknownValueError, match="unknown word 'kick'"):
        ground_truth("kick the ball")


def test_layout_round_trip(tmp_path):
    ins = make_instructions()
    assert ins.columns[:3] == (("Action", "grasp"), ("Action", "tap"), ("Action", "touch"))
    assert set(np.unique(ins.votes)) <= {0, 5}
    path = tmp_path / "data" / "instructions_judgement.txt"
    write_instructions(ins, path)
    back = read_instructions(path, Schema.paper())
    assert back.texts == ins.texts and np.array_equal(back.votes, ins.votes)
    masks = back.compatible_masks(Schema.paper())
    assert masks.shape == (len(ins), 3, 4, 2, 3)
    assert masks.reshape(len(ins), -1).any(axis=1).all()  # every instruction has a compatible cell


def test_custom_rules_change_the_truth():
    rules = WorldRules(reading_noise=0.0)
    assert ground_truth("sliding", rules)["Size"] == {"small", "medium"}
