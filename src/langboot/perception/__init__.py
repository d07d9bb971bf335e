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
from langboot.perception.xmeans import XMeans, clustering_bic

__all__ = ["ClusterReport", "ClusterScore", "NodeClusters", "Perception", "XMeans", "clustering_bic", "name_clusters",
           "perceive", "transform"]
