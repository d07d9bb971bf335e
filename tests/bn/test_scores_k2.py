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
    with pytest.raises(ValueError, match="parameter structure_score of WordAffordanceModel must be one of"):
        WordAffordanceModel(structure_score="mdl").fit(corpus.labeled)
    with pytest.raises(ValueError, match="max_fan_in"):
        WordAffordanceModel(max_fan_in=-1).fit(corpus.labeled)
    with pytest.raises(ValueError, match="Prior"):
        Prior("laplace")


@pytest.mark.parametrize("score", ["bdeu", "k2"])
def test_other_scores_learn_sensible_structures(corpus, score):
    m = WordAffordanceModel(structure_score=score).fit(corpus.labeled)
    assert m.structure_.parents_of("yellow") == ("Color",)
    assert m.structure_.parents_of("the") == ()


def test_compressed_counts_equal_plain_counts(corpus):
    from langboot.bn.counting import CompressedData

    ds = corpus.labeled
    cards = ds.schema.cardinalities
    words = [ds.schema.index(w) for w in ds.schema.word_names]
    key = list(range(8))
    c = CompressedData(ds.data, key, cards)
    assert c.weights.sum() == len(ds)
    stats = c.stats(words, 2)
    for parents in ([], [0], [4, 1], [0, 2, 3], [7, 6, 5, 4]):
        plain = family_counts(ds.data, words, parents, cards, 2)
        np.testing.assert_array_equal(c.counts(stats, len(words), 2, parents), plain)
    # The table's entries sum to the same counts, for hard and soft nodes alike.
    rng = np.random.default_rng(7)
    soft = rng.random((len(ds), 2))
    soft /= soft.sum(axis=1, keepdims=True)
    node, row, value, weight = c.entries([words[0], 0, words[1]], [2, 3, 2], [None, None, soft])
    assert (np.diff(node) >= 0).all() and (weight > 0).all()
    for k, (col, r) in enumerate([(words[0], 2), (0, 3)]):
        got = np.zeros((c.n_rows, r))
        np.add.at(got, (row[node == k], value[node == k]), weight[node == k])
        np.testing.assert_array_equal(got, c.stats([col], r))
    got = np.zeros((c.n_rows, 2))
    np.add.at(got, (row[node == 2], value[node == 2]), weight[node == 2])
    np.testing.assert_allclose(got, c.stats([words[1]], 2, soft[:, None, :]), rtol=1e-12)


def test_count_table_chunked_equals_whole(corpus, monkeypatch):
    """Counting in chunks of rows (large data) gives exactly the counts of one pass."""
    from langboot.bn import counting

    ds = corpus.labeled
    cards = ds.schema.cardinalities
    words = [ds.schema.index(w) for w in ds.schema.word_names]
    whole = counting.CompressedData(ds.data, range(8), cards)
    rng = np.random.default_rng(3)
    soft = rng.random((len(ds), len(words), 2))
    want_hard, want_soft = whole.stats(words, 2), whole.stats(words, 2, soft)
    monkeypatch.setattr(counting, "CHUNK_ELEMENTS", 1000)
    chunked = counting.CompressedData(ds.data, range(8), cards)
    np.testing.assert_array_equal(chunked.stats(words, 2), want_hard)
    np.testing.assert_allclose(chunked.stats(words, 2, soft), want_soft, rtol=1e-12)
    # K2 counts a level in chunks of nodes when its index array would be large: the
    # same additions in the same order with the same scores, and the same CPTs.
    model = WordAffordanceModel()
    cands, fan = model.candidates(ds.schema)
    kw = dict(candidates=cands, max_fan_in=fan, priors=model.priors(ds.schema), return_trace=True)
    monkeypatch.setattr(counting, "CHUNK_ELEMENTS", 1 << 20)
    whole_s, whole_t = k2_search(ds.data, ds.schema, **kw)
    whole_m = WordAffordanceModel().fit(ds)
    monkeypatch.setattr(counting, "CHUNK_ELEMENTS", 1000)
    chunk_s, chunk_t = k2_search(ds.data, ds.schema, **kw)
    assert chunk_s == whole_s
    for node, steps in whole_t.steps.items():
        assert [p for p, _ in chunk_t.steps[node]] == [p for p, _ in steps]
        np.testing.assert_allclose([v for _, v in chunk_t.steps[node]], [v for _, v in steps], rtol=1e-13)
    chunk_m = WordAffordanceModel().fit(ds)
    for node in ds.schema.names:
        np.testing.assert_array_equal(chunk_m.network_.cpt(node), whole_m.network_.cpt(node))


def test_count_table_sparse_joint_space_equals_dense():
    """A joint space far larger than the data groups by sorting: same table."""
    from langboot.bn.counting import CompressedData

    rng = np.random.default_rng(5)
    cards = [7] * 12 + [2]
    data = np.column_stack([rng.integers(0, 7, (300, 12)), rng.integers(0, 2, 300)])
    c = CompressedData(data, range(12), cards)  # 7**12 >> 4 * 300: the sort path
    uniq, inv = np.unique(data[:, :12], axis=0, return_inverse=True)
    np.testing.assert_array_equal(c.uniq, uniq)
    np.testing.assert_array_equal(c.inv, inv.reshape(-1))
    small = CompressedData(data[:, [0, 1, 12]], [0, 1], [7, 7, 2])  # dense path
    u2, i2 = np.unique(data[:, :2], axis=0, return_inverse=True)
    np.testing.assert_array_equal(small.uniq, u2)
    np.testing.assert_array_equal(small.inv, i2.reshape(-1))


def test_k2_score_adds_no_parent_that_changes_nothing():
    """With the K2 score a parent that splits no configuration seen leaves the score
    unchanged in exact arithmetic: it must not be added on rounding noise."""
    ds = tiny_dataset(n=500)
    data = np.array(ds.data)
    data[:, 1] = data[:, 0]  # ObjVel copies Action: given Action it splits nothing
    cards = ds.schema.cardinalities
    one = family_score(family_counts(data, [2], [0], cards, 2), "k2")[0]
    two = family_score(family_counts(data, [2], [0, 1], cards, 2), "k2")[0]
    assert two == pytest.approx(one, rel=1e-13)  # equal up to rounding
    s = k2_search(data, ds.schema, candidates={"grasps": ("Action", "ObjVel")}, max_fan_in=2, score="k2")
    assert s.parents_of("grasps") == ("Action",)
    # ... and the tie between the two (identical) candidates goes to the earliest.
    s = k2_search(data, ds.schema, candidates={"grasps": ("ObjVel", "Action")}, max_fan_in=2, score="k2")
    assert s.parents_of("grasps") == ("ObjVel",)
