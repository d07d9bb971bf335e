"""K2 structure search (Cooper & Herskovits 1992) as pinned down in docs/method.md#k2."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from langboot.bn import counting
from langboot.bn.counting import CompressedData
from langboot.bn.priors import Prior
from langboot.bn.scores import _xlogx, xlogx_table
from langboot.bn.structure import Structure
from langboot.data.schema import Schema

#: Relative size of score differences treated as rounding. Family scores are sums of a
#: few hundred terms, so different summation orders differ by ~1e-14 relative; a parent
#: that does not split any configuration seen in the data leaves the K2 score exactly
#: unchanged in exact arithmetic, and must neither be added nor win a tie on rounding.
TIE_RTOL = 1e-10


@dataclass(frozen=True)
class K2Trace:
    """How K2 reached each node's parent set: the score after each accepted parent."""

    steps: dict[str, tuple[tuple[str | None, float], ...]]


def k2_search(
    data: np.ndarray,
    schema: Schema,
    *,
    candidates: Mapping[str, Sequence[str]],
    max_fan_in: Mapping[str, int] | int = 10,
    priors: Mapping[str, Prior] | None = None,
    score: str = "bic",
    ess: float = 1.0,
    soft: Mapping[str, np.ndarray] | None = None,
    return_trace: bool = False,
    table: CompressedData | None = None,
) -> Structure | tuple[Structure, K2Trace]:
    """Greedy K2 search of each node's parents.

    Each node starts without parents and repeatedly adds the single candidate that most
    increases its family score, while the score strictly increases and the fan-in limit
    allows. Candidates are tried in the given order and an exact tie goes to the earliest
    (as MATLAB's ``max`` did in the reference implementation); scores that differ by
    rounding only (``TIE_RTOL``) count as tied, and an addition must improve the score
    by more than rounding.

    The whole search runs on one table of counts (:class:`CompressedData`): the distinct
    joint configurations of all candidate parents against the counts of every child's
    values, built in one pass over the data. All nodes are searched together, level by
    level (a node's cardinality, prior, fan-in and kind of observation may differ): one
    weighted bincount over the table gives the counts of every (node, candidate)
    extension of every node still searching, and every family score of the level then
    follows from those counts by reductions. Each node still follows exactly its own
    greedy K2 path.

    Parameters
    ----------
    data : ndarray of shape (n_examples, n_variables), int
    schema : Schema
    candidates : mapping node -> candidate parents, in order
        Nodes absent from the mapping keep no parents. Candidates must come earlier in
        the K2 order; the caller guarantees acyclicity by construction.
    max_fan_in : int or mapping node -> int
    priors : mapping node -> Prior
        Each node's CPT prior, used by the BIC log-likelihood.
    score : {"bic", "bdeu", "k2"}
    soft : mapping node -> ndarray of shape (n_examples, r), optional
        Expected value indicators for nodes observed softly.
    table : CompressedData, optional
        A table of ``data`` whose key columns include every candidate (reused by
        :func:`~langboot.bn.cpt.fit_cpts`); built here when not given.
    """
    if score not in _SCORES:
        raise ValueError(f"the parameter score must be one of {', '.join(_SCORES)}; got {score!r}")
    cards = schema.cardinalities
    priors = priors or {}
    soft = soft or {}
    # Nodes are searched together when their candidate lists agree on the order of the
    # candidates they share (always so in the paper's model: every list is a prefix of
    # the affordance nodes); a group's candidates are the union of its members' lists,
    # each member restricted to its own. Lists whose orders disagree go to another group.
    by_list: dict[tuple[str, ...], list[str]] = {}
    for node, cands in candidates.items():
        by_list.setdefault(tuple(cands), []).append(node)
    groups: list[tuple[list[str], list[tuple[str, ...]]]] = []
    for cl in by_list:
        for union, lists in groups:
            merged = _merge_order(union, list(cl))
            if merged is not None:
                union[:] = merged
                lists.append(cl)
                break
        else:
            groups.append((list(cl), [cl]))
    index = {name: i for i, name in enumerate(schema.names)}
    key_cols = sorted({index[c] if c in index else schema.index(c) for cl in by_list for c in cl})
    if table is None or not set(key_cols) <= set(table.key_cols):
        table = CompressedData(data, key_cols, cards)
    n = data.shape[0]
    no_prior = Prior.ml()
    parents: dict[str, tuple[str, ...]] = dict.fromkeys(schema.names, ())
    trace: dict[str, tuple[tuple[str | None, float], ...]] = {}
    for union, lists in groups:
        col = {c: j for j, c in enumerate(union)}
        members = [node for cl in lists for node in by_list[cl]]
        allowed = np.zeros((len(members), len(union)), dtype=bool)
        k = 0
        for cl in lists:
            size = len(by_list[cl])
            allowed[k : k + size, [col[c] for c in cl]] = True
            k += size
        nodes = []
        for m in members:
            c = index[m] if m in index else schema.index(m)
            limit = max_fan_in if isinstance(max_fan_in, int) else max_fan_in.get(m, 10)
            nodes.append(_Node(c, cards[c], priors.get(m, no_prior), limit, soft.get(m)))
        chosen = _search_group(table, nodes, [index[c] for c in union], allowed, score, ess, n)
        for node, steps in zip(members, chosen, strict=True):
            if len(steps) > 1:
                parents[node] = tuple(union[c] for c, _ in steps[1:])
            if return_trace:
                trace[node] = ((None, steps[0][1]),) + tuple((union[c], v) for c, v in steps[1:])
    structure = Structure.from_parents(parents, schema)
    return (structure, K2Trace(trace)) if return_trace else structure


_SCORES = ("bic", "bdeu", "k2")


def _merge_order(union: list[str], cands: list[str]) -> list[str] | None:
    """``union`` extended by ``cands`` if both orders agree on their common elements."""
    if not union or cands == union:
        return list(cands)
    pos = {c: i for i, c in enumerate(union)}
    common = [pos[c] for c in cands if c in pos]
    if common != sorted(common):
        return None
    out = list(union)
    last = -1
    for c in cands:
        if c in pos:
            last = out.index(c)
        else:
            out.insert(last + 1, c)
            last += 1
    return out


class _Node(NamedTuple):
    col: int
    r: int
    prior: Prior
    limit: int
    soft: np.ndarray | None


def _formula(score: str, node: _Node) -> int:
    """How a node's family score is computed (nodes are ordered by it, see _Scorer)."""
    if score != "bic":
        return 3 if score == "bdeu" else 4
    if node.prior.kind == "ml":
        return 0 if node.soft is None else 1  # integer counts: k log k looked up
    return 2


class _Scorer:
    """Family scores of (node, candidate) extensions from the table, a level at a time.

    The counts of one level sit in one flat array of bins: node ``i`` (``d_i`` distinct
    configurations of its current parents, labelled ``l``) owns ``d_i * K`` cells, ``K``
    the total number of candidate values; cell ``(l, c, x)`` counts the examples whose
    current parents have configuration ``l`` and candidate ``c`` has value ``x``, one
    bin per value of the node. With this layout an entry's bin for candidate ``c`` is
    its own offset plus a constant of (entry, candidate): one addition builds the index
    of every (entry, candidate) pair, and one weighted bincount counts the level.

    Nodes with the same current parents (a *group*: at first all of them) share the
    examples per cell, ``N_j``, counted once per group from the table's row weights;
    for a hard-observed node the count of its first value is then ``N_j`` minus the
    others (exact: integer counts), so its entries of value 0, most of them for words,
    are never counted. Nodes are sorted by scoring formula, observation and cardinality,
    so each run of nodes with one of each scores a contiguous (cells, r) block.
    """

    def __init__(self, table: CompressedData, nodes: list[_Node], score: str, ess: float, n: int,
                 xt: np.ndarray, ecards: np.ndarray) -> None:
        self.score, self.ess, self.n = score, ess, n
        m = len(nodes)
        self.formula = np.array([_formula(score, nd) for nd in nodes], dtype=np.int64)
        self.r = np.array([nd.r for nd in nodes], dtype=np.int64)
        self.hard = np.array([nd.soft is None for nd in nodes], dtype=bool)
        # Runs of nodes with one formula, observation and cardinality: (f, r, hard, first, end).
        self.runs: list[tuple[int, int, bool, int, int]] = []
        for i, nd in enumerate(nodes):
            key = (int(self.formula[i]), nd.r, nd.soft is None)
            if self.runs and self.runs[-1][:3] == key:
                self.runs[-1] = (*key, self.runs[-1][3], i + 1)
            else:
                self.runs.append((*key, i, i + 1))
        # Pseudo count of the BIC log-likelihood: strength / (q r) for BDeu, strength for
        # a Dirichlet prior (the other part zero; adding 0.0 changes nothing).
        self.s_bdeu = np.array([nd.prior.strength if nd.prior.kind == "bdeu" else 0.0 for nd in nodes])
        self.s_dir = np.array([nd.prior.strength if nd.prior.kind == "dirichlet" else 0.0 for nd in nodes])
        self.lut = xlogx_table(n) if (self.formula == 0).any() else None
        self.log_n = float(np.log(n))
        # The nonzero statistics of every node: (node, distinct row, value, count),
        # without the first value of hard-observed nodes (see above).
        e_node, e_row, e_val, e_w = table.entries(
            [nd.col for nd in nodes], [nd.r for nd in nodes], [nd.soft for nd in nodes]
        )
        keep = (e_val > 0) | ~self.hard[e_node]
        e_node, e_row, e_val, e_w = e_node[keep], e_row[keep], e_val[keep], e_w[keep]
        self.u = table.n_rows
        self.n_total = float(table.weights.sum())
        self.e_node, self.e_row, self.e_val, self.e_w = e_node, e_row, e_val, e_w
        self.e_ptr = np.searchsorted(e_node, np.arange(m + 1))
        self.e_r = self.r[e_node]
        self.C = C = len(ecards)
        self.ecards = ecards
        self.K = int(ecards.sum())
        first_value = np.zeros(C, dtype=np.int64)
        np.cumsum(ecards[:-1], out=first_value[1:])
        # (row, candidate) -> cell offset within a configuration's row of cells; and the
        # same per (entry, candidate) in bins; the weights of both.
        self.x_cell = first_value[None, :] + xt  # (u, C)
        self.row_w = np.repeat(table.weights, C).reshape(-1, C)
        self.xoff = self.x_cell[e_row] * self.e_r[:, None]  # (E, C)
        self.wts = np.repeat(e_w, C).reshape(-1, C)
        self.cand_of_value = np.repeat(np.arange(C), ecards)  # (K,)

    def empty(self) -> np.ndarray:
        """Score of every node without parents, shape (m,)."""
        m = len(self.r)
        rmax = int(self.r.max())
        counts = np.bincount(self.e_node * rmax + self.e_val, weights=self.e_w, minlength=m * rmax)
        counts = counts.reshape(m, rmax)
        cellv = np.empty(m)
        q = np.ones(m)
        for f, r, hard, i0, i1 in self.runs:
            N = counts[i0:i1, :r]
            if hard:
                Nj = np.full(i1 - i0, self.n_total)
                N[:, 0] = Nj - N[:, 1:].sum(axis=1) if r > 2 else Nj - N[:, 1]
            else:
                Nj = _row_sums(N)
            cellv[i0:i1] = self._cells(f, r, N, Nj, q[i0:i1], self.r[i0:i1], np.arange(i0, i1))
        if self.score == "bic":
            cellv -= 0.5 * q * (self.r - 1) * self.log_n
        return cellv

    def _cells(self, f: int, r: int, N: np.ndarray, Nj: np.ndarray, q: np.ndarray, rr: np.ndarray,
               nodes: np.ndarray) -> np.ndarray:
        """Each cell's share of its family score; N (cells, r) counts, Nj their sums; q/rr/nodes per cell."""
        if f == 0:  # BIC, maximum likelihood, integer counts
            lut = self.lut
            assert lut is not None
            L = lut[N.astype(np.intp)]
            out = L[:, 0] - lut[Nj.astype(np.intp)]
            for v in range(1, r):
                out += L[:, v]
            return out
        if f == 1:  # BIC, maximum likelihood, expected counts
            L = _xlogx(N)
            out = L[:, 0] - _xlogx(Nj)
            for v in range(1, r):
                out += L[:, v]
            return out
        if f == 2:  # BIC, the node's own prior: sum N log((N + a) / (N_j + r a))
            a = self.s_bdeu[nodes] / (q * rr) + self.s_dir[nodes]
            theta = (N + a[:, None]) / (Nj + rr * a)[:, None]
            T = N * np.log(np.where(N > 0, theta, 1.0))
            return _row_sums(T)
        from scipy.special import gammaln  # imported here: scipy.special costs 0.17 s at start-up

        if f == 3:  # BDeu
            aj = self.ess / q
            ajk = (self.ess / (q * rr))[:, None]
            G = gammaln(ajk + N) - gammaln(ajk)
            out = gammaln(aj) - gammaln(aj + Nj)
        else:  # K2
            G = gammaln(N + 1)
            out = gammaln(rr.astype(np.float64)) - gammaln(Nj + rr)
        for v in range(r):
            out += G[:, v]
        return out

    def scores(self, ks: np.ndarray, gid: np.ndarray, glabels: np.ndarray, gd: np.ndarray,
               gq: np.ndarray) -> np.ndarray:
        """Scores of shape (len(ks), C): node ``ks[i]`` (ascending) extended by candidate ``c``.

        Node ``k`` is in group ``gid[k]``: ``glabels[g]`` (shape (u,)) are the compact
        labels (< ``gd[g]``) of the group's parent configuration on the distinct rows,
        ``gq[g]`` their true number.
        """
        a = len(ks)
        out = np.empty((a, self.C))
        if a == 0:
            return out
        # Nodes per count, so that the index array and the bins stay near CHUNK_ELEMENTS.
        n_e = self.e_ptr[ks + 1] - self.e_ptr[ks]
        dk = gd[gid[ks]]
        cost = np.maximum(n_e * self.C, dk * self.K * self.r[ks]) + self.u * self.C
        cum = np.cumsum(cost)
        chunk = (cum - cost) // counting.CHUNK_ELEMENTS
        cuts = (np.flatnonzero(chunk[1:] != chunk[:-1]) + 1).tolist()
        for lo, hi in zip([0, *cuts], [*cuts, a], strict=True):
            out[lo:hi] = self._chunk(ks[lo:hi], gid, glabels, gd, gq)
        return out

    def _chunk(self, ks: np.ndarray, gid: np.ndarray, glabels: np.ndarray, gd: np.ndarray,
               gq: np.ndarray) -> np.ndarray:
        a, C, K, u = len(ks), self.C, self.K, self.u
        gk = gid[ks]
        groups, ginv = np.unique(gk, return_inverse=True)
        ginv = ginv.reshape(-1)
        dg = gd[groups]
        gstart = np.zeros(len(groups) + 1, dtype=np.int64)
        np.cumsum(dg * K, out=gstart[1:])
        hard_runs = [run for run in self.runs if run[2]]
        if hard_runs:
            # Examples per cell of every group: one bincount over (group, row, candidate).
            lab = glabels[groups] * K + gstart[:-1, None]  # (g, u)
            tix = lab[:, :, None] + self.x_cell[None, :, :]
            counting._check_table(int(gstart[-1]))
            w = np.broadcast_to(self.row_w, (len(groups), u, C))
            Ng = np.bincount(tix.ravel(), weights=w.ravel(), minlength=int(gstart[-1]))
        dk, rk = dg[ginv], self.r[ks]
        cells = dk * K
        cstart = np.zeros(a + 1, dtype=np.int64)
        np.cumsum(cells, out=cstart[1:])
        bstart = np.zeros(a + 1, dtype=np.int64)
        np.cumsum(cells * rk, out=bstart[1:])
        total = int(bstart[-1])
        counting._check_table(total)
        # The entries of these nodes (contiguous ranges of the entry arrays).
        if a == len(self.r):
            sel: slice | np.ndarray = slice(None)
            local = self.e_node
        else:
            lens = self.e_ptr[ks + 1] - self.e_ptr[ks]
            ends = np.cumsum(lens)
            sel = np.repeat(self.e_ptr[ks] - (ends - lens), lens) + np.arange(int(ends[-1]) if a else 0)
            local = np.repeat(np.arange(a), lens)
        er = self.e_r[sel]
        lab_e = glabels.ravel()[gk[local] * u + self.e_row[sel]]
        base = bstart[local] + lab_e * (K * er) + self.e_val[sel]
        idx = base[:, None] + self.xoff[sel]
        counts = np.bincount(idx.ravel(), weights=self.wts[sel].ravel(), minlength=total)
        # Each cell's (node, candidate) pair, its true number of parent configurations.
        node_of_cell = np.repeat(np.arange(a), cells)
        pos = np.arange(int(cstart[-1])) - cstart[node_of_cell]
        pair = node_of_cell * C + self.cand_of_value[pos % K]
        qt = (gq[gk][:, None] * self.ecards[None, :]).ravel()  # per pair
        cellv = np.empty(int(cstart[-1]))
        i = 0
        for f, r, hard, _, end in self.runs:
            lo = i  # this run's nodes among ks (ks ascending): [lo, i)
            while i < a and ks[i] < end:
                i += 1
            if lo == i:
                continue
            c0, c1 = int(cstart[lo]), int(cstart[i])
            N = counts[int(bstart[lo]) : int(bstart[i])].reshape(c1 - c0, r)
            if hard:
                Nj = Ng[gstart[ginv[node_of_cell[c0:c1]]] + pos[c0:c1]]
                N[:, 0] = Nj - N[:, 1:].sum(axis=1) if r > 2 else Nj - N[:, 1]
            else:
                Nj = _row_sums(N)
            if f >= 2:  # the formula needs each cell's pair
                pc = pair[c0:c1]
                cellv[c0:c1] = self._cells(f, r, N, Nj, qt[pc], np.full(c1 - c0, r), ks[pc // C])
            else:
                cellv[c0:c1] = self._cells(f, r, N, Nj, qt[:0], rk[:0], ks[:0])
        res = np.bincount(pair, weights=cellv, minlength=a * C)
        if self.score == "bic":
            res -= 0.5 * qt * (np.repeat(rk, C) - 1) * self.log_n
        return res.reshape(a, C)


def _row_sums(N: np.ndarray) -> np.ndarray:
    """Sums of the rows of a (cells, r) array, value by value (faster than sum(axis=1))."""
    out = N[:, 0].copy()
    for v in range(1, N.shape[1]):
        out += N[:, v]
    return out


def _search_group(
    table: CompressedData,
    nodes: list[_Node],
    ccols: list[int],
    allowed: np.ndarray,
    score: str,
    ess: float,
    n: int,
) -> list[list[tuple[int, float]]]:
    """K2 for nodes sharing one order of candidates; per node its steps (candidate, score)."""
    m, u, C = len(nodes), table.n_rows, len(ccols)
    # Score formulas run on contiguous runs of nodes: order them by formula, observation and cardinality.
    order = np.lexsort((
        [nd.r for nd in nodes], [nd.soft is None for nd in nodes], [_formula(score, nd) for nd in nodes]
    ))
    nodes_s = [nodes[i] for i in order]
    xt = np.stack([table.column(c) for c in ccols], axis=1) if C else np.zeros((u, 0), dtype=np.int64)
    ecards = np.array([table.cards[c] for c in ccols], dtype=np.int64)
    sc = _Scorer(table, nodes_s, score, ess, n, xt, ecards)
    best = sc.empty()
    steps: list[list[tuple[int, float]]] = [[(-1, float(b))] for b in best]
    # Groups of nodes with the same parents, chosen in the same order (hence the same
    # labels): at first one group, no parents.
    gid = np.zeros(m, dtype=np.int64)
    glabels = np.zeros((1, u), dtype=np.int64)  # compact configuration of each group's parents
    gd = np.ones(1, dtype=np.int64)  # distinct configurations of each group's parents
    gq = np.ones(1)  # true number of parent configurations
    limit = np.array([nd.limit for nd in nodes_s], dtype=np.int64)
    taken = ~allowed[order]  # (m, C): candidates a node may not (or no longer) take
    active = (limit > 0) & ~taken.all(axis=1)
    n_chosen = 0
    while active.any():
        act = np.flatnonzero(active)
        vals = sc.scores(act, gid, glabels, gd, gq)
        vals[taken[act]] = -np.inf
        # The earliest candidate within rounding of the best wins (an exact tie in exact
        # arithmetic must not be decided by the summation order), and it must improve
        # on the current score by more than rounding.
        vmax = vals.max(axis=1)
        tol = TIE_RTOL * np.maximum(1.0, np.abs(best[act]))
        j = np.argmax(vals >= (vmax - tol)[:, None], axis=1)
        top = vals[np.arange(len(act)), j]
        better = top > best[act] + tol
        active[act[~better]] = False
        ks, jj = act[better], j[better]
        if not len(ks):
            break
        best[ks] = top[better]
        taken[ks, jj] = True
        n_chosen += 1  # every node still searching has taken one parent per level
        # The winners' new groups: (old group, candidate taken).
        new, inv = np.unique(gid[ks] * C + jj, return_inverse=True)
        parent, cand = new // C, new % C
        glabels, gd = _refine(glabels[parent], gd[parent], xt[:, cand].T, ecards[cand])
        gq = gq[parent] * ecards[cand]
        gid[ks] = inv.reshape(-1)
        for k, c, v in zip(ks.tolist(), jj.tolist(), top[better].tolist(), strict=True):
            steps[k].append((c, v))
        active[ks[limit[ks] <= n_chosen]] = False
    out: list[list[tuple[int, float]]] = [[] for _ in range(m)]
    for k, i in enumerate(order.tolist()):
        out[i] = steps[k]
    return out


def _refine(labels: np.ndarray, d: np.ndarray, extra: np.ndarray, cards: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Compact labels of each row's configuration refined by one more parent, and their number.

    ``labels`` (a, u) < ``d`` (a,); ``extra`` (a, u): the new parent's values, ``cards``
    its cardinality. Labels stay in the order of the refined configurations and below
    u, so the codes never grow with the product of the cardinalities.
    """
    span = d * cards
    off = np.zeros(len(d) + 1, dtype=np.int64)
    np.cumsum(span, out=off[1:])
    flat = labels * cards[:, None] + extra + off[:-1, None]
    present = np.zeros(int(off[-1]), dtype=np.int64)
    present[flat] = 1
    excl = np.cumsum(present) - present  # configurations seen before each one
    new = excl[flat] - excl[off[:-1], None]
    return new, np.add.reduceat(present, off[:-1])
