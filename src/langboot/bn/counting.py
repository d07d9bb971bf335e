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
    :meth:`entries`), with exact integer sums: the authors' 1270 descriptions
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
        self._entries: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._order: tuple[np.ndarray, np.ndarray] | None = None
        self._entries_nz: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._cards: np.ndarray | None = None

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

    def entries(
        self,
        cols: Sequence[int],
        rs: Sequence[int],
        soft: Sequence[np.ndarray | None] | None = None,
        skip_first: Sequence[bool] | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The nonzero per-row statistics of several nodes, as flat arrays.

        Everything K2 and the CPTs count is a sum of these entries: entry ``e`` says that
        ``weight[e]`` examples (expected examples, for a soft node) of distinct row
        ``row[e]`` have value ``value[e]`` of node ``cols[node[e]]``.

        Parameters
        ----------
        cols : sequence of int, length m
        rs : sequence of int, length m
            Each node's number of values.
        soft : sequence of (ndarray of shape (n_examples, r) or None), optional
            Expected value indicators of the nodes observed softly.
        skip_first : sequence of bool, optional
            Leave out the entries of value 0 of these (hard) nodes: their counts are the
            row's examples minus the other values' (K2 counts them that way).

        Returns
        -------
        node, row, value : ndarray of shape (E,), int
            Sorted by node, then row, then value.
        weight : ndarray of shape (E,), float
        """
        m = len(cols)
        soft = list(soft) if soft is not None else [None] * m
        skip = list(skip_first) if skip_first is not None else [False] * m
        full = self._all_entries()
        nz = self._nonzero_value_entries() if True in skip else full
        # Soft nodes: expected counts, one small product per cardinality (see stats), not cached.
        soft_parts: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        soft_by_r: dict[int, list[int]] = {}
        if any(s is not None for s in soft):
            for k, (r, s) in enumerate(zip(rs, soft, strict=True)):
                if s is not None:
                    soft_by_r.setdefault(int(r), []).append(k)
        for r, ks in soft_by_r.items():
            sb = np.stack([np.asarray(soft[k]) for k in ks], axis=1)
            st = self.stats([cols[k] for k in ks], r, sb).reshape(self.n_rows, len(ks), r).transpose(1, 0, 2)
            kk, uu, vv = np.nonzero(st)
            w = st[kk, uu, vv]
            cuts = np.searchsorted(kk, np.arange(1, len(ks)))
            for k, ru, rv, rw in zip(ks, np.split(uu, cuts), np.split(vv, cuts), np.split(w, cuts), strict=True):
                soft_parts[k] = (ru, rv, rw)
        if not m:
            z = np.zeros(0, dtype=np.int64)
            return z, z, z, np.zeros(0)
        cl = np.asarray(cols, dtype=np.int64)
        if self._cards is None:
            self._cards = np.asarray(self.cards, dtype=np.int64)
        if (self._cards[cl] != np.asarray(rs)).any():
            raise ValueError("entries: each node's number of values must be its cardinality")
        hard_skip = set(skip) if not soft_parts else {sk for sk, sf in zip(skip, soft, strict=True) if sf is None}
        if soft_parts or len(hard_skip) > 1:  # rare (e.g. recognizer confidences): node by node
            pieces = []
            for k, c in enumerate(cl.tolist()):
                if k in soft_parts:
                    pieces.append(soft_parts[k])
                else:
                    ptr, a_row, a_val, a_w = nz if skip[k] else full
                    pieces.append((a_row[ptr[c] : ptr[c + 1]], a_val[ptr[c] : ptr[c + 1]], a_w[ptr[c] : ptr[c + 1]]))
            node = np.repeat(np.arange(m, dtype=np.int64), [len(p[0]) for p in pieces])
            row, value, weight = (np.concatenate([p[j] for p in pieces]) for j in range(3))
            return node, row, value, weight
        ptr, a_row, a_val, a_w = nz if hard_skip == {True} else full
        lens = ptr[cl + 1] - ptr[cl]
        node = np.arange(m, dtype=np.int64).repeat(lens)
        ends = lens.cumsum()
        sel = (ptr[cl] - (ends - lens)).repeat(lens)
        sel += np.arange(int(ends[-1]))
        return node, a_row[sel], a_val[sel], a_w[sel]

    def _nonzero_value_entries(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`_all_entries` without the entries of value 0; cached."""
        if self._entries_nz is None:
            ptr, row, value, weight = self._all_entries()
            keep = value > 0
            col = np.arange(len(ptr) - 1).repeat(ptr[1:] - ptr[:-1])[keep]
            self._entries_nz = (col.searchsorted(np.arange(len(ptr))), row[keep], value[keep], weight[keep])
        return self._entries_nz

    def _all_entries(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Entries of every column of the data (hard data), in one pass; cached.

        Returns ``ptr`` (column ``c``'s entries are ``ptr[c]:ptr[c + 1]``), row, value
        and weight, sorted by column, then row, then value.
        """
        if self._entries is not None:
            return self._entries
        u, ncol = self.n_rows, self.data.shape[1]
        parts = []
        if self.key_cols:  # a key column's value is constant on each distinct row
            kc = np.asarray(self.key_cols, dtype=np.int64)
            parts.append((
                kc.repeat(u),
                (np.zeros((len(kc), 1), dtype=np.int64) + np.arange(u)).ravel(),
                self.uniq.T.ravel(),
                (np.zeros((len(kc), 1)) + self.weights).ravel(),
            ))
        other = [c for c in range(ncol) if c not in self.pos]
        by_r: dict[int, list[int]] = {}
        for c in other:
            by_r.setdefault(int(self.cards[c]), []).append(c)
        for r, cl in by_r.items():
            flat = self._value_counts(cl, r).transpose(1, 0, 2).ravel()  # (m, u, r), integers
            nz = flat.nonzero()[0]
            kk, rest = np.divmod(nz, u * r)
            uu, vv = np.divmod(rest, r)
            parts.append((np.asarray(cl, dtype=np.int64)[kk], uu, vv, flat[nz].astype(np.float64)))
        if parts:
            if len(parts) == 1:
                col, row, value, weight = parts[0]
            else:
                col, row, value, weight = (np.concatenate([p[j] for p in parts]) for j in range(4))
            if len(col) > 1 and (col[1:] < col[:-1]).any():
                order = col.argsort(kind="stable")
                col, row, value, weight = col[order], row[order], value[order], weight[order]
        else:
            col = row = value = np.zeros(0, dtype=np.int64)
            weight = np.zeros(0)
        ptr = col.searchsorted(np.arange(ncol + 1))
        for a in (row, value, weight):
            a.flags.writeable = False
        self._entries = (ptr, row, value, weight)
        return self._entries

    def _value_counts(self, cols: list[int], r: int) -> np.ndarray:
        """Integer counts of shape (u, m, r): examples of each row with each value of ``cols``.

        The examples sorted by row once; then each value's count is a segment sum
        (``np.add.reduceat``) over the sorted examples, a block of columns at a time,
        and the first value's count is the rest of the row's examples.
        """
        u, n, m = self.n_rows, len(self.inv), len(cols)
        if self._order is None:
            order = np.argsort(self.inv, kind="stable")
            self._order = (order, np.searchsorted(self.inv[order], np.arange(u)))
        order, starts = self._order
        out = np.empty((u, m, r), dtype=np.int64)
        step = max(1, CHUNK_ELEMENTS // max(n, 1))
        weights = self.weights.astype(np.int64)
        for a in range(0, m, step):
            block = cols[a : a + step]
            if block == list(range(block[0], block[0] + len(block))):
                vals = self.data[:, block[0] : block[0] + len(block)]
                # take copies whole rows (fast) when the block is most of the columns
                vals = self.data.take(order, axis=0)[:, block[0] : block[0] + len(block)] \
                    if 2 * len(block) >= self.data.shape[1] else vals.take(order, axis=0)
            else:
                vals = self.data[:, block].take(order, axis=0)
            rest = np.repeat(weights[:, None], len(block), axis=1)
            for v in range(1, r):
                cnt = np.add.reduceat(vals if r == 2 else (vals == v).astype(np.int64), starts, axis=0)
                out[:, a : a + len(block), v] = cnt
                rest -= cnt
            out[:, a : a + len(block), 0] = rest
        return out

    def _count_columns(self, cols: list[int], r: int) -> None:
        """Per-row counts of each value of ``cols`` (hard data), cached per column."""
        u = self.n_rows
        keyed = [c for c in cols if c in self.pos]
        for c in keyed:  # a key column's value is constant on each distinct row
            st = np.zeros((u, r))
            st[np.arange(u), self.uniq[:, self.pos[c]]] = self.weights
            st.flags.writeable = False
            self._stats[(c, r)] = st
        other = [c for c in cols if c not in self.pos]
        if not other:
            return
        block = self._value_counts(other, r).astype(np.float64)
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
