"""Synthetic networks: sampling, structure recovery, and exact inference on larger networks."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.bn import WordAffordanceModel
from langboot.bn.synthetic import random_problem

QUERY = ("Action", "Color", "Shape", "Size")


def test_sampling_is_seeded_and_follows_the_cpts():
    p = random_problem(8, 10, seed=4)
    a, b = p.sample(3000, seed=1), p.sample(3000, seed=1)
    np.testing.assert_array_equal(a.data, b.data)
    assert not np.array_equal(a.data, p.sample(3000, seed=2).data)
    # A root's empirical distribution is close to its CPT (3000 draws: within 0.04).
    freq = np.bincount(a.column("Color"), minlength=4) / 3000
    np.testing.assert_allclose(freq, p.cpts["Color"], atol=0.04)


def test_k2_recovers_the_generating_word_parents():
    p = random_problem(8, 30, seed=0)
    ds = p.sample(20_000, seed=1)
    m = WordAffordanceModel().fit(ds)
    words = p.schema.word_names
    same = sum(set(m.structure_.parents_of(w)) == set(p.structure.parents_of(w)) for w in words)
    assert same >= 0.9 * len(words)


def brute_force_posterior(model, said: list[str]) -> np.ndarray:
    """P(Action, Color, Shape, Size | said words = present) from the full joint."""
    net = model.network_
    schema = net.schema
    aff = schema.affordance_names
    cards = [schema[a].cardinality for a in aff]
    joint = np.ones(cards)
    axes = {a: i for i, a in enumerate(aff)}

    def expand(table: np.ndarray, parents: tuple[str, ...]) -> np.ndarray:
        # Broadcast a table over `parents` to the joint's shape.
        order = sorted(range(len(parents)), key=lambda k: axes[parents[k]])
        t = np.transpose(table, order)
        shape = [1] * len(aff)
        for k in order:
            shape[axes[parents[k]]] = cards[axes[parents[k]]]
        return t.reshape(shape)

    for a in aff:
        ps = net.structure.parents_of(a)
        cpt = net.cpts[a]  # (parents..., a)
        # Move the node's own axis into the parents list and broadcast.
        joint = joint * expand(cpt, ps + (a,))
    for w in schema.word_names:
        ps = net.structure.parents_of(w)
        cpt = net.cpts[w]
        factor = cpt[..., 1] if w in said else cpt.sum(axis=-1)  # unsaid words: row sums (METHOD §4)
        joint = joint * expand(factor, ps)
    keep = tuple(axes[q] for q in QUERY)
    marg = joint.sum(axis=tuple(i for i in range(len(aff)) if i not in keep))
    z = marg.sum()
    return marg / z if z > 0 else marg


@pytest.mark.parametrize("n_affordances", [8, 12])
def test_inference_stays_exact_on_larger_affordance_networks(n_affordances):
    """The contraction order changes the cost, never the answer: equal to the full joint
    (12 affordance nodes: 186,624 joint configurations)."""
    p = random_problem(n_affordances, 12, seed=7)
    ds = p.sample(3000, seed=8)
    m = WordAffordanceModel().fit(ds)
    instructions = p.instructions(6, seed=9)
    batch = m.posterior_batch(QUERY, instructions).probabilities
    for k, words in enumerate(instructions):
        want = brute_force_posterior(m, list(words))
        np.testing.assert_allclose(batch[k], want, rtol=1e-9, atol=1e-12)
