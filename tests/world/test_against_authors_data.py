"""The world's rules checked against the authors' data (read from ../shared, never copied).

The rules were written from the authors' experiments; these tests measure how well
they restate them: the describer's choice of effect phrase and conjunction from the
affordance values, and the instructions' ground truth against the human judges.
"""

import pytest

from langboot.data.lexicon import EFFECT_WORD_CONCEPTS
from langboot.world import effect_concept, ground_truth, is_usual

pytestmark = pytest.mark.shared


def test_effect_phrase_and_conjunction_match_every_authors_description(corpus):
    ds = corpus.labeled
    names = corpus.schema.affordance_names
    for rec, bag in zip(ds.records(), ds.bags(), strict=True):
        r = dict(zip(names, rec[: len(names)], strict=True))
        concept = effect_concept(r["Action"], r["Shape"], r)
        assert ("and" if is_usual(r["Action"], concept) else "but") in bag, (r, sorted(bag))
        for w in bag & set(EFFECT_WORD_CONCEPTS):
            assert concept in EFFECT_WORD_CONCEPTS[w], (r, w)


def test_ground_truth_agrees_with_the_judges(corpus):
    ins = corpus.instructions
    comp = ins.compatible
    agree = exact = 0
    for i, text in enumerate(ins.texts):
        truth = ground_truth(text)
        row = [(v in truth[n]) == bool(comp[i, j]) for j, (n, v) in enumerate(ins.columns)]
        agree += sum(row)
        exact += all(row)
    # measured: 629 of 636 judged values (98.9%), 48 of 53 instructions exactly; the
    # judges differ where they read "pokes" as a tap or let big balls move when grasped
    assert agree / comp.size > 0.97
    assert exact >= 45


def test_rules_restate_the_authors_experiments(corpus):
    """Per (action, shape, size), the share of each effect in the authors' experiments
    against the rules' probability: total variation distance (measured: at most 0.11,
    on groups of 5 to 32 experiments)."""
    from collections import Counter, defaultdict

    from langboot.world import WorldRules

    ex = corpus.experiments
    names = ex.dataset.schema.names
    groups = defaultdict(Counter)
    for rec in ex.dataset.records():
        r = dict(zip(names, rec, strict=True))
        groups[(r["Action"], r["Shape"], r["Size"])][effect_concept(r["Action"], r["Shape"], r)] += 1
    rules = WorldRules()
    for key, counts in groups.items():
        n = sum(counts.values())
        model = rules.concept_probabilities(*key, noisy=True)
        tv = 0.5 * sum(abs(counts.get(c, 0) / n - p) for c, p in model.items())
        assert tv < 0.2, (key, n, dict(counts), model)
