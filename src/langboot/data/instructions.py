"""Verbal instructions with human compatibility judgements (docs/method.md#evaluation)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from langboot.data.schema import QUERY_NODES, Schema


@dataclass(frozen=True, eq=False)
class Instructions:
    """Instructions and, per judged value, how many judges found it compatible.

    Parameters
    ----------
    texts : tuple of str
        The instructions.
    columns : tuple of (node, value) pairs
        The judged values, in file order (e.g. ``("Action", "grasp")``).
    votes : ndarray of shape (n_instructions, n_columns), integer
        Number of judges who found each value compatible.
    n_judges : int
        Judges per instruction; a value is compatible when more than half said so.
    """

    texts: tuple[str, ...]
    columns: tuple[tuple[str, str], ...]
    votes: np.ndarray
    n_judges: int = 5

    def __post_init__(self) -> None:
        votes = np.array(self.votes, dtype=np.int64, copy=True)
        if votes.size == 0:
            votes = votes.reshape(len(self.texts), len(self.columns))
        votes = votes.reshape(len(self.texts), -1)
        if votes.shape[1] != len(self.columns):
            raise ValueError(f"votes has {votes.shape[1]} columns, expected {len(self.columns)}")
        votes.flags.writeable = False
        object.__setattr__(self, "votes", votes)
        object.__setattr__(self, "texts", tuple(self.texts))
        object.__setattr__(self, "columns", tuple(tuple(c) for c in self.columns))

    def __len__(self) -> int:
        return len(self.texts)

    @property
    def compatible(self) -> np.ndarray:
        """Boolean matrix: more than half of the judges found the value compatible."""
        return self.votes > self.n_judges / 2

    def compatible_masks(self, schema: Schema, nodes: Sequence[str] = QUERY_NODES) -> np.ndarray:
        """Compatible set C of each instruction as a boolean array over ``nodes``.

        Returns
        -------
        ndarray of shape (n_instructions, card(nodes[0]), ..., card(nodes[-1]))
            Outer product of the compatible values of each node (docs/method.md#evaluation).
        """
        comp = self.compatible
        per_node = []
        for node in nodes:
            var = schema[node]
            m = np.zeros((len(self), var.cardinality), dtype=bool)
            judged = np.zeros(var.cardinality, dtype=int)
            for j, (n, value) in enumerate(self.columns):
                if n == node:
                    m[:, var.encode(value)] = comp[:, j]
                    judged[var.encode(value)] += 1
            # A value judged twice or never would silently change every score.
            if (judged != 1).any():
                k = int(np.argmax(judged != 1))
                raise ValueError(
                    f"the judged columns must cover each value of {node!r} exactly once; "
                    f"{var.values[k]!r} has {judged[k]} columns"
                )
            per_node.append(m)
        out = per_node[0]
        for m in per_node[1:]:
            out = out[..., None] & m.reshape((len(self),) + (1,) * (out.ndim - 1) + (-1,))
        return out
