"""Perception: continuous descriptors clustered into the network's symbols (paper IV-A).

The names load lazily (PEP 562): :mod:`langboot.perception.symbols` (perceiving new
experiences with fitted clusters) needs numpy only, and importing it, or this package,
does not load scikit-learn; :func:`perceive` and :class:`XMeans` (fitting) do.
"""

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # what type checkers see; at run time __getattr__ loads each name when first used
    from langboot.perception.clustering import name_clusters, perceive
    from langboot.perception.symbols import ClusterReport, ClusterScore, NodeClusters, Perception, transform
    from langboot.perception.xmeans import XMeans, clustering_bic

# name -> the module that defines it
_EXPORTS = {
    "ClusterReport": "langboot.perception.symbols",
    "ClusterScore": "langboot.perception.symbols",
    "NodeClusters": "langboot.perception.symbols",
    "Perception": "langboot.perception.symbols",
    "transform": "langboot.perception.symbols",
    "name_clusters": "langboot.perception.clustering",
    "perceive": "langboot.perception.clustering",
    "XMeans": "langboot.perception.xmeans",
    "clustering_bic": "langboot.perception.xmeans",
}

__all__ = ["ClusterReport", "ClusterScore", "NodeClusters", "Perception", "XMeans", "clustering_bic", "name_clusters",
           "perceive", "transform"]


def __getattr__(name: str) -> object:
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'langboot.perception' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
