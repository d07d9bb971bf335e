"""Conditional probability tables from counts (docs/method.md#parameters)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from langboot.bn.counting import CompressedData, _check_table
from langboot.bn.priors import Prior
from langboot.bn.structure import Structure
from langboot.data.dataset import Dataset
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
    The counts of all nodes of one cardinality are one weighted bincount of the table's
    :meth:`~CompressedData.entries`, and their CPTs the rows of one normalised array.

    Returns
    -------
    dict node -> ndarray of shape (card(parent_1), ..., card(parent_k), card(node))
        Parents in the structure's order; the last axis is the node. Read-only.
    """
    cards = schema.cardinalities
    soft = soft or {}
    fams = structure.families
    index = {name: i for i, name in enumerate(schema.names)}
    col_of = [index[p] if p in index else schema.index(p) for p, _ in fams]
    sets: dict[tuple[str, ...], int] = {}
    for _, ps in fams:
        sets.setdefault(ps, len(sets))
    key_cols = sorted({index[p] if p in index else schema.index(p) for ps in sets for p in ps})
    if table is not None and set(key_cols) <= set(table.key_cols):
        compressed = table
    else:
        compressed = CompressedData(data, key_cols, cards)
    # Each distinct parent set's configuration (row-major over its parents) on every
    # distinct row: one small product of the rows with the sets' mixed-radix weights.
    radix = np.zeros((len(sets), len(compressed.key_cols)), dtype=np.int64)
    q_set, shape_set = [], []
    for ps, g in sets.items():
        q = 1
        for p in reversed(ps):
            c = index[p]
            radix[g, compressed.pos[c]] = q
            q *= cards[c]
        q_set.append(q)
        shape_set.append(tuple(cards[index[p]] for p in ps))
    r_of = [cards[c] for c in col_of]
    _check_table(max(q * r for q, r in zip([q_set[sets[ps]] for _, ps in fams], r_of, strict=True)))
    if max(q_set) < 2**53:  # exact in float64, and a BLAS product
        cfg = (radix.astype(np.float64) @ compressed.uniq.T.astype(np.float64)).astype(np.int64)
    else:
        cfg = radix @ compressed.uniq.T
    cpts: dict[str, np.ndarray] = {}
    for r in sorted(set(r_of)):
        idx = [i for i, rr in enumerate(r_of) if rr == r]
        hard = [i for i in idx if fams[i][0] not in soft]
        parts = [(hard, compressed.entries([col_of[i] for i in hard], [r] * len(hard)))]
        # Soft nodes: expected counts summed per parent set (the sums' rounding then does
        # not depend on which other nodes are fitted).
        by_set: dict[tuple[str, ...], list[int]] = {}
        for i in idx:
            if fams[i][0] in soft:
                by_set.setdefault(fams[i][1], []).append(i)
        for members in by_set.values():
            sm = [soft[fams[i][0]] for i in members]
            parts.append((members, compressed.entries([col_of[i] for i in members], [r] * len(members), sm)))
        if len(parts) > 1:
            idx = [i for members, _ in parts for i in members]
            shift = np.cumsum([0] + [len(members) for members, _ in parts[:-1]])
            e_node, e_row, e_val, e_w = (
                np.concatenate([ent[0] + sh for (_, ent), sh in zip(parts, shift, strict=True)]),
                *(np.concatenate([ent[j] for _, ent in parts]) for j in (1, 2, 3)),
            )
        else:
            e_node, e_row, e_val, e_w = parts[0][1]
        g_of = [sets[fams[i][1]] for i in idx]
        q_of = [q_set[g] for g in g_of]
        off = np.zeros(len(idx) + 1, dtype=np.int64)
        np.cumsum(q_of, out=off[1:])
        rows = int(off[-1])
        flat = (off[e_node] + cfg.ravel()[np.asarray(g_of, dtype=np.int64)[e_node] * cfg.shape[1] + e_row]) * r + e_val
        counts = np.bincount(flat, weights=e_w, minlength=rows * r).reshape(rows, r)
        # The same arithmetic as estimate_cpt, row by row.
        a = [priors.get(fams[i][0], _ML).pseudo_count(q, r) for i, q in zip(idx, q_of, strict=True)]
        total = counts + np.repeat(np.array(a, dtype=np.float64), q_of)[:, None]
        norm = total.sum(axis=-1, keepdims=True)
        if not np.isfinite(norm).all():
            row = int(np.argwhere(~np.isfinite(norm[:, 0]))[0, 0])
            node = fams[idx[int(np.searchsorted(off, row, side="right")) - 1]][0]
            raise ValueError(f"the counts and prior pseudo counts of the CPT of {node!r} "
                             f"({priors.get(node, _ML).kind}:{priors.get(node, _ML).strength:g}) overflow a float")
        seen = norm > 0
        cpt = np.where(seen, total / np.where(seen, norm, 1.0), 0.0)
        cpt.flags.writeable = False  # the views below are read-only too
        bounds = off.tolist()
        for k, (i, g) in enumerate(zip(idx, g_of, strict=True)):
            cpts[fams[i][0]] = cpt[bounds[k] : bounds[k + 1]].reshape(shape_set[g] + (r,))
    return {node: cpts[node] for node in structure.nodes}


_ML = Prior.ml()


def soft_word_evidence(word_confidences: np.ndarray, dataset: Dataset, where: str) -> dict[str, np.ndarray]:
    """Recognizer word confidences as soft observations of the word nodes, checked.

    ``word_confidences`` (n_examples, n_words) is the probability that each word was
    said; each word node gets the expected indicators ``[1 - p, p]`` of its two values
    (the ``soft`` argument of :func:`fit_cpts` and of K2). ``where`` names the caller
    in the errors (a wrong shape, a value that is not a finite probability).
    """
    schema = dataset.schema
    conf = np.asarray(word_confidences, dtype=np.float64)
    shape = (len(dataset), len(schema.word_names))
    if conf.shape != shape:
        raise ValueError(f"the parameter word_confidences of {where} must have shape {shape}; got {conf.shape}")
    bad = ~np.isfinite(conf)
    if bad.any():
        r, c = (int(x[0]) for x in np.nonzero(bad))
        more = int(bad.sum()) - 1
        raise ValueError(
            f"the parameter word_confidences of {where} must be finite probabilities; "
            f"got {float(conf[r, c])} at row {r}, column {c} (word {schema.word_names[c]!r})"
            + (f" and {more} more" if more else "")
        )
    if ((conf < 0) | (conf > 1)).any():
        raise ValueError(f"the parameter word_confidences of {where} must lie in [0, 1]")
    return {w: np.stack([1 - conf[:, k], conf[:, k]], axis=1) for k, w in enumerate(schema.word_names)}
