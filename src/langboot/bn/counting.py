"""Sufficient statistics: vectorised counts of node values per parent configuration."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _check_table(size: int) -> None:
    """Refuse a count table over the ``max_table_size`` limit before allocating it."""
    from langboot import limits

    limits.check("max_table_size", size, "entries of a count table (parent configurations x child values)")


def parent_configurations(data: np.ndarray, parent_cols: Sequence[int], cards: Sequence[int]) -> tuple[np.ndarray, int]:
    """Index of each example's parent configuration (row-major over ``parent_cols``).

    Returns
    -------
    config : ndarray of shape (n_examples,)
    q : int
        Number of parent configurations.
    """
    config = np.zeros(data.shape[0], dtype=np.int64)
    q = 1
    for c in parent_cols:
        config = config * cards[c] + data[:, c]
        q *= cards[c]
    return config, q


def family_counts(
    data: np.ndarray,
    child_cols: Sequence[int],
    parent_cols: Sequence[int],
    cards: Sequence[int],
    r: int,
    soft: np.ndarray | None = None,
) -> np.ndarray:
    """Counts ``N_ijk`` for several children sharing one parent set.

    Parameters
    ----------
    data : ndarray of shape (n_examples, n_variables), int
    child_cols : sequence of int, length m
        Children, all with ``r`` values.
    parent_cols : sequence of int
        The common parent set.
    cards : sequence of int
        Cardinality of every column of ``data``.
    r : int
        Number of values of each child.
    soft : ndarray of shape (n_examples, m, r), optional
        Expected value indicators of the children (soft evidence, e.g. recognizer
        confidences); when given, counts are expected counts and ``data`` is used only
        for the parents.

    Returns
    -------
    ndarray of shape (m, q, r)
        Float counts (integers unless ``soft`` is given).
    """
    config, q = parent_configurations(data, parent_cols, cards)
    m = len(child_cols)
    if soft is None:
        flat = (config[:, None] * m + np.arange(m)[None, :]) * r + data[:, list(child_cols)]
        counts = np.bincount(flat.ravel(), minlength=q * m * r).astype(np.float64)
        return counts.reshape(q, m, r).transpose(1, 0, 2)
    out = np.zeros((q, m * r))
    np.add.at(out, config, soft.reshape(len(config), m * r))
    return out.reshape(q, m, r).transpose(1, 0, 2)


class CompressedData:
    """Examples grouped by their distinct values on the candidate-parent columns.

    Counting against a parent set then works on the ``u`` distinct rows instead of the
    ``n`` examples (the authors' 1270 descriptions share 64 distinct affordance
    configurations), with exact integer sums.

    Parameters
    ----------
    data : ndarray of shape (n_examples, n_variables), int
    key_cols : sequence of int
        The columns parents can come from.
    cards : sequence of int
        Cardinality of every column of ``data``.
    """

    def __init__(self, data: np.ndarray, key_cols: Sequence[int], cards: Sequence[int]) -> None:
        self.key_cols = list(key_cols)
        self.pos = {c: j for j, c in enumerate(self.key_cols)}
        self.cards = cards
        if self.key_cols:
            keys = data[:, self.key_cols]
            span = int(np.prod([float(cards[c]) for c in self.key_cols]))
            if span < 2**62:
                # Mixed-radix code of each row: a 1-D unique is much faster than axis=0.
                code = np.zeros(len(data), dtype=np.int64)
                for j, c in enumerate(self.key_cols):
                    code = code * cards[c] + keys[:, j]
                _, first, inv = np.unique(code, return_index=True, return_inverse=True)
                self.uniq = keys[first]
            else:
                self.uniq, inv = np.unique(keys, axis=0, return_inverse=True)
        else:
            self.uniq, inv = np.zeros((1, 0), dtype=np.int64), np.zeros(len(data), dtype=np.int64)
        self.inv = inv.reshape(-1)
        self.n_rows = self.uniq.shape[0]
        self.data = data

    def stats(self, child_cols: Sequence[int], r: int, soft: np.ndarray | None = None) -> np.ndarray:
        """Per distinct row, the (expected) count of each child value: shape (u, m * r)."""
        m = len(child_cols)
        u = self.n_rows
        if soft is None:
            flat = (self.inv[:, None] * m + np.arange(m)[None, :]) * r + self.data[:, list(child_cols)]
            return np.bincount(flat.ravel(), minlength=u * m * r).reshape(u, m * r).astype(np.float64)
        onehot = np.zeros((u, len(self.inv)))
        onehot[self.inv, np.arange(len(self.inv))] = 1.0
        return onehot @ soft.reshape(len(self.inv), m * r)

    def _configs(self, parent_cols: Sequence[int]) -> tuple[np.ndarray, int]:
        cfg = np.zeros(self.n_rows, dtype=np.int64)
        q = 1
        for c in parent_cols:
            cfg = cfg * self.cards[c] + self.uniq[:, self.pos[c]]
            q *= self.cards[c]
        return cfg, q

    def counts(self, stats: np.ndarray, m: int, r: int, parent_cols: Sequence[int]) -> np.ndarray:
        """Counts of shape (m, q, r) for one parent set (columns in any order)."""
        cfg, q = self._configs(parent_cols)
        k = stats.shape[1]
        _check_table(q * k)
        # Weighted bincount rather than a one-hot matrix product: exact integer sums and
        # no BLAS threads (which slow these tiny products down on a busy machine).
        idx = (cfg[:, None] * k + np.arange(k)[None, :]).ravel()
        out = np.bincount(idx, weights=stats.ravel(), minlength=q * k)
        return out.reshape(q, m, r).transpose(1, 0, 2)

    def extension_counts(
        self, stats: np.ndarray, m: int, r: int, parent_cols: Sequence[int], extra_cols: Sequence[int]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Counts for ``parent_cols`` plus each one of ``extra_cols``.

        Returns
        -------
        counts : ndarray of shape (n_extra, m, qmax, r)
            Zero-padded where a candidate has fewer configurations than ``qmax``.
        q : ndarray of shape (n_extra,)
            The true number of parent configurations of each extended set.
        """
        cfg, q = self._configs(parent_cols)
        ecards = np.array([self.cards[c] for c in extra_cols], dtype=np.int64)
        qmax = q * int(ecards.max())
        _check_table(len(extra_cols) * qmax * stats.shape[1])
        ext = cfg[None, :] * ecards[:, None] + self.uniq[:, [self.pos[c] for c in extra_cols]].T
        ext = ext + (np.arange(len(extra_cols)) * qmax)[:, None]  # (n_extra, u), offset per candidate
        k = stats.shape[1]
        idx = (ext[:, :, None] * k + np.arange(k)[None, None, :]).ravel()
        w = np.broadcast_to(stats, (len(extra_cols),) + stats.shape).ravel()
        out = np.bincount(idx, weights=w, minlength=len(extra_cols) * qmax * k)
        # One contiguous copy makes every later reduction over (q, r) contiguous.
        out = np.ascontiguousarray(out.reshape(len(extra_cols), qmax, m, r).transpose(0, 2, 1, 3))
        return out, q * ecards
