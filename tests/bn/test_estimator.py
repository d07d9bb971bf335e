"""WordAffordanceModel and XMeans follow scikit-learn's estimator contract, so that
scikit-learn's tools (clone, pipelines, model selection) work on them.

Checked with scikit-learn's own tools: ``sklearn.base.clone``,
``sklearn.utils.validation.check_is_fitted`` and the checks of
``sklearn.utils.estimator_checks`` that apply.

Which estimator checks apply to WordAffordanceModel: the API checks that need no data
(cloning, repr, constructor stores its arguments only, defaults are immutable values,
get_params/set_params round trips, no errors in __init__/set_params, tags). The others
fit the estimator on numeric ``(X, y)`` matrices (finite/NaN/sparse/dtype/1-D checks,
n_features_in_, predict/transform methods, sample weights, pickling after fit on X): its
``fit`` takes a :class:`~langboot.data.Dataset` (schema + discrete data) and it has no
``predict``; its ``score`` and scikit-learn's scoring and cross-validation tools are
tested in ``tests/bn/test_estimator_scoring.py``; their intent (fit returns self, does not change the parameters,
NaN rejected, unfitted use refused, idempotent fit) is tested here on Datasets. XMeans,
a plain clusterer on ``X``, passes every check of ``check_estimator``.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import sklearn
from sklearn.base import clone
from sklearn.exceptions import NotFittedError as SklearnNotFittedError
from sklearn.utils import estimator_checks
from sklearn.utils.validation import check_is_fitted

from langboot.bn import Prior, WordAffordanceModel
from langboot.bn.model import word_evidence
from langboot.errors import InvalidParameterError, NotFittedError, UnknownValueError
from langboot.perception import XMeans
from tests.helpers import tiny_dataset, tiny_schema

API_CHECKS = (
    "check_estimator_cloneable",
    "check_estimator_repr",
    "check_no_attributes_set_in_init",
    "check_parameters_default_constructible",
    "check_get_params_invariance",
    "check_set_params",
    "check_do_not_raise_errors_in_init_or_set_params",
    "check_estimator_tags_renamed",
    "check_valid_tag_types",
)


@pytest.fixture(scope="module")
def fitted():
    return WordAffordanceModel(non_stochastic=("Action",)).fit(tiny_dataset())


@pytest.mark.parametrize("check", API_CHECKS)
def test_sklearn_api_checks(check):
    # check_set_params warns (as scikit-learn recommends) only if set_params validated;
    # ours does not, so no warning is expected either.
    getattr(estimator_checks, check)("WordAffordanceModel", WordAffordanceModel(with_affordances=False))


def test_constructor_stores_its_arguments_unchanged():
    ns = ["Action"]  # a list: stored as given, made a tuple only in settings_
    prior = Prior.dirichlet(0.5)
    m = WordAffordanceModel(non_stochastic=ns, word_prior=prior, max_fan_in=3)
    assert m.non_stochastic is ns and m.word_prior is prior and m.max_fan_in == 3
    assert not [k for k in vars(m) if k.endswith("_")]
    with pytest.raises(TypeError):
        WordAffordanceModel(True)  # type: ignore[misc]  # keyword-only


def test_clone_get_params_set_params(fitted):
    params = fitted.get_params(deep=True)
    assert params == fitted.get_params(deep=False) == {
        "with_affordances": True, "structure_score": "bic", "affordance_prior": "bdeu:1", "word_prior": "ml",
        "max_fan_in": 10, "ess": 1.0, "non_stochastic": ("Action",),
    }
    c = clone(fitted)
    assert type(c) is WordAffordanceModel and c.get_params() == params
    assert not hasattr(c, "network_")  # clone is unfitted
    with pytest.raises(NotFittedError):
        c.posterior(["Action"])
    assert c.set_params(structure_score="k2", max_fan_in=2) is c
    assert c.get_params()["structure_score"] == "k2" and fitted.structure_score == "bic"
    assert repr(c) == "WordAffordanceModel(max_fan_in=2, non_stochastic=('Action',), structure_score='k2')"
    with pytest.raises(UnknownValueError,
                       match="unknown parameter 'structure_scor' of WordAffordanceModel.*did you mean 'structure_sc"):
        c.set_params(structure_scor="bic")
    # the old name is no parameter: score is the method scikit-learn calls
    with pytest.raises(UnknownValueError, match="unknown parameter 'score' of WordAffordanceModel"):
        c.set_params(score="bic")
    assert callable(c.score)
    # the returned dict is a copy
    params["structure_score"] = "k2"
    assert fitted.structure_score == "bic"


def test_fit_returns_self_records_its_settings_and_keeps_the_parameters():
    ds = tiny_dataset()
    m = WordAffordanceModel(non_stochastic=["Action"], affordance_prior="bdeu:2")
    before = m.get_params()
    assert m.fit(ds) is m
    assert m.get_params() == before  # fit changes no parameter
    assert dict(m.settings_) == {
        "with_affordances": True, "structure_score": "bic", "affordance_prior": Prior.bdeu(2.0),
        "word_prior": Prior.ml(),
        "max_fan_in": 10, "ess": 1.0, "non_stochastic": ("Action",),
    }
    assert m.to_dict()["settings"]["affordance_prior"] == {"kind": "bdeu", "strength": 2.0}
    first = m.posterior(["ObjVel"], words="rolls").probabilities.copy()
    # parameters changed after fit change nothing until the next fit (and the saved settings are fit's)
    m.set_params(word_prior="dirichlet:5", with_affordances=False)
    np.testing.assert_array_equal(m.posterior(["ObjVel"], words="rolls").probabilities, first)
    assert m.to_dict()["settings"]["word_prior"] == {"kind": "ml", "strength": 0.0}
    m.fit(ds)
    assert m.settings_["word_prior"] == Prior.dirichlet(5.0)
    # fitting twice on the same data is idempotent
    again = WordAffordanceModel(non_stochastic=["Action"], affordance_prior="bdeu:2").fit(ds).fit(ds)
    np.testing.assert_array_equal(again.posterior(["ObjVel"], words="rolls").probabilities, first)


def test_fit_parameters_keeps_the_given_structure(fitted):
    from langboot.bn import Structure

    ds = tiny_dataset(seed=1)
    empty = Structure.empty(tiny_schema().names)
    m = WordAffordanceModel().fit_parameters(ds, empty)
    assert m.structure_ == empty  # no structure search
    assert WordAffordanceModel().fit(ds).structure_ != empty
    # the CPTs are fitted: the marginal frequency of each node
    np.testing.assert_allclose(m.network_.cpts["grasps"], np.bincount(ds.column("grasps"), minlength=2) / len(ds))
    with pytest.raises(ValueError, match="parameter structure of WordAffordanceModel.fit_parameters must be"):
        WordAffordanceModel().fit_parameters(ds, {"Action": ()})  # type: ignore[arg-type]
    assert not hasattr(WordAffordanceModel, "fit_structure")


def test_nan_and_bad_input_are_rejected(fitted):
    ds = tiny_dataset()
    conf = np.full((len(ds), 3), 0.5)
    conf[7, 1] = np.nan
    with pytest.raises(ValueError, match=r"word_confidences of WordAffordanceModel.fit must be finite probabilities; "
                                         r"got nan at row 7, column 1 \(word 'rolls'\)"):
        WordAffordanceModel().fit(ds, word_confidences=conf)
    conf[7, 1] = np.inf
    with pytest.raises(ValueError, match="must be finite"):
        WordAffordanceModel().fit(ds, word_confidences=conf)
    with pytest.raises(ValueError, match="dataset of WordAffordanceModel.fit must be a langboot Dataset; got ndarray"):
        WordAffordanceModel().fit(ds.data)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="hard evidence on 'Action' must be value indices"):
        fitted.posterior(["ObjVel"], evidence={"Action": float("nan")})  # type: ignore[dict-item]
    with pytest.raises(ValueError, match="hard evidence on 'Action' must be value indices"):
        fitted.posterior_batch(["ObjVel"], ["rolls", "rolls"], evidence={"Action": np.array([0.0, 0.5])})
    with pytest.raises(ValueError, match="soft evidence on 'Action' must be finite"):
        fitted.posterior(["ObjVel"], soft_evidence={"Action": [np.nan, 1.0]})
    for bad, match in [
        ({"structure_score": "nope"}, "the parameter structure_score of WordAffordanceModel must be one of 'bic', "
                                      "'bdeu', 'k2'; got 'nope' instead"),
        ({"ess": float("nan")}, r"the parameter ess of WordAffordanceModel must be a real number in the range "
                                r"\(0, inf\); got nan instead"),
        ({"ess": float("inf")}, "ess of WordAffordanceModel must be a real number in the range"),
        ({"with_affordances": "yes"}, "the parameter with_affordances of WordAffordanceModel must be a bool; "
                                      "got 'yes' instead"),
        ({"word_prior": 3}, "the parameter word_prior of WordAffordanceModel must be a Prior or a str in "
                            "Prior.parse's notation .*; got 3 instead$"),
        ({"word_prior": "flat"}, "word_prior of WordAffordanceModel must be a Prior or .*; got 'flat' instead "
                                 r"\(the parameter kind of Prior"),
        ({"max_fan_in": -1}, r"max_fan_in of WordAffordanceModel must be an int in the range \[0, inf\); got -1"),
        ({"max_fan_in": 2.0}, "max_fan_in of WordAffordanceModel must be an int"),
        ({"non_stochastic": "Action"}, "non_stochastic of WordAffordanceModel must be a sequence of node names"),
    ]:
        with pytest.raises(InvalidParameterError, match=match):
            WordAffordanceModel(**bad).fit(ds)
    # integral floats are indices: 1.0 is value 1
    a = fitted.posterior(["ObjVel"], evidence={"Action": 1.0}).probabilities  # type: ignore[dict-item]
    np.testing.assert_array_equal(a, fitted.posterior(["ObjVel"], evidence={"Action": "tap"}).probabilities)


def test_unfitted_use_and_check_is_fitted(fitted):
    m = WordAffordanceModel()
    with pytest.raises(SklearnNotFittedError):
        check_is_fitted(m)
    check_is_fitted(fitted)
    for use in (lambda: m.posterior(["Action"]), lambda: m.posterior_batch(["Action"], ["x"]),
                lambda: m.to_dict(), lambda: m.engine, lambda: m.vocabulary, lambda: m.words("x")):
        with pytest.raises(NotFittedError, match="this WordAffordanceModel is not fitted yet; call fit"):
            use()
    assert issubclass(NotFittedError, ValueError) and issubclass(NotFittedError, AttributeError)
    with pytest.raises(NotFittedError, match="not fitted"):
        XMeans().predict(np.zeros((2, 1)))
    with pytest.raises(SklearnNotFittedError):  # the same error is scikit-learn's too
        XMeans().predict(np.zeros((2, 1)))


def test_posteriors_are_labelled_and_read_only(fitted):
    p = fitted.posterior(["Action", "ObjVel"], words="rolls")
    assert p.labels == (("grasp", "tap"), ("slow", "fast"))
    d = p.as_dict()
    assert set(d) == {("grasp", "slow"), ("grasp", "fast"), ("tap", "slow"), ("tap", "fast")}
    assert d[("tap", "fast")] == p.probabilities[0, 1, 1]
    assert fitted.posterior(["ObjVel"]).as_dict().keys() == {"slow", "fast"}
    for arr in (p.probabilities, p.evidence_probability, p.impossible):
        assert not arr.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 0
    with pytest.raises(AttributeError):
        p.probabilities = np.zeros(3)  # type: ignore[misc]
    # a Posterior copies what it is given: the caller's array stays the caller's
    from langboot.bn import Posterior

    mine = np.array([[0.5, 0.5]])
    q = Posterior(("ObjVel",), mine, np.array([1.0]), (("slow", "fast"),))
    mine[0, 0] = 9.0
    assert q.probabilities[0, 0] == 0.5
    with pytest.raises(ValueError, match="labels of a Posterior must match its axes"):
        Posterior(("ObjVel",), mine, np.array([1.0]), (("slow",),))
    # pickling keeps them read-only
    back = pickle.loads(pickle.dumps(p))
    assert not back.probabilities.flags.writeable and back.labels == p.labels


def test_mutating_returned_objects_cannot_change_a_later_result(fitted):
    want = fitted.posterior_batch(["Action", "ObjVel"], ["rolls", "grasps the", ""])
    want_p, want_z = want.probabilities.copy(), want.evidence_probability.copy()

    # the cached word evidence: an immutable mapping of read-only arrays
    ev = word_evidence(("rolls", "grasps the", ""), fitted.vocabulary)
    with pytest.raises(TypeError):
        ev["rolls"] = np.array([-1, -1, -1])  # type: ignore[index]
    with pytest.raises(ValueError, match="read-only"):
        ev["rolls"][0] = -1
    # the network's CPTs: a read-only mapping of read-only arrays
    with pytest.raises(TypeError):
        fitted.network_.cpts["rolls"] = np.zeros((2, 2))  # type: ignore[index]
    with pytest.raises(ValueError, match="read-only"):
        fitted.network_.cpts["rolls"][0, 0] = 1.0
    with pytest.raises(TypeError):
        fitted.settings_["structure_score"] = "k2"  # type: ignore[index]
    # what is handed out as a fresh object can be changed freely: it is the caller's copy
    fitted.structure_.parents["rolls"] = ()
    fitted.candidates(fitted.schema_)[0].clear()
    fitted.get_params()["with_affordances"] = False
    fitted.to_dict()["cpts"]["rolls"][0][0] = 7.0
    np.asarray(want.probabilities).copy().fill(0)  # a writable copy is a copy

    again = fitted.posterior_batch(["Action", "ObjVel"], ["rolls", "grasps the", ""])
    np.testing.assert_array_equal(again.probabilities, want_p)
    np.testing.assert_array_equal(again.evidence_probability, want_z)
    assert fitted.structure_.parents_of("rolls") != ()


def test_pickled_model_stays_read_only(fitted):
    back = pickle.loads(pickle.dumps(fitted))
    assert not back.network_.cpts["rolls"].flags.writeable
    assert back.settings_ == fitted.settings_
    np.testing.assert_array_equal(back.posterior(["Action"], words="rolls").probabilities,
                                  fitted.posterior(["Action"], words="rolls").probabilities)


# -- XMeans ---------------------------------------------------------------------------


def test_xmeans_passes_sklearn_check_estimator():
    results = estimator_checks.check_estimator(XMeans(k_max=4, n_init=1, random_state=0), on_fail=None)
    failed = {r["check_name"]: r["status"] for r in results if r["status"] != "passed"}
    # the array-API checks run only with SCIPY_ARRAY_API=1 set before scipy is imported;
    # XMeans makes no array-API claim (its tag array_api_support is False)
    assert failed == {"check_array_api_input": "skipped"}
    assert len(results) > 40


def test_xmeans_is_a_sklearn_clusterer():
    assert isinstance(XMeans(), sklearn.base.BaseEstimator) and isinstance(XMeans(), sklearn.base.ClusterMixin)
    rng = np.random.default_rng(4)
    X = np.concatenate([rng.normal(m, 0.2, (30, 2)) for m in (0, 5)])
    xm = XMeans(k_max=4, random_state=1)
    labels = xm.fit_predict(X)
    c = clone(xm)
    assert c.get_params() == xm.get_params() and not hasattr(c, "labels_")
    assert (c.set_params(k_max=3).fit(X).labels_ == labels).all() and xm.k_max == 4
    # the fitted state is read-only: predict cannot be changed through what fit returned
    assert not xm.labels_.flags.writeable and not xm.cluster_centers_.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        xm.cluster_centers_[0] = 100.0
    with pytest.raises(TypeError):
        xm.bic_[1] = 0.0  # type: ignore[index]
    out = xm.predict(X)
    out[:] = 0  # predict returns the caller's own array
    assert (xm.predict(X) == labels).all()
