"""The estimator's ``score`` and scikit-learn's scoring and cross-validation tools on it.

``score(X)`` is the soft accuracy: on judged instructions, the paper's number
(``evaluate(model, X).soft``); on a Dataset of descriptions, each description judged by
its own experiment's action and object. A Dataset can be split by scikit-learn (it has
``shape`` and row indexing), so ``cross_val_score`` over folds of experiments
(``GroupKFold``) runs the whole loop: clone, fit on the training rows, score the held-out
rows. Also here: the one constraint table behind every parameter check.
"""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.metrics import check_scoring
from sklearn.model_selection import GroupKFold, cross_val_score, train_test_split

from langboot.bn import Prior, WordAffordanceModel
from langboot.data import Dataset
from langboot.data.schema import QUERY_NODES
from langboot.errors import InvalidParameterError, NotFittedError
from langboot.evaluation import evaluate
from tests.helpers import tiny_dataset


@pytest.fixture(scope="module")
def experiment_of_row(corpus):
    """The authors' labeled file is description-major: row i describes experiment i % 254."""
    n_exp = len(corpus.experiments.ids)
    assert len(corpus.labeled) % n_exp == 0
    return np.arange(len(corpus.labeled)) % n_exp


def test_score_on_judged_instructions_is_the_papers_soft_accuracy(corpus, labeled_model):
    got = labeled_model.score(corpus.instructions)
    assert got == evaluate(labeled_model, corpus.instructions).soft  # the same arithmetic, bit for bit
    assert round(got, 4) == 0.9009  # Table VI, labeled, with affordances (docs/paper.md)


def test_score_on_descriptions_judges_each_by_its_own_experiment(corpus, labeled_model):
    held_out = corpus.labeled[np.arange(0, len(corpus.labeled), 97)]
    # one query per description, by hand: the posterior mass of its own action and object
    expected = []
    for row, bag in zip(held_out.data, held_out.bags(), strict=True):
        post = labeled_model.posterior(list(QUERY_NODES), words=sorted(bag))
        cell = tuple(int(row[held_out.schema.index(n)]) for n in QUERY_NODES)
        expected.append(post.probabilities[0][cell])
    assert labeled_model.score(held_out) == pytest.approx(float(np.mean(expected)), rel=1e-12)


def test_score_refuses_what_it_cannot_score(corpus, labeled_model):
    with pytest.raises(NotFittedError):
        WordAffordanceModel().score(corpus.instructions)
    with pytest.raises(ValueError, match="X of WordAffordanceModel.score must be judged Instructions or a Dataset"):
        labeled_model.score(["rises the ball"])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="holds no instructions"):
        labeled_model.score(corpus.labeled[[]])
    with pytest.raises(ValueError, match="descriptions of the model's schema"):
        labeled_model.score(tiny_dataset())


def test_check_scoring_uses_the_score_method(corpus, labeled_model):
    scorer = check_scoring(labeled_model)  # failed while "score" was a hyperparameter (a str)
    assert scorer(labeled_model, corpus.instructions) == labeled_model.score(corpus.instructions)
    assert scorer(labeled_model, corpus.labeled) == labeled_model.score(corpus.labeled)


def test_cross_val_score_over_folds_of_experiments(corpus, experiment_of_row):
    ds = corpus.labeled
    cv = GroupKFold(n_splits=4)
    estimator = WordAffordanceModel(structure_score="bdeu")
    scores = cross_val_score(estimator, ds, groups=experiment_of_row, cv=cv, error_score="raise")
    # the same loop by hand: no experiment is on both sides of a split
    by_hand = []
    for train, test in cv.split(ds.data, groups=experiment_of_row):
        assert not set(experiment_of_row[train]) & set(experiment_of_row[test])
        model = clone(estimator).fit(ds[train])
        assert model.n_examples_ == len(train) and model.settings_["structure_score"] == "bdeu"
        by_hand.append(model.score(ds[test]))
    np.testing.assert_array_equal(scores, by_hand)
    assert not hasattr(estimator, "network_")  # cross_val_score fits clones
    # the paper's judged instructions as the criterion of every fold
    on_instructions = cross_val_score(
        estimator, ds, groups=experiment_of_row, cv=cv, error_score="raise",
        scoring=lambda est, X, y=None: est.score(corpus.instructions),
    )
    np.testing.assert_array_equal(
        on_instructions,
        [clone(estimator).fit(ds[train]).score(corpus.instructions)
         for train, _ in cv.split(ds.data, groups=experiment_of_row)],
    )
    assert 0 < scores.min() and on_instructions.max() < 1


def test_a_dataset_splits_like_an_array():
    ds = tiny_dataset(n=40)
    assert ds.shape == (40, 5) == ds.data.shape
    train, test = train_test_split(ds, test_size=0.25, random_state=0)
    assert isinstance(train, Dataset) and isinstance(test, Dataset) and (len(train), len(test)) == (30, 10)
    assert sorted(map(tuple, np.concatenate([train.data, test.data]).tolist())) == sorted(
        map(tuple, ds.data.tolist()))
    rows = np.array([3, 0, 3])
    assert ds[rows] == ds.subset(rows) == ds[rows, ...] == ds[list(rows)]
    mask = ds.column("Action") == 1
    assert ds[mask] == ds.subset(np.nonzero(mask)[0]) and ds[5:9] == ds.subset(range(5, 9))
    assert len(ds[np.array([], dtype=np.int64)]) == 0 and len(ds[[]]) == 0
    with pytest.raises(TypeError, match=r"an example alone is not a Dataset; index with a list \(dataset\[\[3\]\]\)"):
        ds[3]
    with pytest.raises(TypeError, match="not iterable"):
        iter(ds)
    with pytest.raises(IndexError, match="indexed by rows only"):
        ds[rows, 0]
    with pytest.raises(IndexError, match="boolean mask over a Dataset must have shape"):
        ds[mask[:-1]]
    with pytest.raises(IndexError, match="1-D array of row numbers"):
        ds[np.array([0.5, 1.0])]


def test_one_constraint_table_for_every_hyperparameter():
    table = WordAffordanceModel._parameter_constraints
    assert list(table) == [
        "with_affordances", "structure_score", "affordance_prior", "word_prior", "max_fan_in", "ess", "non_stochastic",
    ]
    assert sorted(table) == sorted(WordAffordanceModel().get_params())
    # canonical values: a prior's string becomes a Prior, numbers their type, lists tuples
    m = WordAffordanceModel(word_prior="dirichlet:0.5", ess=2, max_fan_in=np.int64(3), non_stochastic=["Action"],
                            with_affordances=np.bool_(False))
    params = m._validated_params()
    assert params == {"with_affordances": False, "structure_score": "bic", "affordance_prior": Prior.bdeu(1.0),
                      "word_prior": Prior.dirichlet(0.5), "max_fan_in": 3, "ess": 2.0, "non_stochastic": ("Action",)}
    assert [type(params[k]) for k in ("with_affordances", "max_fan_in", "ess")] == [bool, int, float]
    # every violation has the one message format, and is both a ValueError and a TypeError (as scikit-learn's)
    for name, bad in [("with_affordances", 1), ("structure_score", "BIC"), ("affordance_prior", None),
                      ("word_prior", "dirichlet:-1"), ("max_fan_in", True), ("ess", 0), ("non_stochastic", "Action")]:
        with pytest.raises(InvalidParameterError) as info:
            WordAffordanceModel(**{name: bad}).fit(tiny_dataset())
        err = info.value
        assert isinstance(err, ValueError) and isinstance(err, TypeError)
        assert (err.owner, err.parameter, err.value) == ("WordAffordanceModel", name, bad)
        assert str(err).startswith(f"the parameter {name} of WordAffordanceModel must be {' or '.join(err.allowed)}; "
                                   f"got {bad!r} instead")
    with pytest.raises(InvalidParameterError,
                       match=r"got 'dirichlet:-1' instead \(the parameter strength of Prior must be"):
        WordAffordanceModel(word_prior="dirichlet:-1").fit(tiny_dataset())


def test_the_parameter_error_survives_pickling():
    # raised in joblib's worker processes, it is pickled back whole
    import pickle

    with pytest.raises(InvalidParameterError) as info:
        WordAffordanceModel(max_fan_in=-1).fit(tiny_dataset())
    back = pickle.loads(pickle.dumps(info.value))
    assert type(back) is InvalidParameterError and str(back) == str(info.value)
    assert (back.parameter, back.value, back.allowed) == ("max_fan_in", -1, info.value.allowed)


def test_the_estimator_page_runs_and_prints_what_it_shows(shared_data):
    """docs/estimator.md: its ``pycon`` blocks, in order, as one doctest session on the authors' data."""
    import doctest
    import re
    from pathlib import Path

    page = Path(__file__).resolve().parents[2] / "docs" / "estimator.md"
    text = page.read_text(encoding="utf-8")
    session = "\n".join(re.findall(r"^```pycon\n(.*?)^```$", text, re.S | re.M))
    test = doctest.DocTestParser().get_doctest(session, {"D": shared_data}, "docs/estimator.md", str(page), 0)
    assert len(test.examples) >= 15
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    failures: list[str] = []
    runner.run(test, out=failures.append)
    assert runner.failures == 0, "".join(failures)
