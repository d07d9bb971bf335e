"""The describer: METHOD section 9's grammar, balanced synonyms, "but", parse-back."""

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from langboot.data import Schema
from langboot.data.lexicon import EFFECT_PHRASES, INFLECTIONS, NOUNS, VERBS
from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES, PAPER_VOCABULARY
from langboot.language.describer import (
    BalancedChooser,
    Describer,
    DescriptionSyntaxError,
    describe_experiments,
    parse_description,
)
from langboot.world import effect_concept, is_usual

records = st.fixed_dictionaries({n: st.sampled_from(v) for n, v in PAPER_AFFORDANCE_VALUES.items()})


def test_shape_and_order(descriptions):
    assert len(descriptions) == 5 * 254
    assert (descriptions.experiment == np.tile(np.arange(254), 5)).all()  # description-major, as the authors'
    ds = descriptions.dataset()
    assert ds.n_examples == 1270 and ds.schema == Schema.paper()


def test_every_sentence_parses_back_to_its_bag_and_meaning(simulation, descriptions):
    ds = descriptions.dataset()
    bags = ds.bags()
    for i, (sentence, e) in enumerate(zip(descriptions.sentences, descriptions.experiment, strict=True)):
        rec = simulation.records[e]
        parsed = parse_description(sentence.text)
        assert parsed.bag == bags[i] == sentence.bag
        assert parsed.action == rec["Action"]
        assert parsed.shape == rec["Shape"]
        assert effect_concept(rec["Action"], rec["Shape"], rec) in parsed.effects
        assert (parsed.conjunction == "but") == (not is_usual(rec["Action"], effect_concept(rec["Action"],
                                                                                            rec["Shape"], rec)))
        assert set(sentence.tokens) <= set(PAPER_VOCABULARY)


@settings(max_examples=200, deadline=None)
@given(records, st.integers(0, 2**32 - 1))
def test_any_experiment_gives_a_parsable_sentence(rec, seed):
    s = Describer(seed=seed).describe(rec)
    p = parse_description(s.tokens)
    assert p.bag == s.bag and p.action == rec["Action"] and p.shape == rec["Shape"]


def test_but_when_the_effect_is_unusual():
    base = {"Color": "blue", "Shape": "box", "Size": "small", "ObjHandVel": "slow", "HandVel": "slow"}
    d = Describer(seed=1)
    tap_still = d.describe({**base, "Action": "tap", "ObjVel": "slow", "Contact": "short"})
    tap_slide = d.describe({**base, "Action": "tap", "ObjVel": "medium", "Contact": "short"})
    touch_still = d.describe({**base, "Action": "touch", "ObjVel": "slow", "Contact": "long"})
    grasp_fall = d.describe({**base, "Action": "grasp", "ObjVel": "medium", "Contact": "short"})
    grasp_lift = d.describe({**base, "Action": "grasp", "ObjVel": "medium", "Contact": "long"})
    assert "but" in tap_still.bag and "and" in tap_slide.bag and "and" in touch_still.bag
    assert "but" in grasp_fall.bag and "and" in grasp_lift.bag
    assert grasp_fall.bag & {"falls", "falling"}
    assert not grasp_fall.bag & {"moves", "moving"}


# Tolerance of the balance: at each choice point the counts of the options differ by
# at most two over the whole corpus (at most one within an experiment's descriptions,
# and at most one overall when descriptions are not grouped by experiment).
@pytest.mark.parametrize("seed", [0, 3, 11])
def test_synonym_frequencies_are_balanced(seed, simulation):
    d = Describer(seed=seed)
    for _ in range(5):
        for i, r in enumerate(simulation.records):
            d.describe(r, group=i)
    for point, counts in d.counts.items():
        assert max(counts) - min(counts) <= 2, (point, counts)
    ungrouped = Describer(seed=seed)
    for _ in range(5):
        for r in simulation.records:
            ungrouped.describe(r)
    for point, counts in ungrouped.counts.items():
        assert max(counts) - min(counts) <= 1, (point, counts)


def test_word_frequencies_in_the_corpus_are_balanced_within_each_concept(simulation, descriptions):
    counts = Counter(w for s in descriptions.sentences for w in s.bag)
    agents = [counts["robot"], counts["he"], counts["baltazar"]]
    assert max(agents) - min(agents) <= 2
    for action, verbs in VERBS.items():
        n_action = sum(r["Action"] == action for r in simulation.records) * 5
        per_verb = [sum(counts[f] for f in INFLECTIONS[v]) for v in verbs]
        assert sum(per_verb) == n_action and max(per_verb) - min(per_verb) <= 2
    for shape, nouns in NOUNS.items():
        n_shape = sum(r["Shape"] == shape for r in simulation.records) * 5
        per_noun = [counts[n] for n in nouns]
        assert sum(per_noun) == n_shape and max(per_noun) - min(per_noun) <= 2
    # each experiment's five descriptions use all three agents (2 + 2 + 1)
    for e in range(254):
        agents_e = Counter(descriptions.sentences[e + 254 * k].tokens[0] for k in range(5))
        assert sorted(agents_e.values()) == [1, 2, 2]


def test_effect_phrases_of_each_concept_are_balanced(simulation):
    d = Describer(seed=0)
    for _ in range(5):
        for i, r in enumerate(simulation.records):
            d.describe(r, group=i)
    for concept, phrases in EFFECT_PHRASES.items():
        c = d.counts.get(("effect", concept))
        if c is not None:
            assert len(c) == len(phrases) and max(c) - min(c) <= 2


def test_same_seed_same_descriptions(simulation):
    a = describe_experiments(simulation.records[:20], 3, seed=5)
    b = describe_experiments(simulation.records[:20], 3, seed=5)
    c = describe_experiments(simulation.records[:20], 3, seed=6)
    assert a.texts == b.texts and a.texts != c.texts


def test_dataset_with_other_records_pairs_words_with_them(simulation, descriptions):
    recs = [dict(r, Color="blue") for r in simulation.records]
    ds = descriptions.dataset(records=recs)
    assert set(ds.column("Color").tolist()) == {Schema.paper().encode("Color", "blue")}
    assert (ds.word_matrix == descriptions.dataset().word_matrix).all()


@pytest.mark.parametrize(
    ("sentence", "match"),
    [
        ("the robot grasps the ball", "expected 'and' or 'but' at word 6; got the end"),
        ("robot grasps the ball and the ball rises", "expected the agent"),
        ("he is grasped the ball and the ball rises", "expected a verb ending in -ing at word 3"),
        ("he grasps the ball and the box rises", "'ball' again"),
        ("he grasps the ball and the ball rises now", "expected the end of the sentence at word 9"),
        ("he grasps the ball and the ball jumps", "expected an effect"),
    ],
)
def test_parse_errors_name_the_position(sentence, match):
    with pytest.raises(DescriptionSyntaxError, match=match):
        parse_description(sentence)


@pytest.mark.parametrize("n", [0, -1, 1.5, True])
def test_bad_number_of_descriptions(n, simulation):
    with pytest.raises(ValueError, match="n_descriptions of describe_experiments must be a positive integer"):
        describe_experiments(simulation.records, n)


def test_unknown_value_is_a_clear_error():
    with pytest.raises(ValueError, match="cannot describe the experiment"):
        Describer().describe({"Action": "kick", "Color": "blue", "Shape": "box", "Size": "small",
                              "ObjVel": "slow", "Contact": "long"})


def test_chooser_balances_within_groups_first():
    c = BalancedChooser(np.random.default_rng(0))
    picks = [c.choose("p", 3, group=g) for g in range(4) for _ in range(3)]
    for g in range(4):
        assert sorted(picks[3 * g:3 * g + 3]) == [0, 1, 2]


def test_the_speech_pipelines_sentence_builder_says_exactly_these_sentences(descriptions):
    """langboot.speech speaks sentence_from_bag(bag); for the describer's bags that is the
    describer's own sentence, so --speech says what the describer wrote."""
    sentences = pytest.importorskip("langboot.data.sentences")
    for s in descriptions.sentences:
        assert sentences.sentence_from_bag(s.bag) == s.text
