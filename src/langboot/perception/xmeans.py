"""X-means: k-means with the number of clusters chosen by the BIC (Pelleg & Moore 2000).

The paper's robot clustered each group of continuous descriptors with X-means (its
section IV-A). Here the k-means runs are scikit-learn's; only the model selection is
ours: for every k in ``k_min..k_max`` the best of ``n_init`` k-means runs is scored
by the BIC of the identical spherical Gaussian mixture that k-means implies, and the k
with the highest score wins.

The BIC (Pelleg & Moore, "X-means: extending K-means with efficient estimation of the
number of clusters", ICML 2000, section 3.2, with the variance estimated per
dimension, which corrects a slip of the original formula): for R points in d
dimensions in K clusters of sizes R_n, with SSE the k-means objective,

    sigma^2  = SSE / (d (R - K))                                  (pooled variance)
    log L    = sum_n R_n log(R_n / R) - R d / 2 log(2 pi sigma^2) - d (R - K) / 2
    p        = (K - 1) + K d + 1                        (weights, centres, variance)
    BIC      = log L - p / 2 log R

That score assumes every cluster is a round Gaussian of the same spread. The robot's
descriptors are not like that (a hue histogram varies mostly along one or two
directions: light shifts mass between neighbouring bins), and the spherical score then
splits every colour in two. The default score (``covariance="full"``) is therefore the
BIC of a Gaussian mixture whose components each have their own full covariance,
evaluated at the k-means partition (hard assignments)::

    log L    = sum_n [ R_n log(R_n / R) - R_n / 2 log det(2 pi S_n) - R_n d / 2 ]
    p        = (K - 1) + K d + K d (d + 1) / 2

with S_n the maximum-likelihood covariance of cluster n (plus a tiny ridge). It needs
a few points per parameter: use it on low-dimensional groups (the perception stage
projects larger groups on their principal components first).

Pelleg & Moore grow k by splitting centres; with the few hundred points per group of
this problem an exhaustive scan over k is cheap and finds the same optimum of the same
score without the splitting heuristic.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import sparse
from sklearn.base import BaseEstimator, ClusterMixin
from sklearn.cluster import KMeans
from sklearn.exceptions import ConvergenceWarning
from sklearn.exceptions import NotFittedError as SklearnNotFittedError
from sklearn.utils.validation import validate_data
from threadpoolctl import threadpool_limits

from langboot._frozen import FrozenMapping
from langboot.errors import NotFittedError


class XMeansNotFittedError(NotFittedError, SklearnNotFittedError):
    """langboot's :class:`~langboot.errors.NotFittedError` that is scikit-learn's too."""


def clustering_bic(X: np.ndarray, labels: np.ndarray, centers: np.ndarray, covariance: str = "full") -> float:
    """BIC of a k-means partition (module docstring).

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_features)
    labels : ndarray of shape (n_samples,)
        Cluster of each point, in ``0..k-1``.
    centers : ndarray of shape (k, n_features)
    covariance : {"full", "spherical"}
        Per-cluster full covariances, or Pelleg & Moore's one shared spherical variance.

    Returns
    -------
    float
        Higher is better; ``-inf`` when the model is degenerate (zero variance or
        as many clusters as points).
    """
    X = np.asarray(X, dtype=float)
    if X.ndim == 1:
        X = X[:, None]
    R, d = X.shape
    K = centers.shape[0]
    if R <= K:
        return -math.inf
    if covariance == "full":
        return _bic_full(X, labels, K)
    if covariance != "spherical":
        raise ValueError(f"the parameter covariance must be 'full' or 'spherical'; got {covariance!r} instead")
    sse = float(((X - centers[labels]) ** 2).sum())
    var = sse / (d * (R - K))
    if var <= 0:
        return -math.inf
    sizes = np.bincount(labels, minlength=K).astype(float)
    sizes = sizes[sizes > 0]
    loglik = float((sizes * np.log(sizes / R)).sum()) - R * d / 2 * math.log(2 * math.pi * var) - d * (R - K) / 2
    n_params = (K - 1) + K * d + 1
    return loglik - n_params / 2 * math.log(R)


def _bic_full(X: np.ndarray, labels: np.ndarray, K: int, ridge: float = 1e-9) -> float:
    R, d = X.shape
    # The ridge keeps the determinant finite for clusters that are flat in some
    # direction; scaled to the data so the score does not depend on units.
    ridge = ridge * max(float(X.var(axis=0).mean()), 1e-300)
    loglik = 0.0
    for k in range(K):
        Xk = X[labels == k]
        n = Xk.shape[0]
        if n <= d:  # too few points to estimate a covariance: not a usable model
            return -math.inf
        diff = Xk - Xk.mean(axis=0)
        cov = diff.T @ diff / n + ridge * np.eye(d)
        _, logdet = np.linalg.slogdet(2 * math.pi * cov)
        loglik += n * math.log(n / R) - n / 2 * logdet - n * d / 2
    n_params = (K - 1) + K * d + K * d * (d + 1) / 2
    return loglik - n_params / 2 * math.log(R)


class XMeans(ClusterMixin, BaseEstimator):
    """k-means with k chosen by the BIC (a scikit-learn clusterer).

    Parameters
    ----------
    k_min, k_max : int
        Range of numbers of clusters tried (``1 <= k_min <= k_max``).
    n_init : int
        k-means restarts per k (the best objective is kept).
    random_state : int or numpy.random.Generator, optional
        Seeds the k-means runs. A Generator is drawn from (so two fits differ); an int
        gives the same result at every fit.
    covariance : {"full", "spherical"}
        The cluster model of the BIC (see :func:`clustering_bic`).

    Attributes
    ----------
    n_clusters_ : int
    labels_ : ndarray of shape (n_samples,)
        Read-only.
    cluster_centers_ : ndarray of shape (n_clusters_, n_features)
        Read-only (:meth:`predict` uses them).
    bic_ : mapping of int -> float
        BIC of each k tried (read-only).
    n_features_in_ : int

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = np.concatenate([rng.normal(m, 0.1, (50, 2)) for m in (0, 3, 6)])
    >>> XMeans(k_max=6, random_state=0).fit(X).n_clusters_
    3
    """

    def __init__(self, *, k_min: int = 1, k_max: int = 8, n_init: int = 4,
                 random_state: int | np.random.Generator | None = None,
                 covariance: str = "full") -> None:
        self.covariance = covariance
        self.k_min = k_min
        self.k_max = k_max
        self.n_init = n_init
        self.random_state = random_state

    def _check(self) -> None:
        for name in ("k_min", "k_max", "n_init"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise ValueError(f"the parameter {name} of XMeans must be a positive integer; got {v!r} instead")
        if self.k_min > self.k_max:
            raise ValueError(
                f"the parameter k_min of XMeans must be <= k_max ({self.k_max}); got {self.k_min!r} instead"
            )
        if self.covariance not in ("full", "spherical"):
            raise ValueError(
                f"the parameter covariance of XMeans must be 'full' or 'spherical'; got {self.covariance!r} instead"
            )
        rs = self.random_state
        if not (rs is None or isinstance(rs, np.random.Generator)
                or (isinstance(rs, int | np.integer) and not isinstance(rs, bool))):
            raise ValueError(
                "the parameter random_state of XMeans must be None, an int or a numpy Generator; "
                f"got {rs!r} instead"
            )

    def _data(self, X, *, reset: bool, method: str) -> np.ndarray:
        if not sparse.issparse(X):
            X = np.asarray(X)
            if X.dtype.kind in "fiub" and X.ndim != 1:  # 1-D: scikit-learn's "Reshape your data" error
                if X.ndim != 2 or X.shape[0] < 1:
                    raise ValueError(
                        f"the parameter X of XMeans.{method} must be a non-empty 2-D array; got shape {X.shape}"
                    )
                if not np.isfinite(X).all():
                    raise ValueError(f"the parameter X of XMeans.{method} must be finite; got NaN or infinity")
        # scikit-learn's checks (dense numbers, n_features_in_) with its wording for the rest
        return validate_data(self, X, reset=reset, dtype=np.float64)

    def fit(self, X: np.ndarray, y: None = None) -> XMeans:
        """Cluster ``X`` of shape (n_samples, n_features); ``y`` is ignored. Returns ``self``."""
        self._check()
        X = self._data(X, reset=True, method="fit")
        rs = self.random_state
        seed_rng = rs if isinstance(rs, np.random.Generator) else np.random.default_rng(rs)
        n_distinct = len(np.unique(X, axis=0))
        best: tuple[float, int, np.ndarray, np.ndarray] | None = None
        bic: dict[int, float] = {}
        for k in range(self.k_min, min(self.k_max, n_distinct) + 1):
            km = KMeans(n_clusters=k, n_init=self.n_init, random_state=int(seed_rng.integers(2**31 - 1)))
            # One BLAS/OpenMP thread: on a few hundred points the thread pools cost far
            # more than they give (measured here: 3 s instead of 0.15 s per perception).
            with warnings.catch_warnings(), threadpool_limits(limits=1):
                warnings.simplefilter("ignore", ConvergenceWarning)
                km.fit(X)
            labels = km.labels_.astype(np.int64)
            score = clustering_bic(X, labels, km.cluster_centers_, self.covariance)
            bic[k] = score
            if best is None or score > best[0]:
                best = (score, k, labels, km.cluster_centers_)
        if best is None:  # fewer distinct points than k_min
            best = (-math.inf, 1, np.zeros(X.shape[0], dtype=np.int64), X.mean(axis=0, keepdims=True))
        _, n_clusters, labels, centers = best
        labels, centers = np.array(labels, dtype=np.int64), np.array(centers, dtype=np.float64)
        labels.flags.writeable = False
        centers.flags.writeable = False
        self.n_clusters_ = int(n_clusters)
        self.labels_ = labels
        self.cluster_centers_ = centers
        self.bic_ = FrozenMapping(bic)
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Nearest centre of each point of ``X``, shape (n_samples,)."""
        if not hasattr(self, "cluster_centers_"):
            raise XMeansNotFittedError("this XMeans instance is not fitted yet; call fit(X) first")
        X = self._data(X, reset=False, method="predict")
        d = ((X[:, None, :] - self.cluster_centers_[None]) ** 2).sum(axis=2)
        return d.argmin(axis=1)
