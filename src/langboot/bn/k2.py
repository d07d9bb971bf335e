"""K2 structure search (Cooper & Herskovits 1992) as pinned down in docs/method.md#k2."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from langboot.bn.counting import CompressedData
from langboot.bn.priors import Prior
from langboot.bn.scores import family_score
from langboot.bn.structure import Structure
from langboot.data.schema import Schema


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
) -> Structure | tuple[Structure, K2Trace]:
    """Greedy K2 search of each node's parents.

    Each node starts without parents and repeatedly adds the single candidate that most
    increases its family score, while the score strictly increases and the fan-in limit
    allows. Candidates are tried in the given order and an exact tie goes to the earliest
    (as MATLAB's ``max`` did in the reference implementation).

    Nodes whose candidate lists, cardinality, prior and fan-in are identical (the word
    nodes) are searched together: the family scores of all of them for one parent set
    come from a single vectorised count, and are cached by parent set.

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
    """
    cards = schema.cardinalities
    priors = dict(priors or {})
    soft = dict(soft or {})
    fan = (lambda node: max_fan_in) if isinstance(max_fan_in, int) else (lambda node: max_fan_in.get(node, 10))

    # Group nodes searched together.
    groups: dict[tuple, list[str]] = {}
    for node, cands in candidates.items():
        prior = priors.get(node, Prior.ml())
        key = (tuple(cands), cards[schema.index(node)], prior, fan(node), node in soft)
        groups.setdefault(key, []).append(node)

    # Count once per distinct configuration of all columns any parent can come from.
    key_cols = sorted({schema.index(c) for cands in candidates.values() for c in cands})
    compressed = CompressedData(data, key_cols, cards)
    index = {name: i for i, name in enumerate(schema.names)}
    parents: dict[str, tuple[str, ...]] = {name: () for name in schema.names}
    trace: dict[str, tuple[tuple[str | None, float], ...]] = {}
    for (cands, r, prior, limit, is_soft), members in groups.items():
        child_cols = [schema.index(m) for m in members]
        soft_block = np.stack([soft[m] for m in members], axis=1) if is_soft else None
        scores_for = _GroupScorer(compressed, index, child_cols, r, prior, soft_block, score, ess, data.shape[0])

        # Level-synchronous greedy search: members that share their current parent set
        # are extended together (one count and one score array for all of them). Each
        # member still follows exactly its own greedy K2 path.
        current: list[frozenset[str]] = [frozenset()] * len(members)
        chosen: list[list[str]] = [[] for _ in members]
        best = scores_for(frozenset()).astype(np.float64).copy()
        steps: list[list[tuple[str | None, float]]] = [[(None, float(b))] for b in best]
        active = np.ones(len(members), dtype=bool) if limit > 0 else np.zeros(len(members), dtype=bool)
        while active.any():
            by_set: dict[frozenset[str], list[int]] = {}
            for k in np.nonzero(active)[0].tolist():
                by_set.setdefault(current[k], []).append(k)
            for cur, ks in by_set.items():
                pool = [c for c in cands if c not in cur]
                if not pool:
                    active[ks] = False
                    continue
                vals = scores_for.extensions(cur, pool)[:, ks]  # (n_pool, len(ks))
                j = np.argmax(vals, axis=0)  # first maximum wins ties
                top = vals[j, np.arange(len(ks))]
                for k, jj, v in zip(ks, j.tolist(), top.tolist(), strict=True):
                    if not v > best[k]:
                        active[k] = False
                        continue
                    best[k] = v
                    chosen[k].append(pool[jj])
                    current[k] = cur | {pool[jj]}
                    steps[k].append((pool[jj], v))
                    if len(chosen[k]) >= limit:
                        active[k] = False
        for k, node in enumerate(members):
            parents[node] = tuple(chosen[k])
            trace[node] = tuple(steps[k])
    structure = Structure.from_parents(parents, schema)
    return (structure, K2Trace(trace)) if return_trace else structure


class _GroupScorer:
    """Family scores of a group of children for parent sets, cached by parent set."""

    def __init__(self, compressed, index, child_cols, r, prior, soft_block, score, ess, n) -> None:
        self.c = compressed
        self.m, self.r = len(child_cols), r
        self.prior, self.score, self.ess, self.n = prior, score, ess, n
        self.index = index
        self.stats = compressed.stats(child_cols, r, soft_block)
        self.cache: dict[frozenset[str], np.ndarray] = {}

    def _score(self, counts: np.ndarray, q) -> np.ndarray:
        return family_score(counts, self.score, n_examples=self.n, prior=self.prior, ess=self.ess, q=q)

    def extensions(self, current: frozenset[str], pool: list[str]) -> np.ndarray:
        """Scores of ``current | {c}`` for each candidate ``c`` in ``pool``: (len(pool), m)."""
        todo = [c for c in pool if current | {c} not in self.cache]
        if todo:
            pcols = [self.index[p] for p in current]
            counts, qs = self.c.extension_counts(self.stats, self.m, self.r, pcols, [self.index[c] for c in todo])
            got = self._score(counts, qs[:, None])
            for c, row in zip(todo, got, strict=True):
                self.cache[current | {c}] = row
        return np.stack([self.cache[current | {c}] for c in pool])

    def __call__(self, ps: frozenset[str]) -> np.ndarray:
        got = self.cache.get(ps)
        if got is None:
            got = self._score(self.c.counts(self.stats, self.m, self.r, [self.index[p] for p in ps]), None)
            self.cache[ps] = got
        return got
