"""The names of the paper's experimental conditions, spelled once.

The paper learns four networks: descriptions {labeled, recognized} x topology {with,
without affordances} (its Table VI). Every module that names a condition uses these.
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import StrEnum
from types import MappingProxyType


class Topology(StrEnum):
    """Whether the word nodes may take affordance nodes as parents (the paper's baseline: not)."""

    WITH_AFFORDANCES = "with_affordances"
    WITHOUT_AFFORDANCES = "without_affordances"

    @property
    def with_affordances(self) -> bool:
        """The ``with_affordances`` setting of :class:`langboot.bn.WordAffordanceModel`."""
        return self is Topology.WITH_AFFORDANCES

    @property
    def label(self) -> str:
        """For people: "with affordances" / "without affordances"."""
        return self.value.replace("_", " ")


#: The descriptions of the paper's two training sets.
LABELED = "labeled"
RECOGNIZED = "recognized"

#: Topology name -> ``with_affordances``, in the paper's row order.
TOPOLOGIES: Mapping[str, bool] = MappingProxyType({t.value: t.with_affordances for t in Topology})
