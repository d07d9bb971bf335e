"""Context rescoring of training N-best lists on a hand-built model (answers by hand)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from langboot.bn.network import BayesNet
from langboot.bn.structure import Structure
from langboot.data import Dataset, Schema, Variable
from langboot.tasks.context import (
    NBest,
    bag_log_likelihoods,
    context_weights,
    parent_set_differences,
    rescore_training,
    rescoring_network,
    with_words,
    word_presence_probabilities,
)


@pytest.fixture
def net() -> BayesNet:
    # One affordance node A (a0, a1) and two words; p(x=1|a0)=0.9, p(x=1|a1)=0.2,
    # p(y=1|a0)=0.1, p(y=1|a1)=0.7.
    schema = Schema((Variable("A", "affordance", ("a0", "a1")), Variable.word("x"), Variable.word("y")))
    structure = Structure.from_parents({"A": [], "x": ["A"], "y": ["A"]})
    cpts = {
        "A": np.array([0.5, 0.5]),
        "x": np.array([[0.1, 0.9], [0.8, 0.2]]),
        "y": np.array([[0.9, 0.1], [0.3, 0.7]]),
    }
    return BayesNet(schema, structure, cpts)


def test_word_presence_probabilities_read_the_cpts(net):
    p = word_presence_probabilities(net, np.array([[0], [1]]))
    np.testing.assert_allclose(p, [[0.9, 0.1], [0.2, 0.7]])


def test_bag_likelihood_counts_absent_words():
    # {y} given a0: p(x=0) p(y=1) = 0.1 * 0.1; {x}: 0.9 * 0.9; {}: 0.1 * 0.9.
    ll = bag_log_likelihoods(np.array([0.9, 0.1]), np.array([[False, True], [True, False], [False, False]]))
    np.testing.assert_allclose(np.exp(ll), [0.01, 0.81, 0.09])


def test_rescoring_known_answer(net):
    # Heard {y} (p_ASR 0.6) or {x} (0.4) while doing a0.
    nb = NBest(np.array([[False, True], [True, False]]), np.array([0.6, 0.4]))
    r = rescore_training(net, np.array([[0]]), [nb], lam=1.0)
    # scores 0.6 * 0.01 = 0.006 and 0.4 * 0.81 = 0.324
    np.testing.assert_allclose(r.weights[0], [0.006 / 0.33, 0.324 / 0.33])
    assert r.best.tolist() == [1]
    assert r.marginal[0] == pytest.approx(math.log(0.33))
    np.testing.assert_allclose(r.expected_presence([nb]), [[0.324 / 0.33, 0.006 / 0.33]])
    # lam = 0: the recognizer alone; lam = 0.5: 0.6 * 0.1 = 0.06 vs 0.4 * 0.9 = 0.36.
    np.testing.assert_allclose(rescore_training(net, np.array([[0]]), [nb], lam=0.0).weights[0], [0.6, 0.4])
    np.testing.assert_allclose(rescore_training(net, np.array([[0]]), [nb], lam=0.5).weights[0],
                               [0.06 / 0.42, 0.36 / 0.42])
    # Under a1 the context agrees with the recognizer: 0.6 * 0.8 * 0.7 vs 0.4 * 0.2 * 0.3.
    r1 = rescore_training(net, np.array([[1]]), [nb], lam=1.0)
    np.testing.assert_allclose(r1.weights[0], np.array([0.336, 0.024]) / 0.36)


def test_asr_floor_mixes_the_recognizer_back(net):
    nb = NBest(np.array([[False, True], [True, False]]), np.array([0.6, 0.4]))
    r = rescore_training(net, np.array([[0]]), [nb], lam=1.0, asr_floor=0.5)
    np.testing.assert_allclose(r.weights[0], 0.5 * np.array([0.006, 0.324]) / 0.33 + 0.5 * np.array([0.6, 0.4]))
    np.testing.assert_allclose(context_weights(nb.asr, np.log([0.01, 0.81]), 1.0, asr_floor=0.5), r.weights[0])


def test_batch_equals_single_and_padding_is_inert(net):
    short = NBest(np.array([[True, True]]), np.array([1.0]))
    long = NBest(np.array([[False, True], [True, False], [False, False]]), np.array([0.5, 0.3, 0.2]))
    both = rescore_training(net, np.array([[1], [0]]), [short, long], lam=2.0)
    alone = rescore_training(net, np.array([[0]]), [long], lam=2.0)
    np.testing.assert_allclose(both.weights[1], alone.weights[0])
    np.testing.assert_allclose(both.weights[0], [1.0])
    assert [len(w) for w in both.weights] == [1, 3]
    for w in both.weights:
        assert w.sum() == pytest.approx(1.0)


def test_impossible_context_falls_back_to_the_recognizer():
    schema = Schema((Variable("A", "affordance", ("a0", "a1")), Variable.word("x")))
    structure = Structure.from_parents({"A": [], "x": ["A"]})
    net = BayesNet(schema, structure, {"A": np.array([0.5, 0.5]), "x": np.array([[1.0, 0.0], [0.5, 0.5]])})
    nb = NBest(np.array([[True], [True]]), np.array([0.7, 0.3]))  # both say x, impossible under a0
    r = rescore_training(net, np.array([[0]]), [nb], lam=1.0)
    np.testing.assert_allclose(r.weights[0], [0.7, 0.3])
    assert r.marginal[0] == -np.inf


def test_rescoring_network_smooths_counts():
    schema = Schema((Variable("A", "affordance", ("a0", "a1")), Variable.word("x")))
    ds = Dataset(schema, np.array([[0, 1], [0, 1], [0, 0], [1, 0]]))
    structure = Structure.from_parents({"A": [], "x": ["A"]})
    net = rescoring_network(ds, structure, alpha=0.5)
    # a0: 2 of 3 say x -> (2 + .5) / (3 + 1); a1: 0 of 1 -> .5 / 2
    np.testing.assert_allclose(net.cpt("x")[:, 1], [2.5 / 4, 0.5 / 2])
    soft = rescoring_network(ds, structure, word_confidences=np.array([[0.5], [1.0], [0.0], [1.0]]), alpha=0.5)
    np.testing.assert_allclose(soft.cpt("x")[:, 1], [2.0 / 4, 1.5 / 2])
    with pytest.raises(ValueError, match="alpha of rescoring_network must be > 0"):
        rescoring_network(ds, structure, alpha=0.0)


def test_with_words_and_parent_set_differences():
    schema = Schema((Variable("A", "affordance", ("a0", "a1")), Variable.word("x"), Variable.word("y")))
    ds = Dataset(schema, np.array([[0, 1, 0], [1, 0, 0]]))
    new = with_words(ds, np.array([[0, 1], [1, 1]]))
    assert new.bags() == [frozenset({"y"}), frozenset({"x", "y"})]
    assert new.column("A").tolist() == [0, 1]
    a = Structure.from_parents({"A": [], "x": ["A"], "y": []})
    b = Structure.from_parents({"A": [], "x": ["A"], "y": ["A"]})
    assert parent_set_differences(a, b, ("x", "y")) == {"y": ((), ("A",))}


def test_nbest_validation():
    with pytest.raises(ValueError, match="presence and asr of NBest"):
        NBest(np.zeros((2, 3), dtype=bool), np.array([1.0]))
    with pytest.raises(ValueError, match="asr of NBest must be non-negative"):
        NBest(np.zeros((1, 3), dtype=bool), np.array([-1.0]))
    nb = NBest.from_hypotheses([(("x", "zzz"), 2.0), ((), 2.0)], ("x", "y"))
    assert nb.presence.tolist() == [[True, False], [False, False]]
    assert nb.asr.tolist() == [0.5, 0.5]
    with pytest.raises(ValueError, match="lam of context_weights must be >= 0"):
        context_weights(nb.asr, np.zeros(2), -1.0)
