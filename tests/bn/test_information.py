"""Information measures of Dirichlet CPT rows (langboot.bn.information), against brute force."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from langboot.bn import Prior, Structure, fit_cpts
from langboot.bn.information import (
    dirichlet_information,
    dirichlet_posteriors,
    expected_information_gain,
    outcome_distribution,
    predictive_entropy,
)
from langboot.data import Schema, Variable


def _entropy(p: np.ndarray, axis: int = -1) -> np.ndarray:
    return -(p * np.log(np.where(p > 0, p, 1.0))).sum(axis=axis)


def _monte_carlo_information(alpha: np.ndarray, rng: np.random.Generator, n: int = 50_000) -> float:
    """I(Y; theta) = H(E theta) - E H(theta), the expectation by sampling theta (an oracle
    independent of the digamma formula)."""
    theta = rng.dirichlet(alpha, size=n)
    return float(_entropy(alpha / alpha.sum()) - _entropy(theta).mean())


@pytest.mark.parametrize("alpha", [[1.0, 1.0], [0.5, 2.0, 3.0], [5.0, 0.2, 0.2], [30.0, 1.0, 1.0, 1.0]])
def test_dirichlet_information_matches_sampling(alpha):
    alpha = np.array(alpha)
    exact = float(dirichlet_information(alpha))
    assert exact == pytest.approx(_monte_carlo_information(alpha, np.random.default_rng(0)), abs=4e-3)
    assert 0 <= exact < np.log(len(alpha))


def test_dirichlet_information_beta_1_1_known_answer():
    # H(1/2, 1/2) = log 2; E H(theta) for theta ~ Beta(1, 1) is 1/2 (integral of -t log t - (1-t) log(1-t)).
    assert float(dirichlet_information(np.array([1.0, 1.0]))) == pytest.approx(np.log(2) - 0.5, abs=1e-12)


def test_dirichlet_information_falls_with_data_and_with_determinism():
    unseen = dirichlet_information(np.full(3, 1 / 6))
    mixed_10 = dirichlet_information(np.array([5.0, 5.0, 0.0]) + 1 / 6)
    mixed_100 = dirichlet_information(np.array([50.0, 50.0, 0.0]) + 1 / 6)
    same_100 = dirichlet_information(np.array([100.0, 0.0, 0.0]) + 1 / 6)
    assert unseen > mixed_10 > mixed_100 > same_100 > 0
    # A tiny prior (pseudo counts 1/100): one draw settles almost all of the uncertainty.
    assert float(dirichlet_information(np.full(3, 0.01))) > 0.95 * np.log(3)
    # Ten times the data, roughly a tenth of the information (the 1/n rate).
    assert 5 < float(mixed_10 / mixed_100) < 15


def test_dirichlet_information_rejects_bad_alpha():
    with pytest.raises(ValueError, match="positive and finite"):
        dirichlet_information(np.array([1.0, 0.0]))
    with pytest.raises(ValueError, match="at least 2 values"):
        dirichlet_information(np.array([1.0]))


def _chain():
    """A (binary, fixed) -> Y1 (binary) -> Y2 (ternary, parents A and Y1)."""
    schema = Schema((Variable("A", "affordance", ("a0", "a1")), Variable("Y1", "affordance", ("u", "v")),
                     Variable("Y2", "affordance", ("x", "y", "z"))))
    structure = Structure.from_parents({"A": (), "Y1": ("A",), "Y2": ("A", "Y1")}, schema)
    return schema, structure


def _random_data(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 2, n)
    y1 = (rng.random(n) < np.where(a == 0, 0.9, 0.4)).astype(int)
    y2 = np.where(y1 == 0, rng.integers(0, 3, n), 2 * (rng.random(n) < 0.2))
    return np.stack([a, y1, y2], axis=1)


def test_posteriors_are_the_fitted_cpts_counts():
    schema, structure = _chain()
    data = _random_data(60, 1)
    priors = {n: Prior.bdeu(1.0) for n in schema.names}
    alphas = dirichlet_posteriors(data, schema, structure, priors)
    cpts = fit_cpts(data, schema, structure, priors)
    for node in schema.names:
        np.testing.assert_allclose(alphas[node] / alphas[node].sum(-1, keepdims=True), cpts[node], atol=1e-12)
    # counts + pseudo counts: the Y2 row (a1, v) holds the examples with A = a1 and Y1 = v.
    sel = (data[:, 0] == 1) & (data[:, 1] == 1)
    want = np.bincount(data[sel, 2], minlength=3) + 1.0 / (4 * 3)
    np.testing.assert_allclose(alphas["Y2"][1, 1], want)


def test_posteriors_need_a_proper_prior():
    schema, structure = _chain()
    with pytest.raises(ValueError, match="'Y1' has a maximum-likelihood prior"):
        dirichlet_posteriors(_random_data(10, 0), schema, structure, {"Y1": Prior.ml()}, ["Y1"])


def test_outcome_distribution_is_the_product_of_the_cpts():
    schema, structure = _chain()
    data = _random_data(80, 2)
    cpts = fit_cpts(data, schema, structure, {n: Prior.bdeu(1.0) for n in schema.names})
    for a in (0, 1):
        joint = outcome_distribution(cpts, structure, {"A": a}, ["Y1", "Y2"])
        want = np.array([[cpts["Y1"][a, u] * cpts["Y2"][a, u, x] for x in range(3)] for u in range(2)])
        np.testing.assert_allclose(joint, want, atol=1e-15)
        np.testing.assert_allclose(outcome_distribution(cpts, structure, {"A": a}, ["Y2", "Y1"]), want.T)
        assert predictive_entropy(cpts, structure, {"A": a}, ["Y1", "Y2"]) == pytest.approx(
            float(_entropy(want.ravel())))


def test_outcome_distribution_names_a_missing_parent():
    schema, structure = _chain()
    cpts = fit_cpts(_random_data(10, 0), schema, structure, {n: Prior.bdeu(1.0) for n in schema.names})
    with pytest.raises(ValueError, match="parent 'Y1' of the outcome node 'Y2' is neither fixed nor an outcome"):
        outcome_distribution(cpts, structure, {"A": 0}, ["Y2"])
    with pytest.raises(ValueError, match="both fixed and outcomes"):
        outcome_distribution(cpts, structure, {"A": 0, "Y1": 0}, ["Y1", "Y2"])


def test_expected_information_gain_matches_brute_force():
    """EIG = H(Y | A) - E_theta H(Y | A, theta) on the joint outcome (Y1, Y2), the expectation
    by sampling every CPT row: checks the chain-rule decomposition of the module."""
    schema, structure = _chain()
    data = _random_data(25, 3)
    alphas = dirichlet_posteriors(data, schema, structure, {n: Prior.bdeu(1.0) for n in schema.names},
                                  ["Y1", "Y2"])
    rng = np.random.default_rng(7)
    n = 40_000
    for a in (0, 1):
        t1 = rng.dirichlet(alphas["Y1"][a], size=n)  # (n, 2)
        t2 = np.stack([rng.dirichlet(alphas["Y2"][a, u], size=n) for u in range(2)], axis=1)  # (n, 2, 3)
        joint = t1[:, :, None] * t2  # (n, 2, 3)
        mean = joint.mean(axis=0)
        brute = float(_entropy(mean.ravel()) - _entropy(joint.reshape(n, -1)).mean())
        eig = expected_information_gain(alphas, structure, {"A": a}, ["Y1", "Y2"])
        assert eig == pytest.approx(brute, abs=5e-3)


def test_unseen_cell_is_worth_more_than_a_sampled_deterministic_one_and_symmetric_cells_tie():
    schema = Schema((Variable("A", "affordance", ("a0", "a1", "a2", "a3")), Variable("Y", "affordance",
                                                                                     ("u", "v", "w"))))
    structure = Structure.from_parents({"A": (), "Y": ("A",)}, schema)
    # a0: 50 times, always u; a1 and a2: 5 times each, the same mixed results; a3: never.
    rows = [[0, 0]] * 50 + [[1, 0], [1, 1], [1, 1], [1, 2], [1, 0]] + [[2, 0], [2, 1], [2, 1], [2, 2], [2, 0]]
    alphas = dirichlet_posteriors(np.array(rows), schema, structure, {"Y": Prior.bdeu(1.0)}, ["Y"])
    gain = [expected_information_gain(alphas, structure, {"A": a}, ["Y"]) for a in range(4)]
    assert gain[3] > gain[1] > gain[0]
    assert gain[1] == gain[2]  # symmetric: exactly equal
    assert gain[0] < 0.01 < gain[1]


def test_information_gain_of_independent_outcomes_adds_up():
    schema = Schema((Variable("A", "affordance", ("a0", "a1")), Variable("Y", "affordance", ("u", "v")),
                     Variable("Z", "affordance", ("u", "v", "w"))))
    structure = Structure.from_parents({"A": (), "Y": ("A",), "Z": ("A",)}, schema)
    rows = [list(r) for r in itertools.product(range(2), range(2), range(3))] * 2
    alphas = dirichlet_posteriors(np.array(rows), schema, structure, {n: Prior.bdeu(2.0) for n in "YZ"}, ["Y", "Z"])
    both = expected_information_gain(alphas, structure, {"A": 1}, ["Y", "Z"])
    one = [expected_information_gain(alphas, structure, {"A": 1}, [n]) for n in "YZ"]
    assert both == pytest.approx(sum(one), abs=1e-12)
