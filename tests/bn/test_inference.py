"""Exact inference: hand-computed answers, brute-force enumeration, invariants."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from langboot.bn import BayesNet, InferenceEngine, Structure
from langboot.data import Schema, Variable


def chain_net() -> BayesNet:
    """A -> B -> W, with W a word whose row for B = 2 was never seen (all zero)."""
    schema = Schema(
        (
            Variable("A", "affordance", ("a0", "a1")),
            Variable("B", "affordance", ("b0", "b1", "b2")),
            Variable.word("w"),
        )
    )
    s = Structure((("A", ()), ("B", ("A",)), ("w", ("B",))))
    cpts = {
        "A": np.array([0.3, 0.7]),
        "B": np.array([[0.5, 0.25, 0.25], [0.1, 0.6, 0.3]]),
        "w": np.array([[0.8, 0.2], [0.4, 0.6], [0.0, 0.0]]),
    }
    return BayesNet(schema, s, cpts)


def joint(net: BayesNet) -> np.ndarray:
    """Brute-force joint table over all nodes in schema order (the oracle)."""
    names = net.schema.names
    cards = net.schema.cardinalities
    J = np.zeros(cards)
    for combo in itertools.product(*(range(c) for c in cards)):
        p = 1.0
        val = dict(zip(names, combo, strict=True))
        for n, ps in net.structure:
            p *= net.cpts[n][tuple(val[q] for q in ps) + (val[n],)]
        J[combo] = p
    return J


def test_hand_computed_posterior():
    e = InferenceEngine(chain_net())
    # With no evidence the all-zero row of w removes B = b2 (it is not summed to 1).
    post = e.query(["A"])
    pa = np.array([0.3 * 0.75, 0.7 * 0.7])
    np.testing.assert_allclose(post.probabilities[0], pa / pa.sum(), rtol=1e-12)
    assert post.evidence_probability[0] == pytest.approx(pa.sum())
    # p(A | w = 1): a0: .3*(.5*.2 + .25*.6) = .075; a1: .7*(.1*.2 + .6*.6) = .266
    post = e.query(["A"], {"w": "w"})
    np.testing.assert_allclose(post.probabilities[0], np.array([0.075, 0.266]) / 0.341, rtol=1e-12)
    # Impossible evidence: a zero posterior and probability 0, never NaN.
    post = e.query(["A"], {"B": "b2"})
    assert post.impossible[0]
    np.testing.assert_array_equal(post.probabilities[0], [0.0, 0.0])


def test_soft_evidence_equals_weighted_hard():
    e = InferenceEngine(chain_net())
    soft = e.query(["A"], soft_evidence={"B": [0.2, 1.0, 0.0]})
    J = joint(chain_net()).sum(axis=2)  # sum w out (rows sum to 0 or 1)
    want = (J * np.array([0.2, 1.0, 0.0])[None, :]).sum(axis=1)
    np.testing.assert_allclose(soft.probabilities[0], want / want.sum(), rtol=1e-12)


def test_unknown_node_and_value():
    e = InferenceEngine(chain_net())
    with pytest.raises(ValueError, match="unknown node 'C'"):
        e.query(["C"])
    with pytest.raises(ValueError, match="unknown value 'b7' of node 'B'"):
        e.query(["A"], {"B": "b7"})


@st.composite
def random_nets(draw):
    n_aff = draw(st.integers(1, 4))
    n_words = draw(st.integers(0, 3))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    cards = [draw(st.integers(2, 3)) for _ in range(n_aff)]
    variables = [Variable(f"X{i}", "affordance", tuple(f"v{j}" for j in range(c))) for i, c in enumerate(cards)]
    variables += [Variable.word(f"w{i}") for i in range(n_words)]
    schema = Schema(tuple(variables))
    fam, cpts = [], {}
    for i, v in enumerate(variables):
        pool = [u.name for u in variables[:i] if u.kind == "affordance"]
        ps = tuple(p for p in pool if rng.random() < 0.5)
        fam.append((v.name, ps))
        shape = tuple(schema[p].cardinality for p in ps) + (v.cardinality,)
        t = rng.dirichlet(np.ones(v.cardinality), size=shape[:-1]).reshape(shape)
        if v.kind == "word" and ps and rng.random() < 0.5:
            t.reshape(-1, 2)[0] = 0.0  # an unseen parent configuration
        cpts[v.name] = t
    return BayesNet(schema, Structure(tuple(fam)), cpts), rng


@settings(max_examples=60, deadline=None)
@given(random_nets())
def test_matches_brute_force_and_batch_equals_single(case):
    net, rng = case
    names = net.schema.names
    e = InferenceEngine(net)
    J = joint(net)
    k = int(rng.integers(1, min(2, len(names)) + 1))
    targets = tuple(rng.choice(names, size=k, replace=False).tolist())
    B = 6
    evidence = {}
    for n in names:
        if n not in targets and rng.random() < 0.5:
            evidence[n] = rng.integers(-1, net.schema[n].cardinality, size=B)
    post = e.query_batch(targets, evidence, n_queries=B)
    tax = [names.index(t) for t in targets]
    for b in range(B):
        M = J.copy()
        for i, n in enumerate(names):
            if n in evidence and evidence[n][b] >= 0:
                mask = np.zeros(net.schema[n].cardinality)
                mask[int(evidence[n][b])] = 1.0
                M = M * mask.reshape([-1 if j == i else 1 for j in range(len(names))])
        other = tuple(i for i in range(len(names)) if i not in tax)
        marg = M.sum(axis=other).transpose([sorted(tax).index(i) for i in tax])
        z = marg.sum()
        assert post.evidence_probability[b] == pytest.approx(z, abs=1e-12)
        if z > 0:
            np.testing.assert_allclose(post.probabilities[b], marg / z, atol=1e-12)
            assert post.probabilities[b].sum() == pytest.approx(1.0)
        else:
            assert not post.probabilities[b].any()
        single = e.query(targets, {n: int(v[b]) for n, v in evidence.items() if v[b] >= 0})
        np.testing.assert_allclose(single.probabilities[0], post.probabilities[b], atol=1e-14)


def test_the_cache_of_compiled_contractions_is_bounded(monkeypatch):
    """A long-running service sees many evidence patterns: the engines keep at most
    ``_MAX_CACHED_CONTRACTIONS`` compiled expressions, and evicting one changes no answer."""
    import numpy as np

    from langboot.bn import WordAffordanceModel, inference
    from tests.helpers import tiny_dataset

    model = WordAffordanceModel().fit(tiny_dataset())
    words = list(model.schema_.word_names)
    first = model.posterior(["Action"], words={words[0]: 1}).probabilities.copy()
    monkeypatch.setattr(inference, "_MAX_CACHED_CONTRACTIONS", 2)
    for k in range(len(words)):
        model.posterior(["Action"], words={w: 1 for w in words[: k + 1]})
    assert len(inference._EXPRS) <= 2
    assert np.allclose(model.posterior(["Action"], words={words[0]: 1}).probabilities, first)


@settings(max_examples=60, deadline=None)
@given(random_nets(), st.integers(1, 16))
def test_answers_from_the_core_joint_equal_the_contraction(case, B):
    """Hard evidence on leaves, few queries: the engine answers from the joint of the
    non-leaf nodes; the answers (zero rows, impossible evidence included) are the ones
    of the general contraction, which a second engine is forced to take."""
    from langboot.bn import inference

    net, rng = case
    names = net.schema.names
    direct = InferenceEngine(net, core_joint=True)
    leaves = sorted(direct._leaves)
    core = [n for n in names if n not in direct._leaves]
    targets = tuple(rng.choice(core, size=int(rng.integers(0, len(core) + 1)), replace=False).tolist())
    evidence = {n: rng.integers(-1, net.schema[n].cardinality, size=B) for n in leaves if rng.random() < 0.7}
    got = direct.query_batch(targets, evidence, n_queries=B)
    assert direct._core, "the core joint was not used"
    general = InferenceEngine(net, core_joint=True)  # too large a core: the contraction
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(inference, "_MAX_CORE_JOINT", 0)
        want = general.query_batch(targets, evidence, n_queries=B)
    assert general._core == ()
    np.testing.assert_allclose(got.evidence_probability, want.evidence_probability, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(got.probabilities, want.probabilities, rtol=1e-10, atol=1e-14)
    assert got.labels == want.labels and got.probabilities.shape == want.probabilities.shape


def test_the_core_joint_is_off_by_default():
    """The library's numbers stay bit-identical: only an engine asked for it uses the core joint."""
    e = InferenceEngine(chain_net())
    e.query(["A"], {"w": 1})
    assert e._core is None and not e.core_joint


def test_the_core_joint_keeps_zero_rows_and_falls_back_when_it_does_not_apply():
    e = InferenceEngine(chain_net(), core_joint=True)
    # w's row for B = b2 is all zero: B = b2 is ruled out even with w unobserved.
    np.testing.assert_allclose(e.query(["B"]).probabilities[0], np.array([0.3 * 0.5 + 0.7 * 0.1,
                                                                           0.3 * 0.25 + 0.7 * 0.6, 0]) / 0.715)
    assert e._core[0] == ("A", "B")
    # A leaf queried, evidence on a non-leaf, value names, soft evidence, a big batch:
    # the general path, with the same answers as the brute-force joint.
    J = joint(chain_net())
    np.testing.assert_allclose(e.query(["w"]).probabilities[0], J.sum(axis=(0, 1)) / J.sum())
    np.testing.assert_allclose(e.query(["A"], {"B": 0}).probabilities[0], J[:, 0].sum(axis=1) / J[:, 0].sum())
    np.testing.assert_allclose(e.query(["A"], {"w": "w"}).probabilities[0], np.array([0.075, 0.266]) / 0.341)
    big = e.query_batch(["A"], {"w": np.ones(40, dtype=int)})
    np.testing.assert_allclose(big.probabilities, np.tile([0.075, 0.266], (40, 1)) / 0.341, rtol=1e-12)
    with pytest.raises(ValueError, match="unknown value"):
        e.query_batch(["A"], {"w": np.array([2])})
