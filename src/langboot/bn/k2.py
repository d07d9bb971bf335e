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
    index = schema._index  # name -> column (schema.index without its error path)
    for cl in by_list:
        for c in cl:
            if c not in index:
                schema.index(c)  # raises UnknownValueError with a close match
    key_cols = sorted({index[c] for cl in by_list for c in cl})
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
        for m in members:
            if m not in index:
                schema.index(m)
        nodes = [
            _Node(index[m], cards[index[m]], priors.get(m, no_prior),
                  max_fan_in if isinstance(max_fan_in, int) else max_fan_in.get(m, 10), soft.get(m))
            for m in members
        ]
        first, chosen = _search_group(table, nodes, [index[c] for c in union], allowed, score, ess, n)
        rank = [index[c] for c in union]
        for node, b, steps in zip(members, first, chosen, strict=True):
            if steps:
                ps = [c for c, _ in steps]
                if len(ps) > 1:
                    ps.sort(key=rank.__getitem__)
                parents[node] = tuple(union[c] for c in ps)
            if return_trace:
                trace[node] = ((None, b),) + tuple((union[c], v) for c, v in steps)
    structure = Structure._from_sorted_parents(parents, schema)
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

    The counts of one level form one array of shape (a, d, K, rmax): for each of the
    ``a`` nodes still searching, each configuration ``l < d`` of its current parents
    (compact labels; ``d`` the most any node has, fewer leave zero cells), each of the
    ``K`` candidate values (candidate ``c`` with value ``x``), the examples with each
    value of the node (``rmax`` slots; slots beyond the node's cardinality stay zero).
    Zero cells add nothing to any score. With this layout an entry's bin for candidate
    ``c`` is its own offset plus a constant of (entry, candidate): one addition builds
    the index of every (entry, candidate) pair, and one weighted bincount counts the
    whole level; every score is then a reduction over the array.

    Nodes with the same current parents (a *group*: at first all of them) share the
    examples per cell, ``N_j``, counted once per group from the table's row weights;
    for a hard-observed node the count of its first value is ``N_j`` minus the others
    (exact: integer counts), so its entries of value 0, most of them for words, are
    never counted. Nodes are sorted by scoring formula and observation, so each run of
    nodes with one of each is a contiguous block of the array.

    The level's arithmetic is a few dozen numpy calls on small arrays, so the code
    prefers the cheapest calls (methods over module functions, no np.unique/tile).
    """

    def __init__(self, table: CompressedData, nodes: list[_Node], score: str, ess: float, n: int,
                 xt: np.ndarray, ecards: np.ndarray) -> None:
        self.score, self.ess, self.n = score, ess, n
        m = len(nodes)
        self.m = m
        formula = [_formula(score, nd) for nd in nodes]
        hard_l = [nd.soft is None for nd in nodes]
        self.r = r = np.array([nd.r for nd in nodes], dtype=np.int64)
        self.rmax = rmax = int(r.max())
        # Runs of nodes with one formula and observation: (formula, hard, end).
        runs: list[tuple[int, bool, int]] = []
        for i, key in enumerate(zip(formula, hard_l, strict=True)):
            if runs and runs[-1][:2] == key:
                runs[-1] = (*key, i + 1)
            else:
                runs.append((*key, i + 1))
        self.runs = runs
        self.run_ends = np.array([end for *_, end in runs], dtype=np.int64)
        self.needs_q = any(f >= 2 for f, *_ in runs)
        # Pseudo count of the BIC log-likelihood: strength / (q r) for BDeu, strength for
        # a Dirichlet prior (the other part zero; adding 0.0 changes nothing).
        self.s_bdeu = np.array([nd.prior.strength if nd.prior.kind == "bdeu" else 0.0 for nd in nodes])
        self.s_dir = np.array([nd.prior.strength if nd.prior.kind == "dirichlet" else 0.0 for nd in nodes])
        self.lut = xlogx_table(n) if 0 in formula else None
        self.log_n = float(np.log(n))
        self.penalty = 0.5 * (r - 1) * self.log_n  # BIC: times the true q
        # The nonzero statistics of every node: (node, distinct row, value, count),
        # without the first value of hard-observed nodes (see above).
        e_node, e_row, e_val, e_w = table.entries(
            [nd.col for nd in nodes], [nd.r for nd in nodes], [nd.soft for nd in nodes], skip_first=hard_l
        )
        self.u = u = table.n_rows
        self.n_total = float(table.weights.sum())
        self.C = C = len(ecards)
        self.ecards = ecards
        self.K = K = int(ecards.sum())
        self.first_value = np.zeros(C, dtype=np.int64)
        ecards[:-1].cumsum(out=self.first_value[1:])
        self.card_of_value = ecards.repeat(ecards).astype(np.float64)  # (K,)
        # (row, candidate) -> the candidate value's position among the K; the same per
        # (entry, candidate) in bins; the weights of both.
        self.x_cell = self.first_value + xt  # (u, C)
        self.row_w = table.weights.repeat(C)  # (u * C,)
        self._row_w_groups = self.row_w
        self.e_node, self.e_row, self.e_val, self.e_w = e_node, e_row, e_val, e_w
        self.xoff = self.x_cell[e_row] * rmax  # (E, C)
        self.wts = e_w.repeat(C)  # (E * C,)
        self.e_local = e_node  # each entry's position among the active nodes
        self.n_active = m
        self.KR = K * rmax
        self.u_arange = np.arange(u)

    def empty(self) -> np.ndarray:
        """Score of every node without parents, shape (m,)."""
        m, rmax = self.m, self.rmax
        counts = np.bincount(self.e_node * rmax + self.e_val, self.e_w, m * rmax).reshape(m, rmax)
        out = np.empty(m)
        ones = np.ones(m)
        lo = 0
        for f, hard, hi in self.runs:
            N = counts[lo:hi]
            if hard:
                Nj = np.full(hi - lo, self.n_total)
                N[:, 0] = Nj - _slot_sum(N, 1)
            else:
                Nj = _slot_sum(N, 0)
            out[lo:hi] = self._cells(f, N, Nj, ones[lo:hi], self.u_arange[lo:hi] if hi <= self.u else
                                     np.arange(lo, hi))
            lo = hi
        if self.score == "bic":
            out -= self.penalty
        return out

    def _cells(self, f: int, N: np.ndarray, Nj: np.ndarray, q: np.ndarray, nodes: np.ndarray) -> np.ndarray:
        """Each cell's share of its family score.

        ``N`` (..., rmax) counts, ``Nj`` (...) their sums; ``q`` the true number of parent
        configurations and ``nodes`` the node, broadcastable to ``Nj``.
        """
        if f == 0:  # BIC, maximum likelihood, integer counts: k log k looked up
            lut = self.lut
            assert lut is not None
            return _slot_sum(lut[N.astype(np.intp)], 0) - lut[Nj.astype(np.intp)]
        if f == 1:  # BIC, maximum likelihood, expected counts
            return _slot_sum(_xlogx(N), 0) - _xlogx(Nj)
        rr = self.r[nodes].astype(np.float64)
        if f == 2:  # BIC, the node's own prior: sum N log((N + a) / (N_j + r a))
            a = self.s_bdeu[nodes] / (q * rr) + self.s_dir[nodes]
            theta = (N + a[..., None]) / (Nj + rr * a)[..., None]
            return _slot_sum(N * np.log(np.where(N > 0, theta, 1.0)), 0)
        from scipy.special import gammaln  # imported here: scipy.special costs 0.17 s at start-up

        if f == 3:  # BDeu
            aj = self.ess / q
            ajk = (self.ess / (q * rr))[..., None]
            return gammaln(aj) - gammaln(aj + Nj) + _slot_sum(gammaln(ajk + N) - gammaln(ajk), 0)
        return gammaln(rr) - gammaln(Nj + rr) + _slot_sum(gammaln(N + 1), 0)  # K2

    def scores(self, ks: np.ndarray, gid: np.ndarray, glabels: np.ndarray, gd: np.ndarray,
               gq: np.ndarray, d: int) -> np.ndarray:
        """Scores of shape (len(ks), C): node ``ks[i]`` (ascending) extended by candidate ``c``.

        Node ``k`` is in group ``gid[k]``: ``glabels[g]`` (shape (u,)) are the compact
        labels (< ``gd[g]`` <= ``d``) of the group's parent configuration on the distinct
        rows, ``gq[g]`` their true number.
        """
        a, C = len(ks), self.C
        if a != self.n_active:  # nodes stopped: drop their entries for good
            alive = np.zeros(self.m, dtype=bool)
            alive[ks] = True
            keep = alive[self.e_node]
            self.e_node, self.e_row, self.e_val = self.e_node[keep], self.e_row[keep], self.e_val[keep]
            self.xoff = self.xoff[keep]
            self.wts = self.wts.reshape(-1, C)[keep].ravel()
            self.e_local = ks.searchsorted(self.e_node)
            self.n_active = a
        per_node = d * self.KR
        # Nodes per count, so that the index array and the cells stay near CHUNK_ELEMENTS.
        budget = counting.CHUNK_ELEMENTS
        if a * per_node + len(self.e_node) * C + len(gd) * self.u * C <= budget:
            return self._chunk(ks, gid, glabels, gq, d, slice(None), self.e_local, True)
        out = np.empty((a, C))
        ptr = self.e_local.searchsorted(np.arange(a + 1))
        size = max(1, budget // (per_node + self.u * C + int(ptr[-1]) * C // a + 1))
        for lo in range(0, a, size):
            hi = min(a, lo + size)
            span = slice(int(ptr[lo]), int(ptr[hi]))
            out[lo:hi] = self._chunk(ks[lo:hi], gid, glabels, gq, d, span, self.e_local[span] - lo, False)
        return out

    def _chunk(self, ks: np.ndarray, gid: np.ndarray, glabels: np.ndarray, gq: np.ndarray,
               d: int, span: slice, local: np.ndarray, all_groups: bool) -> np.ndarray:
        a, K, u, C, KR = len(ks), self.K, self.u, self.C, self.KR
        gk = gid[ks]
        if all_groups:  # every group (some may have no node left: a few spare cells)
            groups, ginv = glabels, gk
        else:
            used = np.zeros(len(glabels), dtype=bool)
            used[gk] = True
            ginv = (used.cumsum() - 1)[gk]
            groups = glabels[used]
        g = len(groups)
        counting._check_table(max(a * d * KR, g * d * K))
        # Examples per cell of every group: one bincount over (group, row, candidate).
        gl = groups + (np.arange(0, g * d, d)[:, None] if g > 1 else 0)
        tix = (gl * K)[:, :, None] + self.x_cell
        w = self._row_w_groups
        if len(w) < g * u * C:  # the row weights once per group (grown, then kept)
            w = self._row_w_groups = np.concatenate([self.row_w] * g)
        Ng = np.bincount(tix.ravel(), w[: g * u * C], g * d * K).reshape(g, d, K)
        # Every (entry, candidate) pair's bin, and the level's counts.
        lab = glabels.ravel()[gid[self.e_node[span]] * u + self.e_row[span]]
        base = local * (d * KR) + lab * KR + self.e_val[span]
        idx = base[:, None] + self.xoff[span]
        wspan = span if span.start is None else slice(span.start * C, span.stop * C)
        counts = np.bincount(idx.ravel(), self.wts[wspan], a * d * KR).reshape(a, d, K, self.rmax)
        Nj = Ng[ginv]  # (a, d, K)
        qg = gq[gk]
        qk = (qg[:, None] * self.card_of_value)[:, None, :] if self.needs_q else qg  # (a, 1, K)
        cellv = np.empty((a, K))
        cuts = ks.searchsorted(self.run_ends).tolist()
        lo = 0
        for (f, hard, _), hi in zip(self.runs, cuts, strict=True):
            if lo == hi:
                continue
            N = counts[lo:hi]
            if hard:
                nj = Nj[lo:hi]
                N[..., 0] = nj - _slot_sum(N, 1)
            else:
                nj = _slot_sum(N, 0)
            cellv[lo:hi] = self._cells(f, N, nj, qk[lo:hi], ks[lo:hi, None, None]).sum(axis=1)
            lo = hi
        res = np.add.reduceat(cellv, self.first_value, axis=1)
        if self.score == "bic":
            res -= qg[:, None] * self.ecards * self.penalty[ks][:, None]
        return res


def _slot_sum(N: np.ndarray, start: int) -> np.ndarray:
    """Sum over the last axis from ``start``, slot by slot (faster than sum on a short axis)."""
    if N.shape[-1] <= start:
        return np.zeros(N.shape[:-1])
    out = N[..., start].copy()
    for v in range(start + 1, N.shape[-1]):
        out += N[..., v]
    return out


def _search_group(
    table: CompressedData,
    nodes: list[_Node],
    ccols: list[int],
    allowed: np.ndarray,
    score: str,
    ess: float,
    n: int,
) -> tuple[list[float], list[list[tuple[int, float]]]]:
    """K2 for nodes sharing one order of candidates.

    Returns each node's score without parents and its accepted steps (candidate, score).
    """
    m, u, C = len(nodes), table.n_rows, len(ccols)
    # Score formulas run on contiguous runs of nodes: order them by formula and observation.
    keys = [(_formula(score, nd), nd.soft is not None) for nd in nodes]
    order = sorted(range(m), key=keys.__getitem__)
    nodes_s = [nodes[i] for i in order]
    xt = table.uniq[:, [table.pos[c] for c in ccols]] if C else np.zeros((u, 0), dtype=np.int64)
    ecards = np.array([table.cards[c] for c in ccols], dtype=np.int64)
    sc = _Scorer(table, nodes_s, score, ess, n, xt, ecards)
    best = sc.empty()
    first = best.tolist()
    # Groups of nodes with the same parents, chosen in the same order (hence the same
    # labels): at first one group, no parents.
    gid = np.zeros(m, dtype=np.int64)
    glabels = np.zeros((1, u), dtype=np.int64)  # compact configuration of each group's parents
    gd = np.ones(1, dtype=np.int64)  # distinct configurations of each group's parents
    gq = np.ones(1)  # true number of parent configurations
    d = 1
    limit = np.array([nd.limit for nd in nodes_s], dtype=np.int64)
    taken = ~allowed[order]  # (m, C): candidates a node may not (or no longer) take
    active = (limit > 0) & ~taken.all(axis=1)
    act = active.nonzero()[0]
    levels: list[tuple[list[int], list[int], list[float]]] = []
    while len(act):
        vals = sc.scores(act, gid, glabels, gd, gq, d)
        vals[taken[act]] = -np.inf
        # The earliest candidate within rounding of the best wins (an exact tie in exact
        # arithmetic must not be decided by the summation order), and it must improve
        # on the current score by more than rounding.
        ba = best[act]
        tol = TIE_RTOL * np.maximum(1.0, np.abs(ba))
        j = (vals >= (vals.max(axis=1) - tol)[:, None]).argmax(axis=1)
        top = vals.ravel()[j + C * np.arange(len(act))]
        better = top > ba + tol
        ks, jj, top = act[better], j[better], top[better]
        if not len(ks):
            break
        best[ks] = top
        taken[ks, jj] = True
        levels.append((ks.tolist(), jj.tolist(), top.tolist()))
        # The winners' new groups: (old group, candidate taken), numbered in that order.
        key = gid[ks] * C + jj
        seen = np.zeros(len(gd) * C, dtype=bool)
        seen[key] = True
        new = seen.nonzero()[0]
        parent, cand = new // C, new % C
        glabels, gd = _refine(glabels[parent], gd[parent], xt[:, cand].T, ecards[cand])
        d = int(gd.max())
        gq = gq[parent] * ecards[cand]
        gid[ks] = (seen.cumsum() - 1)[key]
        # Every node still searching took one parent per level.
        act = ks[limit[ks] > len(levels)]
    steps: list[list[tuple[int, float]]] = [[] for _ in range(m)]
    for ks_l, jj_l, top_l in levels:
        for k, c, v in zip(ks_l, jj_l, top_l, strict=True):
            steps[k].append((c, v))
    first_out: list[float] = [0.0] * m
    steps_out: list[list[tuple[int, float]]] = [[] for _ in range(m)]
    for k, (i, b) in enumerate(zip(order, first, strict=True)):
        first_out[i] = b
        steps_out[i] = steps[k]
    return first_out, steps_out


def _refine(labels: np.ndarray, d: np.ndarray, extra: np.ndarray, cards: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Compact labels of each row's configuration refined by one more parent, and their number.

    ``labels`` (a, u) < ``d`` (a,); ``extra`` (a, u): the new parent's values, ``cards``
    its cardinality. Labels stay in the order of the refined configurations and below
    u, so the codes never grow with the product of the cardinalities.
    """
    off = np.zeros(len(d) + 1, dtype=np.int64)
    (d * cards).cumsum(out=off[1:])
    flat = labels * cards[:, None] + extra
    flat += off[:-1, None]
    present = np.zeros(int(off[-1]), dtype=bool)
    present[flat] = True
    before = np.zeros(len(present) + 1, dtype=np.int64)  # configurations seen before each one
    present.cumsum(out=before[1:])
    start = before[off[:-1]]
    return before[flat] - start[:, None], before[off[1:]] - start
