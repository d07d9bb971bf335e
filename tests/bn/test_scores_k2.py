"""Family scores and K2 on hand-checked cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from langboot.bn import Prior, Structure, WordAffordanceModel, family_score, k2_search
from langboot.bn.counting import family_counts
from langboot.bn.cpt import estimate_cpt
from tests.helpers import tiny_dataset, tiny_schema


def test_bic_by_hand():
    # Parent with 2 configs, child binary: counts [[3, 1], [0, 4]], N = 8.
    counts = np.array([[3.0, 1.0], [0.0, 4.0]])
    ll = 3 * math.log(3 / 4) + 1 * math.log(1 / 4) + 0 + 4 * math.log(1.0)
    assert family_score(counts, "bic", n_examples=8, prior=Prior.ml()) == pytest.approx(ll - 0.5 * 2 * 1 * math.log(8))
    # BDeu prior with ESS 1: pseudo count 1/(q r) = 1/4 in every cell.
    a = 0.25
    ll_b = 3 * math.log((3 + a) / (4 + 2 * a)) + math.log((1 + a) / (4 + 2 * a)) + 4 * math.log((4 + a) / (4 + 2 * a))
    assert family_score(counts, "bic", n_examples=8, prior=Prior.bdeu(1)) == pytest.approx(ll_b - math.log(8))


def test_bdeu_and_k2_scores_by_hand():
    counts = np.array([[2.0, 1.0]])  # no parents, r = 2
    lg = math.lgamma
    bdeu = lg(1) - lg(1 + 3) + lg(0.5 + 2) - lg(0.5) + lg(0.5 + 1) - lg(0.5)
    assert family_score(counts, "bdeu", ess=1.0) == pytest.approx(bdeu)
    k2 = lg(2) - lg(3 + 2) + lg(3) + lg(2)
    assert family_score(counts, "k2") == pytest.approx(k2)
    with pytest.raises(ValueError, match="score must be one of bic, bdeu, k2; got 'aic'"):
        family_score(counts, "aic")


def test_ml_cpt_has_zero_rows_for_unseen_configurations():
    cpt = estimate_cpt(np.array([[2.0, 2.0], [0.0, 0.0]]), Prior.ml())
    np.testing.assert_array_equal(cpt, [[0.5, 0.5], [0.0, 0.0]])
    smooth = estimate_cpt(np.array([[2.0, 2.0], [0.0, 0.0]]), Prior.dirichlet(1))
    np.testing.assert_allclose(smooth, [[0.5, 0.5], [0.5, 0.5]])
    bdeu = estimate_cpt(np.array([[3.0, 0.0]]), Prior.bdeu(1))
    np.testing.assert_allclose(bdeu, [[3.5 / 4, 0.5 / 4]])


def test_counts_vectorised_equal_loop():
    ds = tiny_dataset()
    cards = ds.schema.cardinalities
    got = family_counts(ds.data, [2, 3, 4], [0, 1], cards, 2)
    for k, child in enumerate([2, 3, 4]):
        want = np.zeros((4, 2))
        for row in ds.data:
            want[row[0] * 2 + row[1], row[child]] += 1
        np.testing.assert_array_equal(got[k], want)


def test_k2_on_tiny_data_finds_the_generating_arcs():
    ds = tiny_dataset(n=2000)
    model = WordAffordanceModel(non_stochastic=("Action",)).fit(ds)
    assert model.structure_.parents == {
        "Action": (),
        "ObjVel": ("Action",),
        "grasps": ("Action",),
        "rolls": ("ObjVel",),
        "the": (),
    }
    base = WordAffordanceModel(with_affordances=False).fit(ds)
    assert base.structure_.parents["ObjVel"] == ()
    assert all(len(base.structure_.parents[w]) <= 1 for w in ds.schema.word_names)


def test_k2_respects_fan_in_and_candidates():
    ds = tiny_dataset(n=2000)
    s = k2_search(ds.data, ds.schema, candidates={"rolls": ("Action",)}, max_fan_in=0)
    assert s.parents["rolls"] == ()
    s = k2_search(ds.data, ds.schema, candidates={"rolls": ("Action",)}, max_fan_in=1)
    assert s.parents["rolls"] == ("Action",)  # only candidate; it still helps (correlated)


def test_k2_tie_goes_to_earliest_candidate():
    # Two identical candidate columns: exactly tied scores; the first one listed wins.
    schema = tiny_schema()
    ds = tiny_dataset(n=500)
    data = ds.data.copy()
    data[:, 1] = data[:, 0]  # ObjVel == Action
    data[:, 3] = data[:, 0]  # rolls == Action
    s = k2_search(data, schema, candidates={"rolls": ("Action", "ObjVel")}, max_fan_in=2)
    assert s.parents["rolls"] == ("Action",)
    s = k2_search(data, schema, candidates={"rolls": ("ObjVel", "Action")}, max_fan_in=2)
    assert s.parents["rolls"] == ("ObjVel",)


def test_structure_rejects_cycles_and_unknown_parents():
    with pytest.raises(ValueError, match="directed cycle"):
        Structure((("a", ("b",)), ("b", ("a",))))
    with pytest.raises(ValueError, match="parent 'z' of 'a' is not a node"):
        Structure((("a", ("z",)),))
    s = Structure.from_parents({"b": ["a"], "a": []})
    assert s.arcs == (("a", "b"),)
    assert Structure.from_dict(s.to_dict()) == s


def test_paper_structure_properties(labeled_model, corpus):
    s = labeled_model.structure_
    schema = corpus.schema
    for n in ("Action", "Color", "Shape", "Size"):
        assert s.parents_of(n) == ()
    order = schema.names
    for child, ps in s:
        for p in ps:
            assert schema[p].kind == "affordance"
            assert order.index(p) < order.index(child)
    # The colour words are grounded in Color, sizes in Size, shapes in Shape.
    for w in ("green", "yellow", "blue"):
        assert s.parents_of(w) == ("Color",)
    for w in ("big", "small"):
        assert s.parents_of(w) == ("Size",)
    for w in ("ball", "sphere", "box", "square", "cube"):
        assert s.parents_of(w) == ("Shape",)
    for w in ("the", "robot", "he", "baltazar"):
        assert s.parents_of(w) == ()


def test_permuting_examples_changes_nothing(corpus, labeled_model):
    rng = np.random.default_rng(3)
    ds = corpus.labeled.subset(rng.permutation(len(corpus.labeled)))
    m = WordAffordanceModel().fit(ds)
    assert m.structure_ == labeled_model.structure_
    for n in m.structure_.nodes:
        np.testing.assert_allclose(m.network_.cpts[n], labeled_model.network_.cpts[n], rtol=0, atol=1e-12)


def test_duplicated_rows_equal_doubled_counts(corpus):
    # Fitting on the data twice doubles every count: ML CPTs are unchanged.
    ds = corpus.labeled
    twice = ds.subset(np.concatenate([np.arange(len(ds))] * 2))
    a = WordAffordanceModel(with_affordances=False).fit(ds)
    b = WordAffordanceModel(with_affordances=False).fit(twice)
    for w in ds.schema.word_names:
        if a.structure_.parents_of(w) == b.structure_.parents_of(w):
            np.testing.assert_allclose(a.network_.cpts[w], b.network_.cpts[w], atol=1e-12)


def test_bad_settings_are_rejected(corpus):
    with pytest.raises(ValueError, match="parameter score of WordAffordanceModel must be one of"):
        WordAffordanceModel(score="mdl").fit(corpus.labeled)
    with pytest.raises(ValueError, match="max_fan_in"):
        WordAffordanceModel(max_fan_in=-1).fit(corpus.labeled)
    with pytest.raises(ValueError, match="Prior"):
        Prior("laplace")


@pytest.mark.parametrize("score", ["bdeu", "k2"])
def test_other_scores_learn_sensible_structures(corpus, score):
    m = WordAffordanceModel(score=score).fit(corpus.labeled)
    assert m.structure_.parents_of("yellow") == ("Color",)
    assert m.structure_.parents_of("the") == ()


def test_compressed_counts_equal_plain_counts(corpus):
    from langboot.bn.counting import CompressedData

    ds = corpus.labeled
    cards = ds.schema.cardinalities
    words = [ds.schema.index(w) for w in ds.schema.word_names]
    key = list(range(8))
    c = CompressedData(ds.data, key, cards)
    stats = c.stats(words, 2)
    for parents in ([], [0], [4, 1], [0, 2, 3], [7, 6, 5, 4]):
        plain = family_counts(ds.data, words, parents, cards, 2)
        np.testing.assert_array_equal(c.counts(stats, len(words), 2, parents), plain)
    ext, qs = c.extension_counts(stats, len(words), 2, [0], [1, 6])
    for k, extra in enumerate([1, 6]):
        plain = family_counts(ds.data, words, [0, extra], cards, 2)
        q = plain.shape[1]
        assert qs[k] == q
        np.testing.assert_array_equal(ext[k][:, :q], plain)
        assert not ext[k][:, q:].any()  # padding
