"""Recognizer scoring (METHOD section 8): known answers by hand and the authors' files."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.speech.scoring import bag_scores, pair_rows, word_accuracy


def test_word_accuracy_by_hand():
    # ref: a b c d ; hyp: a x c d e -> 1 substitution, 1 insertion, N = 4.
    acc = word_accuracy([("a", "b", "c", "d")], [("a", "x", "c", "d", "e")])
    assert (acc.n_reference, acc.substitutions, acc.deletions, acc.insertions) == (4, 1, 0, 1)
    assert acc.accuracy == pytest.approx(0.5)
    assert acc.correct == pytest.approx(0.75)


def test_word_accuracy_pools_utterances_and_handles_empty_hypotheses():
    acc = word_accuracy([("a", "b"), ("c", "d", "e")], [(), ("c", "d", "e")])
    assert (acc.n_reference, acc.deletions) == (5, 2)
    assert acc.accuracy == pytest.approx(3 / 5)
    # Accuracy can go below zero with many insertions, as in the paper's definition.
    assert word_accuracy([("a",)], [("a", "b", "c")]).accuracy == pytest.approx(-1.0)


def test_bag_scores_by_hand():
    ref = [frozenset("abc"), frozenset("ab")]
    hyp = [frozenset("abd"), frozenset("ab")]
    s = bag_scores(ref, hyp, vocabulary_size=10)
    # Utterance 1: union {a,b,c,d}: 2 correct, 1 FR (c), 1 FA (d); utterance 2 perfect.
    assert (s.correct, s.false_rejection, s.false_acceptance) == pytest.approx((4 / 6, 1 / 6, 1 / 6))
    assert (s.mean_correct, s.mean_false_rejection) == pytest.approx((0.75, 0.125))
    assert s.vocabulary_accuracy == pytest.approx((0.8 + 1.0) / 2)
    assert s.correct + s.false_rejection + s.false_acceptance == pytest.approx(1.0)


@pytest.mark.shared
def test_authors_recognized_file_paired_to_labels_gives_method_numbers(corpus):
    lab, rec = corpus.labeled, corpus.recognized
    pairing = pair_rows(lab, rec)
    assert sorted(pairing.tolist()) == list(range(len(lab)))  # a permutation
    # Paired rows describe the same experiment (same affordance values).
    aff = list(lab.schema.indices(lab.schema.affordance_names))
    np.testing.assert_array_equal(lab.data[:, aff], rec.data[pairing][:, aff])
    recb = rec.bags()
    s = bag_scores(lab.bags(), [recb[j] for j in pairing])
    # METHOD section 8: 82.3% correct, 9.2% FR, 8.5% FA pooled, 96.8% over the vocabulary.
    assert round(100 * s.correct, 1) == 82.3
    assert round(100 * s.false_rejection, 1) == 9.2
    assert round(100 * s.false_acceptance, 1) == 8.5
    assert round(100 * s.vocabulary_accuracy, 1) == 96.8


@pytest.mark.shared
def test_pairing_recovers_a_shuffle(corpus):
    lab = corpus.labeled
    perm = np.random.default_rng(0).permutation(len(lab))
    shuffled = lab.subset(perm)
    pairing = pair_rows(lab, shuffled)
    np.testing.assert_array_equal(shuffled.data[pairing], lab.data)


def test_calibration_by_hand():
    from langboot.speech.scoring import calibration

    refs = [frozenset({"a"}), frozenset({"b"})]
    conf = [{"a": 0.95, "b": 0.05}, {"a": 0.15, "b": 0.85}]
    c = calibration(refs, conf, n_bins=2)
    assert c.counts.tolist() == [2, 2]
    np.testing.assert_allclose(c.mean_confidence, [0.1, 0.9])
    np.testing.assert_allclose(c.frequency, [0.0, 1.0])
    assert c.expected_calibration_error == pytest.approx(0.1)
    assert c.brier == pytest.approx((0.05**2 * 2 + 0.15**2 + 0.15**2) / 4)
