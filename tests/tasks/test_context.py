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
    marginal_bag_log_likelihoods,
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
    # The same checks as WordAffordanceModel.fit: the bad value is named by row, column and word.
    bad = np.array([[0.5], [np.nan], [0.0], [1.0]])
    with pytest.raises(ValueError, match=r"word_confidences of rescoring_network must be finite probabilities; "
                                         r"got nan at row 1, column 0 \(word 'x'\)"):
        rescoring_network(ds, structure, word_confidences=bad)
    with pytest.raises(ValueError, match=r"word_confidences of rescoring_network must lie in \[0, 1\]"):
        rescoring_network(ds, structure, word_confidences=np.full((4, 1), 1.5))
    with pytest.raises(ValueError, match=r"word_confidences of rescoring_network must have shape \(4, 1\)"):
        rescoring_network(ds, structure, word_confidences=np.full((3, 1), 0.5))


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


@pytest.fixture
def net_z(net) -> BayesNet:
    # The fixture's model and a word z with no parents: p(z=1) = 0.8 whatever A is.
    schema = Schema((Variable("A", "affordance", ("a0", "a1")), Variable.word("x"), Variable.word("y"),
                     Variable.word("z")))
    structure = Structure.from_parents({"A": [], "x": ["A"], "y": ["A"], "z": []})
    cpts = {**{v: net.cpt(v) for v in ("A", "x", "y")}, "z": np.array([0.2, 0.8])}
    return BayesNet(schema, structure, cpts)


# The training experiments: a0 three times, a1 once (the marginal's weights 3/4, 1/4).
BACKGROUND = np.array([[0], [1], [0], [0]])


def test_marginal_is_the_mean_over_the_experiments(net_z):
    # {y}: p(.|a0) = 0.1 * 0.1 * 0.2, p(.|a1) = 0.8 * 0.7 * 0.2; {x, z}: 0.9 * 0.9 * 0.8, 0.2 * 0.3 * 0.8.
    pres = np.array([[False, True, False], [True, False, True]])
    lp = marginal_bag_log_likelihoods(net_z, BACKGROUND, pres)
    np.testing.assert_allclose(np.exp(lp), [0.2 * (0.75 * 0.01 + 0.25 * 0.56), 0.8 * (0.75 * 0.81 + 0.25 * 0.06)])
    # the same as averaging p(W | X_n) over the rows one by one
    per_row = [np.exp(bag_log_likelihoods(word_presence_probabilities(net_z, x[None, :])[0], pres)) for x in BACKGROUND]
    np.testing.assert_allclose(np.exp(lp), np.mean(per_row, axis=0))
    with pytest.raises(ValueError, match="background of marginal_bag_log_likelihoods"):
        marginal_bag_log_likelihoods(net_z, np.empty((0, 1), dtype=int), pres)


def test_ratio_score_known_answer(net):
    # Heard {y} (p_ASR 0.6) or {x} (0.4) while doing a0; p({y}) = 0.1475, p({x}) = 0.6225.
    nb = NBest(np.array([[False, True], [True, False]]), np.array([0.6, 0.4]))
    x0 = np.array([[0]])
    ratio = rescore_training(net, x0, [nb], lam=1.0, score="ratio", background=BACKGROUND)
    s = np.array([0.6 * 0.01 / 0.1475, 0.4 * 0.81 / 0.6225])
    np.testing.assert_allclose(ratio.weights[0], s / s.sum())
    prior = rescore_training(net, x0, [nb], lam=1.0, score="prior", background=BACKGROUND)
    np.testing.assert_allclose(prior.weights[0], np.array([0.6 * 0.1475, 0.4 * 0.6225]) / (0.0885 + 0.249))
    # lam = 2 squares the ratio; the held-out score (marginal) is the joint one whatever the score
    r2 = rescore_training(net, x0, [nb], lam=2.0, score="ratio", background=BACKGROUND)
    s2 = np.array([0.6 * (0.01 / 0.1475) ** 2, 0.4 * (0.81 / 0.6225) ** 2])
    np.testing.assert_allclose(r2.weights[0], s2 / s2.sum())
    assert ratio.marginal[0] == pytest.approx(math.log(0.33))
    # joint = prior x ratio (in the scores, before normalising)
    joint = rescore_training(net, x0, [nb], lam=1.0)
    sj = ratio.weights[0] * prior.weights[0] / nb.asr
    np.testing.assert_allclose(joint.weights[0], sj / sj.sum())
    with pytest.raises(ValueError, match="background of rescore_training is required"):
        rescore_training(net, x0, [nb], lam=1.0, score="ratio")
    with pytest.raises(ValueError, match="score of rescore_training must be one of"):
        rescore_training(net, x0, [nb], lam=1.0, score="bayes", background=BACKGROUND)


def test_ratio_ignores_a_word_without_parents(net_z):
    # {x} or {x, z}: z has no parents, so only its frequency (p(z=1) = 0.8) can choose.
    nb = NBest(np.array([[True, False, False], [True, False, True]]), np.array([0.5, 0.5]))
    for a in (0, 1):
        x = np.array([[a]])
        joint = rescore_training(net_z, x, [nb], lam=1.0)
        np.testing.assert_allclose(joint.weights[0], [0.2, 0.8])
        ratio = rescore_training(net_z, x, [nb], lam=3.0, score="ratio", background=BACKGROUND)
        np.testing.assert_allclose(ratio.weights[0], [0.5, 0.5])


def test_ratio_has_no_preference_on_average_over_the_experiments(net):
    # E over the training X of p(W | X) / p(W) is 1 for every bag: a random context
    # leaves the recognizer's ranking alone on average (lam = 1, the expected score).
    bags = np.array([[False, False], [True, False], [False, True], [True, True]])
    lpw = marginal_bag_log_likelihoods(net, BACKGROUND, bags)
    ratios = [np.exp(bag_log_likelihoods(word_presence_probabilities(net, x[None, :])[0], bags) - lpw)
              for x in BACKGROUND]
    np.testing.assert_allclose(np.mean(ratios, axis=0), np.ones(4))
    # the joint score's mean over the same contexts is the word prior itself, not flat
    joints = [np.exp(bag_log_likelihoods(word_presence_probabilities(net, x[None, :])[0], bags)) for x in BACKGROUND]
    assert np.ptp(np.mean(joints, axis=0)) > 0.3
