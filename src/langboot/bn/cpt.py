"""Conditional probability tables from counts (docs/method.md#parameters)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from langboot.bn.counting import CompressedData
from langboot.bn.priors import Prior
from langboot.bn.structure import Structure
from langboot.data.schema import Schema


def estimate_cpt(counts: np.ndarray, prior: Prior) -> np.ndarray:
    """Normalise counts of shape ``(..., q, r)`` with a Dirichlet prior.

    With the ``"ml"`` prior a parent configuration never seen has an all-zero row (the
    reference implementation's behaviour, which the paper's numbers depend on).
    """
    q, r = counts.shape[-2:]
    a = prior.pseudo_count(q, r)
    total = counts + a
    norm = total.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        cpt = np.where(norm > 0, total / np.where(norm > 0, norm, 1.0), 0.0)
    return cpt


def fit_cpts(
    data: np.ndarray,
    schema: Schema,
    structure: Structure,
    priors: Mapping[str, Prior],
    soft: Mapping[str, np.ndarray] | None = None,
    table: CompressedData | None = None,
) -> dict[str, np.ndarray]:
    """Estimate every CPT of ``structure``.

    ``table`` (optional) is a :class:`CompressedData` of ``data`` whose key columns
    include every parent, e.g. the one :func:`~langboot.bn.k2.k2_search` counted on:
    the CPTs are then reductions of the same table, without another pass over the data.

    Returns
    -------
    dict node -> ndarray of shape (card(parent_1), ..., card(parent_k), card(node))
        Parents in the structure's order; the last axis is the node.
    """
    cards = schema.cardinalities
    soft = dict(soft or {})
    # Group nodes with one parent set and cardinality so each group is one count, and
    # count on the distinct configurations of the parent columns (see CompressedData).
    groups: dict[tuple, list[str]] = {}
    for node, ps in structure:
        groups.setdefault((ps, cards[schema.index(node)], node in soft), []).append(node)
    key_cols = sorted({schema.index(p) for _, ps in structure for p in ps})
    if table is not None and set(key_cols) <= set(table.key_cols):
        compressed = table
    else:
        compressed = CompressedData(data, key_cols, cards)
    # Statistics of all hard-observed nodes of one cardinality in one count.
    hard: dict[int, tuple[np.ndarray, dict[str, int]]] = {}
    for r in {r for (_, r, sf) in groups if not sf}:
        names = [m for (_, rr, sf), ms in groups.items() if rr == r and not sf for m in ms]
        st = compressed.stats([schema.index(n) for n in names], r).reshape(compressed.n_rows, len(names), r)
        hard[r] = (st, {n: i for i, n in enumerate(names)})
    cpts: dict[str, np.ndarray] = {}
    for (ps, r, is_soft), members in groups.items():
        pcols = [schema.index(p) for p in ps]
        if is_soft:
            sblock = np.stack([soft[m] for m in members], axis=1)
            stats = compressed.stats([schema.index(m) for m in members], r, sblock)
        else:
            st, pos = hard[r]
            stats = st[:, [pos[m] for m in members]].reshape(compressed.n_rows, -1)
        counts = compressed.counts(stats, len(members), r, pcols)
        shape = tuple(cards[c] for c in pcols) + (r,)
        by_prior: dict[Prior, list[int]] = {}
        for k, node in enumerate(members):
            by_prior.setdefault(priors.get(node, Prior.ml()), []).append(k)
        for prior, ks in by_prior.items():
            tables = estimate_cpt(counts[ks], prior)
            for k, tab in zip(ks, tables, strict=True):
                cpt = tab.reshape(shape)
                cpt.flags.writeable = False
                cpts[members[k]] = cpt
    return {node: cpts[node] for node in structure.nodes}
