"""K2 structure search (Cooper & Herskovits 1992) as pinned down in METHOD section 3."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from langboot.bn.counting import ChildBlock, family_counts, parent_configurations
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
    n = data.shape[0]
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

    parents: dict[str, tuple[str, ...]] = {name: () for name in schema.names}
    trace: dict[str, tuple[tuple[str | None, float], ...]] = {}
    for (cands, r, prior, limit, is_soft), members in groups.items():
        child_cols = [schema.index(m) for m in members]
        soft_block = np.stack([soft[m] for m in members], axis=1) if is_soft else None
        scores_for = _GroupScorer(data, schema, child_cols, r, prior, soft_block, score, ess)

        for k, node in enumerate(members):
            current: frozenset[str] = frozenset()
            best = float(scores_for(current)[k])
            steps: list[tuple[str | None, float]] = [(None, best)]
            chosen: list[str] = []
            while len(chosen) < limit:
                pool = [c for c in cands if c not in current]
                if not pool:
                    break
                vals = np.array([scores_for(current | {c})[k] for c in pool])
                j = int(np.argmax(vals))  # first maximum wins ties
                if not vals[j] > best:
                    break
                best = float(vals[j])
                chosen.append(pool[j])
                current = current | {pool[j]}
                steps.append((pool[j], best))
            parents[node] = tuple(chosen)
            trace[node] = tuple(steps)
    structure = Structure.from_parents(parents, schema)
    return (structure, K2Trace(trace)) if return_trace else structure


class _GroupScorer:
    """Family scores of a group of children for one parent set, cached by parent set."""

    def __init__(self, data, schema, child_cols, r, prior, soft_block, score, ess) -> None:
        self.data, self.schema, self.cols, self.r = data, schema, child_cols, r
        self.prior, self.soft, self.score, self.ess = prior, soft_block, score, ess
        self.cards = schema.cardinalities
        self.block = ChildBlock(data, child_cols, r) if soft_block is None and len(child_cols) > 1 else None
        self.cache: dict[frozenset[str], np.ndarray] = {}

    def __call__(self, ps: frozenset[str]) -> np.ndarray:
        got = self.cache.get(ps)
        if got is None:
            pcols = sorted(self.schema.index(p) for p in ps)
            if self.block is not None:
                counts = self.block.counts(*parent_configurations(self.data, pcols, self.cards))
            else:
                counts = family_counts(self.data, self.cols, pcols, self.cards, self.r, soft=self.soft)
            n = self.data.shape[0]
            got = family_score(counts, self.score, n_examples=n, prior=self.prior, ess=self.ess)
            self.cache[ps] = got
        return got
