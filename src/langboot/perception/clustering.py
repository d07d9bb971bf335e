"""From continuous descriptors to the symbols of the network (the paper's section IV-A).

Each group of descriptors (one per perceived node: colour, shape, size, the three
velocities, contact) is clustered on its own with :class:`~langboot.perception.xmeans.XMeans`.
Before clustering, positive magnitudes whose noise grows with their value (bounding-box
axes, speeds, contact duration) are taken on a log scale, closer to Gaussian clusters,
and the hue histogram's frequencies by their square root (variance stabilising);
groups of more than ``max_dims`` descriptors (the 16-bin hue histogram, the 5 shape
descriptors) are projected on their ``max_dims`` principal components, so that the
per-cluster covariances of X-means' score can be estimated from a few hundred points.

Discovered clusters are then *named* with the schema's value names, so that the rest of
the pipeline runs on them unchanged: the centres are matched one to one with the
expected descriptor of each value (the ``prototypes`` argument, e.g.
:meth:`langboot.world.sensors.SensorModel.prototypes`)
by minimum total distance; clusters beyond the number of values take the name of the
nearest value (fewer clusters leave values unused). This is the step the paper's
authors did by hand when they called their clusters "sphere" or "fast" (their Table I);
the clustering itself never sees the names nor the true categories.

Fitting needs scikit-learn (k-means, PCA) and SciPy (the one-to-one matching); what the
fit returns (:class:`~langboot.perception.symbols.Perception`, one
:class:`~langboot.perception.symbols.NodeClusters` per node) perceives new experiences
with numpy alone (:mod:`langboot.perception.symbols`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType

import numpy as np
from scipy.optimize import linear_sum_assignment
from sklearn.decomposition import PCA
from threadpoolctl import threadpool_limits

from langboot.data.descriptors import PERCEIVED_NODES, Descriptors
from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES
from langboot.perception.symbols import ClusterReport, ClusterScore, NodeClusters, Perception, transform
from langboot.perception.xmeans import XMeans

# The result types and the transform live with the numpy-only pieces a new experience
# needs (langboot.perception.symbols); they are fitted and returned here.
__all__ = ["ClusterReport", "ClusterScore", "NodeClusters", "Perception", "name_clusters", "perceive", "transform"]


def name_clusters(centers: np.ndarray, prototypes: np.ndarray) -> np.ndarray:
    """Value index of each cluster: one-to-one nearest matching, then nearest value.

    Parameters
    ----------
    centers : ndarray of shape (k, d)
    prototypes : ndarray of shape (n_values, d)

    Returns
    -------
    ndarray of shape (k,), integer
    """
    cost = ((centers[:, None, :] - prototypes[None, :, :]) ** 2).sum(axis=2)
    names = cost.argmin(axis=1)
    rows, cols = linear_sum_assignment(cost)
    names[rows] = cols
    return names


def perceive(
    descriptors: Descriptors,
    actions: Sequence[str],
    *,
    prototypes: Mapping[str, np.ndarray],
    k_max: int = 8,
    n_init: int = 4,
    max_dims: int = 3,
    random_state: int | np.random.Generator | None = 0,
) -> Perception:
    """Cluster each descriptor group with X-means and name the clusters.

    Parameters
    ----------
    descriptors : Descriptors
        One row per experiment.
    actions : sequence of str
        The action of each experiment (a motor command: known, not perceived).
    prototypes : mapping of node -> ndarray of shape (n_values, n_columns)
        The expected descriptor of each value of each perceived node (e.g. from
        :meth:`langboot.world.sensors.SensorModel.prototypes`), used only to name the
        clusters.
    k_max : int
        Largest number of clusters tried per group.
    n_init : int
        k-means restarts per number of clusters.
    max_dims : int
        Groups with more descriptors are projected on this many principal components.
    random_state : int or numpy.random.Generator

    Returns
    -------
    Perception
    """
    if isinstance(max_dims, bool) or not isinstance(max_dims, int) or max_dims < 1:
        raise ValueError(f"the parameter max_dims of perceive must be a positive integer; got {max_dims!r} instead")
    if len(actions) != len(descriptors):
        raise ValueError(f"got {len(actions)} actions for {len(descriptors)} experiments")
    unknown = set(actions) - set(PAPER_AFFORDANCE_VALUES["Action"])
    if unknown:
        raise ValueError(f"unknown actions {sorted(unknown)} (known: {', '.join(PAPER_AFFORDANCE_VALUES['Action'])})")
    missing = [n for n in PERCEIVED_NODES if n not in prototypes]
    if missing:
        raise ValueError(f"the parameter prototypes of perceive has no prototypes of {', '.join(missing)}")
    rng = random_state if isinstance(random_state, np.random.Generator) else np.random.default_rng(random_state)
    labels, n_clusters, names, fitted = {}, {}, {}, {}
    with threadpool_limits(limits=1):  # see XMeans.fit: small problems, costly thread pools
        for node in PERCEIVED_NODES:
            fitted[node], lab = _cluster_group(
                node, descriptors[node], np.asarray(prototypes[node], dtype=float),
                k_max=k_max, n_init=n_init, max_dims=max_dims, rng=rng,
            )
            lab = np.asarray(lab, dtype=np.int64)
            lab.flags.writeable = False
            labels[node], n_clusters[node], names[node] = lab, len(fitted[node].centers), fitted[node].names
    records = tuple(
        {"Action": a, **{node: names[node][labels[node][i]] for node in PERCEIVED_NODES}}
        for i, a in enumerate(actions)
    )
    return Perception(records, MappingProxyType(labels), MappingProxyType(n_clusters), MappingProxyType(names),
                      MappingProxyType(fitted))


def _cluster_group(
    node: str, X: np.ndarray, prototypes: np.ndarray, *, k_max: int, n_init: int, max_dims: int,
    rng: np.random.Generator,
) -> tuple[NodeClusters, np.ndarray]:
    """Cluster one descriptor group and name its clusters: the fitted clusters, and the
    cluster of each row of ``X``."""
    X = transform(node, X)
    protos = transform(node, prototypes)
    mean = components = None
    if X.shape[1] > max_dims:
        pca = PCA(n_components=max_dims, random_state=0).fit(X)
        X, protos = pca.transform(X), pca.transform(protos)
        mean, components = pca.mean_, pca.components_
    xm = XMeans(k_max=k_max, n_init=n_init, random_state=rng).fit(X)
    node_values = PAPER_AFFORDANCE_VALUES[node]
    names = tuple(node_values[i] for i in name_clusters(xm.cluster_centers_, protos))
    return NodeClusters(node, xm.cluster_centers_, names, mean=mean, components=components), xm.labels_
