"""Soft and hard accuracy; the 4 x 2 table; an independent brute-force check."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.bn import WordAffordanceModel
from langboot.data import QUERY_NODES, tokenize
from langboot.evaluation import evaluate, score_posteriors


def test_score_posteriors_by_hand():
    P = np.array([[0.1, 0.6, 0.3], [0.0, 0.0, 0.0], [0.5, 0.5, 0.0]])
    C = np.array([[True, False, True], [True, False, False], [False, True, False]])
    soft, hard = score_posteriors(P, C)
    np.testing.assert_allclose(soft, [0.4, 0.0, 0.5])
    # All-zero posterior -> first cell; ties -> first maximum.
    np.testing.assert_array_equal(hard, [0.0, 1.0, 0.0])


def brute_force_posteriors(model: WordAffordanceModel, texts) -> np.ndarray:
    """p(A, C, Sh, Si | words) by enumerating the 2,592 affordance configurations."""
    net, schema = model.network_, model.schema_
    aff = schema.affordance_names
    cards = [schema[a].cardinality for a in aff]
    grid = np.indices(cards).reshape(len(aff), -1).T  # (2592, 8)
    col = {a: i for i, a in enumerate(aff)}
    px = np.ones(len(grid))
    for a in aff:
        ps = net.structure.parents_of(a)
        px *= net.cpts[a][tuple(grid[:, col[p]] for p in ps) + (grid[:, col[a]],)]
    p1, rs = {}, np.ones(len(grid))
    for w in schema.word_names:
        ps = net.structure.parents_of(w)
        rows = net.cpts[w][tuple(grid[:, col[p]] for p in ps)]
        if not ps:
            rows = np.broadcast_to(rows, (len(grid), 2))
        p1[w] = rows[:, 1]
        rs *= rows.sum(axis=1)
    out = []
    for t in texts:
        words = [w for w in dict.fromkeys(tokenize(t)) if w in p1]
        f = px * rs
        for w in words:
            with np.errstate(invalid="ignore"):
                f = f * np.where(rs > 0, p1[w] / np.where(rs > 0, rs, 1), 0)  # replace w's rowsum by p1
        post = f.reshape(cards).sum(axis=tuple(range(4, len(aff))))
        z = post.sum()
        out.append(post / z if z > 0 else np.zeros_like(post))
    return np.array(out)


@pytest.mark.parametrize("which", ["labeled", "recognized"])
@pytest.mark.parametrize("with_aff", [True, False])
def test_engine_matches_enumeration_on_authors_data(conditions, corpus, which, with_aff):
    m = conditions.model(which, "with_affordances" if with_aff else "without_affordances")
    ev = evaluate(m, corpus.instructions)
    want = brute_force_posteriors(m, corpus.instructions.texts)
    np.testing.assert_allclose(ev.posteriors, want, atol=1e-12)


def test_instructions_are_all_in_vocabulary(corpus):
    vocab = set(corpus.schema.word_names)
    for t in corpus.instructions.texts:
        assert set(tokenize(t)) <= vocab, t


def test_query_nodes_order():
    assert QUERY_NODES == ("Action", "Color", "Shape", "Size")
