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
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from scipy.optimize import linear_sum_assignment
from sklearn.decomposition import PCA
from sklearn.metrics import adjusted_rand_score
from threadpoolctl import threadpool_limits

from langboot.data.descriptors import PERCEIVED_NODES, Descriptors
from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES
from langboot.perception.xmeans import XMeans

# Offsets of the log scale, per column (the paper's columns first, then those of the
# embodied layout, langboot.data.descriptors.EMBODIED_COLUMNS): speeds can be about 0, a
# contact can last 0 s; displacements and height gains (metres) are about 0 for an object
# that stayed put, and differences under 5 mm (the depth camera's noise, a finger's
# nudge) are not worth telling apart.
_LOG_SCALE = {"Size": (0.0, 0.0), "ObjVel": (0.05, 0.005, 0.005), "ObjHandVel": (0.05,), "HandVel": (0.05,),
              "Contact": (0.1, 0.1)}


def transform(node: str, X: np.ndarray) -> np.ndarray:
    """The descriptors of ``node`` as clustered (log scale for magnitudes, square root of
    the hue histogram)."""
    X = np.asarray(X, dtype=float)
    if node == "Color":
        # Square roots of bin frequencies (the Hellinger embedding) stabilise the
        # variance of counts: on raw frequencies, the busiest bins' noise made X-means
        # split colours (measured: the right number of colours in 5 of 20 simulated
        # runs raw, 20 of 20 with the square root).
        return np.sqrt(np.clip(X, 0.0, None))
    if node in _LOG_SCALE:
        offsets = _LOG_SCALE[node]
        if X.ndim != 2 or X.shape[1] > len(offsets):
            raise ValueError(f"descriptors of node {node!r} must have shape (n, <= {len(offsets)}); got {X.shape}")
        return np.log(np.abs(X) + np.asarray(offsets[:X.shape[1]]) + 1e-9)
    return X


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


@dataclass(frozen=True, eq=False)
class NodeClusters:
    """One node's fitted perception: what turns its descriptors into symbols.

    Attributes
    ----------
    node : str
    pca : sklearn.decomposition.PCA or None
        The projection of groups with more than ``max_dims`` descriptors.
    xmeans : XMeans
        Fitted on the (transformed, projected) descriptors of the experiences.
    names : tuple of str
        The value name of each cluster.
    """

    node: str
    pca: PCA | None
    xmeans: XMeans
    names: tuple[str, ...]

    def embed(self, X: np.ndarray) -> np.ndarray:
        """Descriptors (n, n_columns) in the space the clusters live in (:func:`transform`,
        then the projection if any)."""
        Z = transform(self.node, np.atleast_2d(np.asarray(X, dtype=float)))
        return Z if self.pca is None else self.pca.transform(Z)

    def predict(self, X: np.ndarray) -> tuple[str, ...]:
        """The symbol of each row of ``X``: the name of its nearest cluster centre, the
        rule by which k-means labelled the experiences themselves."""
        return tuple(self.names[k] for k in self.xmeans.predict(self.embed(X)))


@dataclass(frozen=True, eq=False)
class Perception:
    """Symbols the robot perceived.

    Attributes
    ----------
    records : tuple of dict
        Per experiment, the value of each affordance node (Action from the motor
        command, the others from the named clusters).
    labels : mapping of node -> ndarray of shape (n_experiments,)
        The raw cluster of each experiment.
    n_clusters : mapping of node -> int
        Number of clusters X-means chose.
    cluster_names : mapping of node -> tuple of str
        The value name given to each cluster.
    clusters : mapping of node -> NodeClusters
        The fitted clustering of each node, to perceive new experiences the same way
        (:meth:`symbols`); empty when not kept.
    """

    records: tuple[Mapping[str, str], ...]
    labels: Mapping[str, np.ndarray]
    n_clusters: Mapping[str, int]
    cluster_names: Mapping[str, tuple[str, ...]]
    clusters: Mapping[str, NodeClusters] = field(default_factory=lambda: MappingProxyType({}))

    def symbols(self, descriptors: Mapping[str, np.ndarray], nodes: Sequence[str] | None = None) -> dict[str, str]:
        """The symbol of each node (default: every perceived node) for one new
        experience's descriptors (node -> vector), by the fitted clusters.

        Raises
        ------
        ValueError
            When the clusters of a node were not kept.
        """
        out = {}
        for node in PERCEIVED_NODES if nodes is None else nodes:
            if node not in self.clusters:
                raise ValueError(f"this Perception keeps no fitted clusters of node {node!r}")
            out[node] = self.clusters[node].predict(np.atleast_2d(descriptors[node]))[0]
        return out

    def __len__(self) -> int:
        return len(self.records)

    def report(self, truth: Sequence[Mapping[str, str]]) -> ClusterReport:
        """How well the clusters match the true categories (see :class:`ClusterReport`)."""
        if len(truth) != len(self.records):
            raise ValueError(f"got {len(truth)} true records for {len(self.records)} experiments")
        rows = []
        for node in PERCEIVED_NODES:
            true = np.array([r[node] for r in truth])
            named = np.array([r[node] for r in self.records])
            rows.append(ClusterScore(
                node=node,
                n_true=len(np.unique(true)),
                n_found=int(self.n_clusters[node]),
                ari=float(adjusted_rand_score(true, self.labels[node])),
                agreement=float((true == named).mean()),
            ))
        return ClusterReport(tuple(rows))


@dataclass(frozen=True)
class ClusterScore:
    """One node's clustering against the truth.

    ``ari`` is the adjusted Rand index of the raw clusters (1 = the same partition,
    about 0 = chance; independent of the names); ``agreement`` the share of
    experiments whose named value is the true one.
    """

    node: str = field(metadata={"json": False})  # the key of its report's JSON
    n_true: int
    n_found: int
    ari: float
    agreement: float


def _by_node(scores: tuple[ClusterScore, ...]) -> dict[str, ClusterScore]:
    return {s.node: s for s in scores}


@dataclass(frozen=True)
class ClusterReport:
    """Per perceived node, a :class:`ClusterScore` (JSON: an object of the scores by node)."""

    scores: tuple[ClusterScore, ...] = field(metadata={"json_inline": True, "json_value": _by_node})

    def __getitem__(self, node: str) -> ClusterScore:
        for s in self.scores:
            if s.node == node:
                return s
        raise KeyError(node)

    @property
    def ari(self) -> dict[str, float]:
        """Adjusted Rand index of the discovered clusters against the true categories, per node."""
        return {s.node: s.ari for s in self.scores}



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
            fitted[node] = _cluster_group(
                node, descriptors[node], np.asarray(prototypes[node], dtype=float),
                k_max=k_max, n_init=n_init, max_dims=max_dims, rng=rng,
            )
            lab = np.asarray(fitted[node].xmeans.labels_, dtype=np.int64)
            lab.flags.writeable = False
            labels[node], n_clusters[node], names[node] = lab, int(fitted[node].xmeans.n_clusters_), fitted[node].names
    records = tuple(
        {"Action": a, **{node: names[node][labels[node][i]] for node in PERCEIVED_NODES}}
        for i, a in enumerate(actions)
    )
    return Perception(records, MappingProxyType(labels), MappingProxyType(n_clusters), MappingProxyType(names),
                      MappingProxyType(fitted))


def _cluster_group(
    node: str, X: np.ndarray, prototypes: np.ndarray, *, k_max: int, n_init: int, max_dims: int,
    rng: np.random.Generator,
) -> NodeClusters:
    """Cluster one descriptor group and name its clusters."""
    X = transform(node, X)
    protos = transform(node, prototypes)
    pca = None
    if X.shape[1] > max_dims:
        pca = PCA(n_components=max_dims, random_state=0).fit(X)
        X, protos = pca.transform(X), pca.transform(protos)
    xm = XMeans(k_max=k_max, n_init=n_init, random_state=rng).fit(X)
    node_values = PAPER_AFFORDANCE_VALUES[node]
    names = tuple(node_values[i] for i in name_clusters(xm.cluster_centers_, protos))
    return NodeClusters(node, pca, xm, names)
