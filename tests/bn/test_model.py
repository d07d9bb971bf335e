"""The word-affordance model: persistence, zero rows, confidences, batch queries."""

from __future__ import annotations

import json

import numpy as np
import pytest

from langboot.bn import Prior, WordAffordanceModel
from langboot.errors import ModelFormatError, NotFittedError
from tests.helpers import tiny_dataset


def test_not_fitted():
    with pytest.raises(NotFittedError, match="not fitted yet"):
        WordAffordanceModel().posterior(["Action"], words="grasps")
    assert issubclass(NotFittedError, AttributeError) and issubclass(NotFittedError, ValueError)


def test_save_load_round_trip(tmp_path, labeled_model):
    path = tmp_path / "m.json"
    labeled_model.save(path)
    d = json.loads(path.read_text())
    assert d["format_version"] == 2 and d["langboot_version"]
    assert d["settings"]["structure_score"] == "bic" and "score" not in d["settings"]
    assert d["settings"]["word_prior"] == {"kind": "ml", "strength": 0.0}
    back = WordAffordanceModel.load(path)
    assert back.structure_ == labeled_model.structure_
    for n in back.structure_.nodes:
        np.testing.assert_array_equal(back.network_.cpts[n], labeled_model.network_.cpts[n])
    a = labeled_model.posterior(["Action", "Shape"], words="rises the ball")
    b = back.posterior(["Action", "Shape"], words="rises the ball")
    np.testing.assert_array_equal(a.probabilities, b.probabilities)


def test_load_rejects_bad_files(tmp_path, labeled_model):
    p = tmp_path / "x.json"
    p.write_text("{not json")
    with pytest.raises(ModelFormatError, match="x.json: not valid JSON"):
        WordAffordanceModel.load(p)
    d = labeled_model.to_dict()
    d["format_version"] = 99
    p.write_text(json.dumps(d))
    with pytest.raises(ModelFormatError, match="unsupported model format_version 99"):
        WordAffordanceModel.load(p)
    d = labeled_model.to_dict()
    d["cpts"]["yellow"] = [[0.5, 0.5]]
    p.write_text(json.dumps(d))
    with pytest.raises(ModelFormatError, match="CPT of 'yellow' has shape"):
        WordAffordanceModel.load(p)
    with pytest.raises(ModelFormatError, match="model file not found"):
        WordAffordanceModel.load(tmp_path / "missing.json")


def test_unseen_parent_configuration_zeroes_the_joint():
    # 'rolls' depends on ObjVel; train only on slow objects, so ObjVel=fast is unseen
    # for rolls: with ML word CPTs p(ObjVel = fast) becomes 0 even if rolls is not said.
    ds = tiny_dataset(n=2000)
    slow = ds.subset(np.nonzero(ds.column("ObjVel") == 0)[0])
    m = WordAffordanceModel().fit_parameters(
        slow, ds_structure := WordAffordanceModel(non_stochastic=("Action",)).fit(ds).structure_
    )
    assert ds_structure.parents_of("rolls") == ("ObjVel",)
    post = m.posterior(["ObjVel"])
    np.testing.assert_array_equal(post.probabilities[0], [1.0, 0.0])
    smooth = WordAffordanceModel(word_prior=Prior.dirichlet(1)).fit_parameters(slow, ds_structure)
    assert smooth.posterior(["ObjVel"]).probabilities[0, 1] > 0


def test_word_never_seen_is_impossible_evidence():
    ds = tiny_dataset(n=500)
    no_rolls = ds.subset(np.nonzero(ds.column("rolls") == 0)[0])
    m = WordAffordanceModel().fit(no_rolls)
    post = m.posterior(["Action"], words="rolls")
    assert post.impossible[0] and not post.probabilities.any()


def test_batch_equals_single(labeled_model):
    utts = ["rises yellow", "small grasped", "the", "ball sliding", "rolls the small cube", ""]
    batch = labeled_model.posterior_batch(["Action", "Size"], utts)
    for i, u in enumerate(utts):
        one = labeled_model.posterior(["Action", "Size"], words=u)
        np.testing.assert_allclose(batch.probabilities[i], one.probabilities[0], atol=1e-14)
        assert batch.evidence_probability[i] == pytest.approx(one.evidence_probability[0], rel=1e-12)


def test_confidences_of_zero_and_one_equal_hard_training(corpus):
    ds = corpus.labeled
    hard = WordAffordanceModel().fit(ds)
    soft = WordAffordanceModel().fit(ds, word_confidences=ds.word_matrix.astype(float))
    assert soft.structure_ == hard.structure_
    for n in hard.structure_.nodes:
        np.testing.assert_allclose(soft.network_.cpts[n], hard.network_.cpts[n], atol=1e-12)
    with pytest.raises(ValueError, match="word_confidences of WordAffordanceModel.fit must have shape"):
        WordAffordanceModel().fit(ds, word_confidences=np.zeros((3, 3)))


def test_word_confidences_at_the_extremes(labeled_model):
    vocab = labeled_model.vocabulary
    c = np.full((3, len(vocab)), np.nan)
    c[0, vocab.index("rises")] = 1.0  # certain: the hard case
    c[1, vocab.index("rises")] = 0.0  # nothing known: no evidence
    c[2, vocab.index("rises")] = 0.5
    soft = labeled_model.posterior_batch(["Action"], ["", "", ""], word_confidences=c)
    hard = labeled_model.posterior(["Action"], words="rises").probabilities[0]
    prior = labeled_model.posterior(["Action"]).probabilities[0]
    np.testing.assert_allclose(soft.probabilities[0], hard, atol=1e-14)
    np.testing.assert_allclose(soft.probabilities[1], prior, atol=1e-14)
    # Halfway: the mixture of the two, weighted by their evidence probabilities.
    z1 = labeled_model.posterior(["Action"], words="rises").evidence_probability[0]
    z0 = labeled_model.posterior(["Action"]).evidence_probability[0]
    mix = (0.5 * z1 * hard + 0.5 * z0 * prior) / (0.5 * z1 + 0.5 * z0)
    np.testing.assert_allclose(soft.probabilities[2], mix, atol=1e-12)
    with pytest.raises(ValueError, match="word_confidences must lie in"):
        labeled_model.posterior_batch(["Action"], [""], word_confidences=np.full((1, len(vocab)), 2.0))


def test_posteriors_sum_to_one_on_authors_data(labeled_model, corpus):
    post = labeled_model.posterior_batch(["Action", "Color", "Shape", "Size"], list(corpus.instructions.texts))
    sums = post.probabilities.reshape(len(post), -1).sum(axis=1)
    np.testing.assert_allclose(sums[~post.impossible], 1.0, atol=1e-12)
    assert not np.isnan(post.probabilities).any()
