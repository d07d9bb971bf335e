"""Conditional probability tables from counts (METHOD section 4)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from langboot.bn.counting import family_counts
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
) -> dict[str, np.ndarray]:
    """Estimate every CPT of ``structure``.

    Returns
    -------
    dict node -> ndarray of shape (card(parent_1), ..., card(parent_k), card(node))
        Parents in the structure's order; the last axis is the node.
    """
    cards = schema.cardinalities
    soft = dict(soft or {})
    # Group nodes with one parent set and cardinality so each group is one count.
    groups: dict[tuple, list[str]] = {}
    for node, ps in structure:
        groups.setdefault((ps, cards[schema.index(node)], node in soft), []).append(node)
    cpts: dict[str, np.ndarray] = {}
    for (ps, r, is_soft), members in groups.items():
        pcols = [schema.index(p) for p in ps]
        block = np.stack([soft[m] for m in members], axis=1) if is_soft else None
        counts = family_counts(data, [schema.index(m) for m in members], pcols, cards, r, soft=block)
        shape = tuple(cards[c] for c in pcols) + (r,)
        for k, node in enumerate(members):
            cpt = estimate_cpt(counts[k], priors.get(node, Prior.ml())).reshape(shape)
            cpt.flags.writeable = False
            cpts[node] = cpt
    return {node: cpts[node] for node in structure.nodes}
