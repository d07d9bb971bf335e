"""The words people use: base, imperative and phrasal forms, ignored words, refusals (docs/language.md).

The model is learned from a generated world (simulator and describer, seed 0), so these
tests need no shared data; the checks are behaviour (which action on which object) and
exact identities of the probabilities.
"""

from __future__ import annotations

import json
import unicodedata

import numpy as np
import pytest

from langboot._json import to_jsonable
from langboot.bn import WordAffordanceModel
from langboot.data import Schema, lexicon
from langboot.data.reading import read_words
from langboot.data.vocabulary import PAPER_VOCABULARY, tokenize
from langboot.tasks import action_object_table, follow_instruction
from langboot.tasks.objects import TableObject

#: Every colour, both shapes, both sizes that have a word, so each test instruction has its object.
TABLE = [
    "yellow small circle", "green1 big box", "blue medium box", "green2 small box", "yellow big box",
    "blue small circle",
]


@pytest.fixture(scope="module")
def world_model():
    from langboot.language.describer import describe_experiments
    from langboot.world import simulate

    sim = simulate(254, seed=0)
    return WordAffordanceModel().fit(describe_experiments(sim.records, 5, seed=0).dataset())


def _best(model, text):
    r = follow_instruction(model, TABLE, text)
    assert r.best is not None, (text, r)
    return r, r.best.action, str(r.best.object)


@pytest.mark.parametrize(
    ("text", "action", "fits", "form"),
    [
        ("tap the big box", "tap", lambda o: o.endswith("big box"), "tap"),
        ("pick up the small cube", "grasp", lambda o: o == "green2 small box", "pick up"),
        ("push the ball", "tap", lambda o: o.endswith("circle"), "push"),
        ("lift the box", "grasp", lambda o: o.endswith("box"), "lift"),
        ("touch the yellow cube", "touch", lambda o: o == "yellow big box", "touch"),
        ("Grasp the small BALL", "grasp", lambda o: o.endswith("small circle"), "grasp"),
        ("make it roll", "tap", lambda o: o.endswith("circle"), "roll"),
    ],
)
def test_base_imperative_and_phrasal_forms(world_model, text, action, fits, form):
    r, got_action, obj = _best(world_model, text)
    assert got_action == action and fits(obj), (text, got_action, obj)
    assert form in r.mapped and set(r.mapped[form]) <= set(PAPER_VOCABULARY)
    assert r.refusal is None


def test_a_base_form_is_no_longer_a_coin_toss(world_model):
    """Before, "grasp" was unknown and "grasp the ball" ranked grasp and tap of the ball alike."""
    r = follow_instruction(world_model, TABLE, "grasp the ball")
    p = {a: sum(c.probability for c in r.choices if c.action == a) for a in ("grasp", "tap", "touch")}
    assert p["grasp"] > 0.9 * sum(p.values())
    assert r.mapped == {"grasp": ("grasps", "grasped", "grasping")} and r.ignored == ()


def test_the_disjunction_is_exact():
    """p(X, words, at least one tap form) = p(X, words) - p(X, words, no tap form said),
    computed independently with hard evidence w = 0 (a smoothed word prior, so that every
    CPT row sums to one and the complement identity holds)."""
    from langboot.language.describer import describe_experiments
    from langboot.world import simulate

    sim = simulate(120, seed=1)
    m = WordAffordanceModel(word_prior="dirichlet:0.5").fit(describe_experiments(sim.records, 3, seed=1).dataset())
    targets = ("Action", "Color", "Shape", "Size")
    base = {"the": 1, "big": 1, "box": 1}
    family = lexicon.family_of("tap")
    a = m.engine.query(targets, base)
    b = m.engine.query(targets, {**base, **{w: 0 for w in family}})
    joint = a.probabilities[0] * a.evidence_probability[0] - b.probabilities[0] * b.evidence_probability[0]
    post = m.posterior(targets, words="tap the big box")
    assert post.evidence_probability[0] == pytest.approx(joint.sum(), rel=1e-10)
    np.testing.assert_allclose(post.probabilities[0], joint / joint.sum(), rtol=1e-9, atol=1e-15)
    # follow_instruction reads the same cells.
    r = follow_instruction(m, TABLE, "tap the big box")
    s = m.schema_
    for c in r.choices:
        cell = post.probabilities[0][tuple(s.encode(n, v) for n, v in (("Action", c.action),) + c.object.features)]
        assert c.probability == pytest.approx(cell, abs=1e-15)


def test_vocabulary_words_give_the_paper_numbers_bit_for_bit(world_model):
    """Instructions in the vocabulary only are one hard-evidence query, as before."""
    from langboot.world.instructions import BUILTIN_INSTRUCTIONS

    objs = [TableObject.parse(o, world_model.schema_) for o in TABLE]
    for text, _ in BUILTIN_INSTRUCTIONS:
        r = follow_instruction(world_model, objs, text)
        assert r.mapped == {} and r.ignored == () and r.refusal is None
        probs, z = action_object_table(world_model, objs, [tokenize(text)])
        assert r.evidence_probability == float(z[0])
        for c in r.choices:
            assert c.probability == float(probs[0, c.object_index, world_model.schema_["Action"].encode(c.action)])


def test_unknown_words_are_refused_and_listed_with_suggestions(world_model):
    r = follow_instruction(world_model, TABLE, "flibber the wug")
    assert r.refusal is not None and "action, an object or an effect" in r.refusal
    assert r.choices == () and r.impossible and r.best is None
    assert r.ignored == ("flibber", "wug") and set(r.suggestions) == {"flibber", "wug"}
    d = json.loads(json.dumps(to_jsonable(r)))
    assert d["ignored"] == ["flibber", "wug"] and d["refusal"] == r.refusal and d["choices"] == []
    # A typo gets the word it was meant to be.
    r = follow_instruction(world_model, TABLE, "grapsed the ball")
    assert "grapsed" in r.ignored and "grasped" in r.suggestions["grapsed"]
    # Nothing known at all.
    r = follow_instruction(world_model, TABLE, "fetch coffee")
    assert r.refusal is not None and r.words == () and r.ignored == ("fetch", "coffee")


def test_function_words_alone_are_refused(world_model):
    words = sorted(lexicon.NON_REFERENTIAL) + ["please", "it"]
    for k in range(1, len(words) + 1):
        r = follow_instruction(world_model, TABLE, " ".join(words[:k]))
        assert r.refusal is not None and r.choices == (), words[:k]
    # One content word is enough to act.
    assert follow_instruction(world_model, TABLE, " ".join(words) + " ball").refusal is None


def test_every_ignored_word_is_listed(world_model):
    r, action, obj = _best(world_model, "rolls the red ball")
    assert r.ignored == ("red",) and "red" in r.suggestions
    assert action == "tap" and obj.endswith("circle")
    r = follow_instruction(world_model, TABLE, "pick it up please")
    assert r.ignored == ("it", "up", "please") and r.suggestions == {}  # function words: no "did you mean"


def test_non_ascii_words_are_tokens(world_model):
    nfd = unicodedata.normalize("NFD", "grasp the BÄLL")
    for text in ("grasp the bäll", nfd):
        r = follow_instruction(world_model, TABLE, text)
        assert r.ignored == ("bäll",) and "ball" in r.suggestions["bäll"], text
    assert tokenize("Ｔａｐ ｔｈｅ ｂａｌｌ") == ["ｔａｐ", "ｔｈｅ", "ｂａｌｌ"]  # full-width: tokens, unknown
    assert read_words("東京 tap", PAPER_VOCABULARY).ignored == ("東京",)


def test_a_word_node_in_any_script_is_heard(tmp_path):
    """A schema may name a word "bäll": it is learned and heard, in any case and normal form."""
    from langboot.data.dataset import Dataset
    from langboot.language.describer import describe_experiments
    from langboot.world import simulate

    vocab = tuple("bäll" if w == "ball" else w for w in PAPER_VOCABULARY)
    schema = Schema.paper(vocab)
    sim = simulate(120, seed=2)
    desc = describe_experiments(sim.records, 3, seed=2)
    words = [["bäll" if w == "ball" else w for w in s.tokens] for s in desc.sentences]
    aff = [dict(desc.records[int(i)]) for i in desc.experiment]
    m = WordAffordanceModel().fit(Dataset.from_experiences(schema, aff, words))
    r = follow_instruction(m, TABLE, unicodedata.normalize("NFD", "tap the BÄLL"))
    assert "bäll" in r.words and r.ignored == () and r.best.object.value("Shape") == "circle"


def test_lexicon_families_agree_with_the_vocabulary():
    for lemma, family in lexicon.FAMILIES.items():
        assert family and set(family) <= set(PAPER_VOCABULARY), lemma
        assert not set(family) & lexicon.NON_REFERENTIAL
        # One family names one action, or one set of effects: its members are interchangeable.
        assert len({lexicon.WORD_ACTION.get(w) for w in family}) == 1, lemma
        assert len({lexicon.WORD_EFFECTS.get(w) for w in family}) == 1, lemma
    for form, lemma in lexicon.WORD_FORMS.items():
        assert tokenize(form) == [form] and lemma in lexicon.FAMILIES
        assert form not in lexicon.INSTRUCTION_FUNCTION_WORDS
    for phrase, lemma in lexicon.PHRASES.items():
        assert len(phrase) > 1 and lemma in lexicon.FAMILIES
    # Every vocabulary word but the function words and conjunctions belongs to a family.
    rest = set(PAPER_VOCABULARY) - {w for f in lexicon.FAMILIES.values() for w in f}
    assert rest == lexicon.NON_REFERENTIAL | {"is", "and", "but"}


def test_too_many_families_hit_the_limit(world_model):
    from langboot import limits
    from langboot.errors import LimitExceededError

    with limits.override(max_evidence_terms=20), pytest.raises(LimitExceededError, match="max_evidence_terms"):
        follow_instruction(world_model, TABLE, "tap roll the ball")  # 7 x 3 = 21 terms
    assert follow_instruction(world_model, TABLE, "tap roll the ball").best.action == "tap"
