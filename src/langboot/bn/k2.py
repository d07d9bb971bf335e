"""K2 structure search (Cooper & Herskovits 1992) as pinned down in docs/method.md#k2."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from langboot.bn.counting import CHUNK_ELEMENTS, CompressedData, compact_labels, extension_counts
from langboot.bn.priors import Prior
from langboot.bn.scores import family_score, xlogx_table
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
    values, built in one pass over the data. Nodes whose candidate lists, cardinality,
    prior and fan-in are identical (the word nodes) are searched together, level by
    level: one weighted bincount over the table gives the counts of every (node,
    candidate) extension of every node still searching, and one vectorised score call
    scores them all. Each node still follows exactly its own greedy K2 path.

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
    cards = schema.cardinalities
    priors = dict(priors or {})
    soft = dict(soft or {})
    fan = (lambda node: max_fan_in) if isinstance(max_fan_in, int) else (lambda node: max_fan_in.get(node, 10))

    # Group nodes searched together: same cardinality, prior, fan-in and kind of
    # observation. A group's candidate list is the union of its members' lists, each
    # member restricted to its own (K2 on the affordance nodes: each may take parents
    # among the nodes before it); lists whose orders disagree stay in separate groups.
    groups: dict[tuple, tuple[list[str], list[str]]] = {}
    no_prior = Prior.ml()
    for node, cands in candidates.items():
        prior = priors.get(node, no_prior)
        base = (cards[schema.index(node)], prior, fan(node), node in soft)
        k = 0
        while True:
            key = base + (k,)
            union, members = groups.setdefault(key, ([], []))
            merged = _merge_order(union, list(cands))
            if merged is not None:
                union[:] = merged
                members.append(node)
                break
            k += 1
    key_cols = sorted(schema.index(c) for c in set().union(*map(set, {tuple(c) for c in candidates.values()})))
    if table is None or not set(key_cols) <= set(table.key_cols):
        table = CompressedData(data, key_cols, cards)
    n = data.shape[0]
    parents: dict[str, tuple[str, ...]] = {name: () for name in schema.names}
    trace: dict[str, tuple[tuple[str | None, float], ...]] = {}
    for (r, prior, limit, is_soft, _), (union, members) in groups.items():
        child_cols = [schema.index(m) for m in members]
        soft_block = np.stack([soft[m] for m in members], axis=1) if is_soft else None
        col = {c: j for j, c in enumerate(union)}
        allowed = np.zeros((len(members), len(union)), dtype=bool)
        rows: dict[tuple[str, ...], list[int]] = {}
        for k, mname in enumerate(members):
            rows.setdefault(tuple(candidates[mname]), []).append(k)
        for cl, ks in rows.items():
            allowed[np.ix_(ks, [col[c] for c in cl])] = True
        chosen = _search_group(
            table, schema, child_cols, union, allowed, r, prior, limit, soft_block, score, ess, n
        )
        for node, steps in zip(members, chosen, strict=True):
            parents[node] = tuple(p for p, _ in steps[1:] if p is not None)
            trace[node] = steps
    structure = Structure.from_parents(parents, schema)
    return (structure, K2Trace(trace)) if return_trace else structure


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


def _search_group(
    table: CompressedData,
    schema: Schema,
    child_cols: list[int],
    cands: list[str],
    allowed: np.ndarray,
    r: int,
    prior: Prior,
    limit: int,
    soft_block: np.ndarray | None,
    score: str,
    ess: float,
    n: int,
) -> list[tuple[tuple[str | None, float], ...]]:
    """K2 for children sharing candidates, cardinality, prior and fan-in; their traces."""
    m, u = len(child_cols), table.n_rows
    stats2d = table.stats(child_cols, r, soft_block)  # (u, m * r)
    stats = np.ascontiguousarray(stats2d.reshape(u, m, r).transpose(1, 0, 2))  # (m, u, r)

    # Hard counts are integers: BIC with maximum likelihood looks k log k up.
    lut = xlogx_table(n) if soft_block is None and score == "bic" and prior.kind == "ml" else None

    def scored(counts: np.ndarray, q) -> np.ndarray:
        return family_score(counts, score, n_examples=n, prior=prior, ess=ess, q=q, xlogx=lut)

    best = np.array(scored(table.counts(stats2d, m, r, []), None), dtype=np.float64)
    steps: list[list[tuple[str | None, float]]] = [[(None, float(b))] for b in best]
    if limit <= 0 or not cands or m == 0:
        return [tuple(s) for s in steps]
    C = len(cands)
    ccols = [schema.index(c) for c in cands]
    extra = np.stack([table.column(c) for c in ccols])  # (C, u)
    ecards = np.array([table.cards[c] for c in ccols], dtype=np.int64)
    labels = np.zeros((m, u), dtype=np.int64)  # compact configuration of each child's parents
    q = np.ones(m)  # true number of parent configurations
    taken = ~allowed  # (m, C): candidates a child may not (or no longer) take
    n_chosen = np.zeros(m, dtype=np.int64)
    active = np.ones(m, dtype=bool)
    # Children per bincount, so that its index array stays below CHUNK_ELEMENTS.
    per_chunk = max(1, CHUNK_ELEMENTS // max(1, C * u * int(ecards.max()) * r))
    while active.any():
        act = np.flatnonzero(active)
        vals = np.empty((len(act), C))
        for a in range(0, len(act), per_chunk):
            ks = act[a : a + per_chunk]
            counts = extension_counts(stats[ks], labels[ks], extra, ecards)
            vals[a : a + len(ks)] = scored(counts, q[ks, None] * ecards[None, :])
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
        n_chosen[ks] += 1
        q[ks] *= ecards[jj]
        labels[ks] = compact_labels(labels[ks] * ecards[jj, None] + extra[jj])
        for k, c, v in zip(ks.tolist(), jj.tolist(), top[better].tolist(), strict=True):
            steps[k].append((cands[c], v))
        active[ks[n_chosen[ks] >= limit]] = False
    return [tuple(s) for s in steps]
