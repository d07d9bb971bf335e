"""Perception: continuous descriptors clustered into the network's symbols (paper IV-A)."""

from langboot.perception.clustering import (
    ClusterReport,
    ClusterScore,
    NodeClusters,
    Perception,
    name_clusters,
    perceive,
    transform,
)
from langboot.perception.xmeans import XMeans, bic_score

__all__ = ["ClusterReport", "ClusterScore", "NodeClusters", "Perception", "XMeans", "bic_score", "name_clusters",
           "perceive", "transform"]
