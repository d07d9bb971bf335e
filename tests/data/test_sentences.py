"""Sentences from bags and back (METHOD section 9)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from langboot.data import PAPER_VOCABULARY
from langboot.data.lexicon import INFLECTIONS
from langboot.data.sentences import (
    NotADescriptionError,
    bag_from_sentence,
    out_of_vocabulary,
    sentence_from_bag,
    sentence_words,
)


@pytest.mark.shared
def test_round_trip_all_labeled_bags(corpus):
    bags = corpus.labeled.bags()
    assert len(bags) == 1270
    for bag in bags:
        sentence = sentence_from_bag(bag)
        assert bag_from_sentence(sentence) == bag, sentence


@pytest.mark.parametrize(
    ("bag", "sentence"),
    [
        ({"the", "baltazar", "touching", "is", "ball", "and", "inert"},
         "baltazar is touching the ball and the ball is inert"),
        ({"the", "robot", "has", "just", "grasped", "big", "green", "box", "but", "still", "is"},
         "the robot has just grasped the big green box but the box is still"),
        ({"the", "he", "taps", "small", "cube", "and", "rolls"},
         "he taps the small cube and the cube rolls"),
        ({"the", "he", "pushed", "has", "yellow", "sphere", "and", "falling", "is"},
         "he has pushed the yellow sphere and the sphere is falling"),
    ],
)
def test_known_sentences(bag, sentence):
    assert sentence_from_bag(bag) == sentence


@pytest.mark.parametrize(
    ("bag", "match"),
    [
        ({"the", "he", "taps", "pokes", "ball", "and", "rolls"}, "2 words for the action"),
        ({"the", "taps", "ball", "and", "rolls"}, "no word for the agent"),
        ({"the", "he", "taps", "ball", "and", "rolls", "wobbles"}, "outside the vocabulary"),
        # "is" cannot come from "taps" or "rolls": the pattern cannot say this bag.
        ({"the", "he", "taps", "ball", "and", "rolls", "is"}, "leave out \\['is'\\]"),
        ({"the", "he", "tapping", "ball", "and", "rolls"}, "add \\['is'\\]"),
    ],
)
def test_bags_outside_the_pattern_are_refused(bag, match):
    with pytest.raises(NotADescriptionError, match=match):
        sentence_from_bag(bag)


def test_out_of_vocabulary_words_are_reported_not_dropped_silently():
    assert out_of_vocabulary("The robot grasps the RED ball, red!") == ("red",)
    assert bag_from_sentence("The robot grasps the red ball") == {"the", "robot", "grasps", "ball"}


# A generator of the description pattern itself, independent of the rule under test.
_agent = st.sampled_from([("the", "robot"), ("he",), ("baltazar",)])
_verb = st.sampled_from(sorted(INFLECTIONS))
_effect = st.sampled_from(
    [("is", "inert"), ("is", "still"), ("moves",), ("is", "moving"), ("slides",), ("is", "sliding"),
     ("rolls",), ("is", "rolling"), ("rises",), ("is", "rising"), ("falls",), ("is", "falling")]
)


@st.composite
def descriptions(draw):
    forms = INFLECTIONS[draw(_verb)]
    kind = draw(st.sampled_from(["s", "ing", "ed"]))
    if kind == "s":
        action = (forms.present,)
    elif kind == "ing":
        action = ("is", forms.gerund)
    else:
        action = tuple(w for w, keep in (("has", draw(st.booleans())), ("just", draw(st.booleans()))) if keep)
        action += (forms.past,)
    size = draw(st.sampled_from([(), ("big",), ("small",)]))
    color = draw(st.sampled_from([(), ("green",), ("yellow",), ("blue",)]))
    shape = draw(st.sampled_from(["ball", "sphere", "box", "square", "cube"]))
    conj = draw(st.sampled_from(["and", "but"]))
    return (*draw(_agent), *action, "the", *size, *color, shape, conj, "the", shape, *draw(_effect))


@settings(max_examples=300, deadline=None)
@given(descriptions())
def test_every_pattern_sentence_round_trips(words):
    bag = frozenset(words)
    rebuilt = sentence_words(bag)
    assert frozenset(rebuilt) == bag
    assert set(rebuilt) <= set(PAPER_VOCABULARY)
    # The rule is a normal form: applying it twice changes nothing.
    assert sentence_words(frozenset(rebuilt)) == rebuilt
