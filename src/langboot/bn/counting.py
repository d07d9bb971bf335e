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


#: Largest temporary index array (elements) a counting step builds at once: large
#: inputs are processed in chunks of rows or members, so memory stays bounded while the
#: cost stays linear in the data.
CHUNK_ELEMENTS = 1 << 20


class CompressedData:
    """The table of counts everything is learned from, built in one pass over the data.

    Examples are grouped by their joint configuration on the *key* columns (the columns
    parents can come from: the affordance nodes). The table holds, per distinct
    configuration, how many examples have it and how many of them have each value of
    each other node (:meth:`stats`). Every family count of K2 and of the CPTs is then a
    reduction of this table over the configurations (:meth:`counts`,
    :func:`extension_scores`), with exact integer sums: the authors' 1270 descriptions
    share 64 distinct affordance configurations.

    Building the table is linear in the number of examples: configurations are coded in
    mixed radix and grouped by a bincount over the code (a sort only when the joint
    space is much larger than the data), and the per-configuration counts are one
    weighted bincount per chunk of rows.

    Parameters
    ----------
    data : ndarray of shape (n_examples, n_variables), int
    key_cols : sequence of int
        The columns parents can come from.
    cards : sequence of int
        Cardinality of every column of ``data``.

    Attributes
    ----------
    uniq : ndarray of shape (u, len(key_cols))
        The distinct configurations, in increasing mixed-radix code.
    inv : ndarray of shape (n_examples,)
        Each example's row of ``uniq``.
    weights : ndarray of shape (u,), float
        Examples per distinct configuration.
    """

    def __init__(self, data: np.ndarray, key_cols: Sequence[int], cards: Sequence[int]) -> None:
        self.key_cols = list(key_cols)
        self.pos = {c: j for j, c in enumerate(self.key_cols)}
        self.cards = cards
        n = len(data)
        if self.key_cols:
            kc = [int(cards[c]) for c in self.key_cols]
            span = float(np.prod([float(k) for k in kc]))
            if span < 2**62:
                # Mixed-radix code of each row: 1-D grouping is much faster than axis=0.
                code = np.zeros(n, dtype=np.int64)
                for c, k in zip(self.key_cols, kc, strict=True):
                    code *= k
                    code += data[:, c]
                if span <= max(4 * n, 1 << 16):
                    # Linear: a bincount over the code, then a lookup table.
                    present = np.flatnonzero(np.bincount(code, minlength=int(span)))
                    lut = np.empty(int(span), dtype=np.int64)
                    lut[present] = np.arange(len(present))
                    inv = lut[code]
                    rest = present.copy()
                    uniq = np.empty((len(present), len(kc)), dtype=np.int64)
                    for j in range(len(kc) - 1, -1, -1):
                        uniq[:, j] = rest % kc[j]
                        rest //= kc[j]
                    self.uniq = uniq
                else:  # sparse joint space: a sort (n log n), still on a 1-D code
                    _, first, inv = np.unique(code, return_index=True, return_inverse=True)
                    self.uniq = np.asarray(data[first][:, self.key_cols], dtype=np.int64)
            else:
                self.uniq, inv = np.unique(data[:, self.key_cols], axis=0, return_inverse=True)
        else:
            self.uniq, inv = np.zeros((1, 0), dtype=np.int64), np.zeros(n, dtype=np.int64)
        self.inv = np.asarray(inv, dtype=np.int64).reshape(-1)
        self.n_rows = self.uniq.shape[0]
        self.data = data
        self.weights = np.bincount(self.inv, minlength=self.n_rows).astype(np.float64)
        self._stats: dict[tuple[int, int], np.ndarray] = {}

    def stats(self, child_cols: Sequence[int], r: int, soft: np.ndarray | None = None) -> np.ndarray:
        """Per distinct row, the (expected) count of each child value: shape (u, m * r).

        Hard counts are exact integers (as floats) and cached by ``(child_cols, r)``.
        """
        m = len(child_cols)
        u = self.n_rows
        n = len(self.inv)
        if soft is None:
            cols = [int(c) for c in child_cols]
            missing = list(dict.fromkeys(c for c in cols if (c, r) not in self._stats))
            if missing:
                self._count_columns(missing, r)
            if not cols:
                return np.zeros((u, 0))
            return np.concatenate([self._stats[(c, r)] for c in cols], axis=1)
        flat_soft = soft.reshape(n, m * r)
        if u * n <= CHUNK_ELEMENTS:
            onehot = np.zeros((u, n))
            onehot[self.inv, np.arange(n)] = 1.0
            return onehot @ flat_soft
        # Large inputs: the same sums, a chunk of examples at a time.
        res = np.zeros((u, m * r))
        step = max(1, CHUNK_ELEMENTS // max(u, 1))
        for a in range(0, n, step):
            b = min(n, a + step)
            onehot = np.zeros((u, b - a))
            onehot[self.inv[a:b], np.arange(b - a)] = 1.0
            res += onehot @ flat_soft[a:b]
        return res

    def _count_columns(self, cols: list[int], r: int) -> None:
        """Per-row counts of each value of ``cols`` (hard data), cached per column."""
        u, n = self.n_rows, len(self.inv)
        keyed = [c for c in cols if c in self.pos]
        for c in keyed:  # a key column's value is constant on each distinct row
            st = np.zeros((u, r))
            st[np.arange(u), self.uniq[:, self.pos[c]]] = self.weights
            st.flags.writeable = False
            self._stats[(c, r)] = st
        other = [c for c in cols if c not in self.pos]
        if not other:
            return
        m = len(other)
        out = np.zeros(u * m * r, dtype=np.int64)
        offs = (np.arange(m) * r)[None, :]
        step = max(1, CHUNK_ELEMENTS // m)
        for a in range(0, n, step):
            b = min(n, a + step)
            flat = (self.inv[a:b, None] * (m * r) + offs) + self.data[a:b, other]
            out += np.bincount(flat.ravel(), minlength=u * m * r)
        block = out.reshape(u, m, r).astype(np.float64)
        block.flags.writeable = False
        for k, c in enumerate(other):
            self._stats[(c, r)] = block[:, k, :]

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

    def column(self, col: int) -> np.ndarray:
        """The values of key column ``col`` on the distinct rows, shape (u,)."""
        return self.uniq[:, self.pos[col]]


def compact_labels(keys: np.ndarray) -> np.ndarray:
    """Relabel each row of ``keys`` (shape (a, u)) to 0..(distinct - 1), keeping order.

    Two entries of a row get the same label exactly when they have the same key, and
    labels stay below ``u``, so a parent set's configurations can be refined by one more
    parent without the code growing with the product of the cardinalities.
    """
    a, u = keys.shape
    if a == 0 or u == 0:
        return np.zeros((a, u), dtype=np.int64)
    span = int(keys.max()) + 1
    _, inv = np.unique((np.arange(a)[:, None] * span + keys).ravel(), return_inverse=True)
    inv = inv.reshape(a, u)
    return inv - inv.min(axis=1, keepdims=True)


def extension_counts(
    stats: np.ndarray,
    labels: np.ndarray,
    extra: np.ndarray,
    extra_cards: np.ndarray,
) -> np.ndarray:
    """Counts of several children, each with its own parent set plus each candidate.

    ``labels[k]`` partitions the distinct rows by child ``k``'s current parent
    configuration; extending by candidate ``c`` refines it to ``labels[k] * card(c) +
    value of c``. All (child, candidate) pairs are counted by one weighted bincount
    over the table.

    Parameters
    ----------
    stats : ndarray of shape (a, u, r)
        Per child and distinct row, the (expected) count of each of the child's values.
    labels : ndarray of shape (a, u), int
        Compact configuration labels (< u) of each child's current parent set.
    extra : ndarray of shape (C, u), int
        Each candidate's value on the distinct rows.
    extra_cards : ndarray of shape (C,), int

    Returns
    -------
    ndarray of shape (a, C, bins, r)
        Counts; ``bins = (max(labels) + 1) * max(extra_cards)`` (at most ``u`` times the
        largest cardinality); rows no example reaches are zero (they add nothing to any
        score: pass the true q to the score).
    """
    a, u, r = stats.shape
    C = len(extra_cards)
    bins = (int(labels.max()) + 1 if labels.size else 1) * int(extra_cards.max())
    _check_table(a * C * bins * r)
    key = labels[:, None, :] * extra_cards[:, None]  # (a, C, u): refined configuration
    key += extra
    key += (np.arange(a * C, dtype=np.int64) * bins).reshape(a, C, 1)  # one block per pair
    idx = np.empty((a, C, u, r), dtype=np.int64)
    key *= r
    for v in range(r):
        np.add(key, v, out=idx[..., v])
    w = np.broadcast_to(stats.reshape(a, 1, u * r), (a, C, u * r))
    return np.bincount(idx.ravel(), weights=w.ravel(), minlength=a * C * bins * r).reshape(a, C, bins, r)
