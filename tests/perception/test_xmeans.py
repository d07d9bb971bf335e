"""X-means recovers the number of clusters of well-separated data."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from langboot.errors import NotFittedError
from langboot.perception import XMeans, clustering_bic


def blobs(rng, centers, sizes, sd, anisotropic=False):
    out, lab = [], []
    for k, (c, n) in enumerate(zip(centers, sizes, strict=True)):
        x = rng.normal(0.0, sd, (n, len(c)))
        if anisotropic:  # stretched along the first axis
            x[:, 0] *= 4
        out.append(np.asarray(c) + x)
        lab += [k] * n
    return np.concatenate(out), np.array(lab)


@pytest.mark.parametrize("covariance", ["full", "spherical"])
@pytest.mark.parametrize("d", [1, 2, 5])
@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_recovers_k_on_well_separated_data(k, d, covariance):
    rng = np.random.default_rng(100 * k + d)
    centers = [np.full(d, 10.0 * i) for i in range(k)]
    sizes = [40 + 30 * (i % 3) for i in range(k)]  # unequal clusters
    X, lab = blobs(rng, centers, sizes, 1.0)
    xm = XMeans(k_max=8, random_state=0, covariance=covariance).fit(X)
    assert xm.n_clusters_ == k
    from sklearn.metrics import adjusted_rand_score

    # centres 10 standard deviations apart: a point nearer another centre has probability
    # below 1e-6 per point, so exact recovery is what X-means must give, whatever the seed
    assert adjusted_rand_score(lab, xm.labels_) == 1.0
    assert set(xm.bic_) == set(range(1, 9))


def test_full_covariance_is_not_fooled_by_elongated_clusters():
    rng = np.random.default_rng(0)
    X, _ = blobs(rng, [(0, 0), (0, 30), (0, 60)], [80, 80, 80], 1.0, anisotropic=True)
    assert XMeans(k_max=8, random_state=0).fit(X).n_clusters_ == 3


def test_bic_prefers_the_true_partition():
    rng = np.random.default_rng(1)
    X, lab = blobs(rng, [(0, 0), (8, 8)], [60, 60], 1.0)
    centers = np.array([X[lab == k].mean(0) for k in range(2)])
    one = clustering_bic(X, np.zeros(len(X), dtype=int), X.mean(0, keepdims=True))
    for cov in ("full", "spherical"):
        assert clustering_bic(X, lab, centers, cov) > clustering_bic(X, np.zeros(len(X), dtype=int),
                                                           X.mean(0, keepdims=True), cov)
    assert math.isfinite(one)


def test_bic_known_value_spherical_one_cluster():
    # one cluster in 1-D: log L = -R/2 log(2 pi s2) - (R - 1)/2, s2 = SSE/(R - 1); p = 2
    X = np.array([[0.0], [1.0], [2.0], [3.0]])
    R, sse = 4, 5.0
    s2 = sse / (R - 1)
    expected = -R / 2 * math.log(2 * math.pi * s2) - (R - 1) / 2 - 2 / 2 * math.log(R)
    assert clustering_bic(X, np.zeros(4, dtype=int), X.mean(0, keepdims=True), "spherical") == pytest.approx(expected)


def test_predict_and_not_fitted():
    with pytest.raises(NotFittedError, match="not fitted"):
        XMeans().predict(np.zeros((2, 1)))
    X = np.array([[0.0], [0.1], [0.2], [10.0], [10.1], [10.2]] * 5)
    xm = XMeans(k_max=3, random_state=0).fit(X)
    assert (xm.predict(X) == xm.labels_).all()


def test_same_seed_same_result():
    X = np.random.default_rng(2).normal(size=(100, 2))
    a = XMeans(random_state=3).fit(X)
    b = XMeans(random_state=3).fit(X)
    assert a.n_clusters_ == b.n_clusters_ and (a.labels_ == b.labels_).all()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"k_min": 0}, "k_min of XMeans must be a positive integer"),
        ({"k_max": 2.5}, "k_max of XMeans must be a positive integer"),
        ({"k_min": 5, "k_max": 3}, r"k_min of XMeans must be <= k_max \(3\)"),
        ({"covariance": "diag"}, "covariance of XMeans must be 'full' or 'spherical'"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        XMeans(**kwargs).fit(np.zeros((10, 1)))


def test_bad_data():
    with pytest.raises(ValueError, match="must be finite"):
        XMeans().fit(np.array([[0.0], [np.nan]]))


def test_constant_data_is_one_cluster():
    xm = XMeans(random_state=0).fit(np.ones((20, 2)))
    assert xm.n_clusters_ == 1


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 60), st.integers(1, 3), st.integers(1, 6))
def test_labels_and_centres_are_consistent(seed, n, d, k_max):
    X = np.random.default_rng(seed).normal(size=(n, d))
    xm = XMeans(k_max=k_max, n_init=1, random_state=seed).fit(X)
    assert 1 <= xm.n_clusters_ <= k_max
    assert xm.labels_.shape == (n,) and set(xm.labels_.tolist()) <= set(range(xm.n_clusters_))
    assert xm.cluster_centers_.shape == (xm.n_clusters_, d)
