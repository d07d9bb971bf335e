"""What a fitted perception is and does: descriptors to symbols with numpy alone.

:func:`langboot.perception.clustering.perceive` fits the clusters (scikit-learn's
k-means and PCA); what a new experience needs afterwards is arithmetic on the fitted
arrays: the transform of its descriptors (:func:`transform`), the projection on the
principal components, the nearest cluster centre and its name
(:class:`NodeClusters`). This module holds those pieces and the result type
(:class:`Perception`), and imports numpy only, so that a command that perceives new
episodes (``langboot act``) does not pay scikit-learn's import. Scoring the clusters
against the truth (:meth:`Perception.report`) loads scikit-learn's adjusted Rand index
when called.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from langboot.data.descriptors import PERCEIVED_NODES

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


@dataclass(frozen=True, eq=False)
class NodeClusters:
    """One node's fitted perception: what turns its descriptors into symbols.

    Attributes
    ----------
    node : str
    centers : ndarray of shape (k, d)
        The X-means cluster centres, in the space the clusters live in
        (:meth:`embed`).
    names : tuple of str
        The value name of each cluster.
    mean : ndarray of shape (n_columns,) or None
        The mean of the principal component projection of groups with more than
        ``max_dims`` descriptors (scikit-learn's ``PCA.mean_``); None: no projection.
    components : ndarray of shape (d, n_columns) or None
        Its principal axes (``PCA.components_``).
    """

    node: str
    centers: np.ndarray
    names: tuple[str, ...]
    mean: np.ndarray | None = None
    components: np.ndarray | None = None

    def __post_init__(self) -> None:
        if (self.mean is None) != (self.components is None):
            raise ValueError(f"NodeClusters of node {self.node!r}: give both mean and components, or neither")
        if len(self.names) != len(self.centers):
            raise ValueError(f"NodeClusters of node {self.node!r}: {len(self.names)} names for "
                             f"{len(self.centers)} cluster centres")
        for name in ("centers", "mean", "components"):
            a = getattr(self, name)
            if a is not None:
                a = np.array(a, dtype=float)  # a read-only copy: the clusters cannot change under the caller
                a.flags.writeable = False
                object.__setattr__(self, name, a)

    def embed(self, X: np.ndarray) -> np.ndarray:
        """Descriptors (n, n_columns) in the space the clusters live in (:func:`transform`,
        then the projection if any, computed as scikit-learn's ``PCA.transform`` does)."""
        Z = transform(self.node, np.atleast_2d(np.asarray(X, dtype=float)))
        if self.components is None:
            return Z
        assert self.mean is not None
        if Z.shape[1] != self.components.shape[1]:
            raise ValueError(f"the {self.node} descriptors have {Z.shape[1]} columns; the clusters were fitted on "
                             f"{self.components.shape[1]}")
        return Z @ self.components.T - self.mean[None, :] @ self.components.T

    def predict(self, X: np.ndarray) -> tuple[str, ...]:
        """The symbol of each row of ``X``: the name of its nearest cluster centre, the
        rule by which k-means labelled the experiences themselves."""
        Z = self.embed(X)
        if Z.shape[1] != self.centers.shape[1]:
            raise ValueError(f"the {self.node} descriptors have {Z.shape[1]} columns; the clusters were fitted on "
                             f"{self.centers.shape[1]}")
        d = ((Z[:, None, :] - self.centers[None]) ** 2).sum(axis=2)
        return tuple(self.names[k] for k in d.argmin(axis=1))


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
        from sklearn.metrics import adjusted_rand_score  # evaluation only: new episodes never need it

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
