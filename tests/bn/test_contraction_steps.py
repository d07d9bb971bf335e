"""The engine's contractions run as the numpy calls ``opt_einsum`` makes: the same answers, to the bit.

:func:`langboot.bn.inference.compile_contraction` works each step of an ``opt_einsum``
expression out once; :func:`~langboot.bn.inference.run_contraction` makes its calls.
On random networks, targets and batches of evidence (hypothesis, seeded generators),
every contraction the engine runs is compared with the expression itself, with ``==``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from langboot.bn import InferenceEngine, inference
from tests.bn.test_inference import random_nets


@settings(max_examples=60, deadline=None)
@given(random_nets(), st.integers(1, 40), st.booleans())
def test_the_compiled_steps_give_the_expressions_answers_to_the_bit(case, B, soft):
    net, rng = case
    names = net.schema.names
    engine = InferenceEngine(net)
    targets = tuple(rng.choice(names, size=int(rng.integers(0, min(3, len(names)) + 1)), replace=False).tolist())
    evidence = {n: rng.integers(-1, net.schema[n].cardinality, size=B) for n in names
                if n not in targets and rng.random() < 0.5}
    soft_evidence = {n: rng.random((B, net.schema[n].cardinality)) for n in names
                     if soft and n not in targets and rng.random() < 0.3}
    compared = []
    original = InferenceEngine._contract

    def both(self, operands, subscripts, out):
        got = original(self, operands, subscripts, out)
        key = (tuple(subscripts), out, tuple(np.shape(o) for o in operands))
        expr, _, steps = inference._EXPRS[key]
        want = np.asarray(expr(*operands))
        assert steps is not None
        assert got.shape == want.shape and got.dtype == want.dtype
        assert np.array_equal(got, want, equal_nan=True) and (np.signbit(got) == np.signbit(want)).all()
        compared.append(len(steps))
        return got

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(InferenceEngine, "_contract", both)
        engine.query_batch(targets, evidence, soft_evidence, n_queries=B)
    assert compared


def test_the_paper_networks_contractions_use_tensordot_and_einsum_steps(labeled_model, monkeypatch):
    """The authors' network: a query of a few words goes through both kinds of step, to the bit."""
    engine = InferenceEngine(labeled_model.network_)
    seen = []
    original = InferenceEngine._contract

    def spy(self, operands, subscripts, out):
        got = original(self, operands, subscripts, out)
        expr, _, steps = inference._EXPRS[(tuple(subscripts), out, tuple(np.shape(o) for o in operands))]
        assert np.array_equal(got, np.asarray(expr(*operands)))
        seen.extend(step[1] is None for step in steps)
        return got

    monkeypatch.setattr(InferenceEngine, "_contract", spy)
    words = list(labeled_model.vocabulary[:3])
    engine.query_batch(("Action", "Shape"), {w: np.array([1, -1, 1]) for w in words}, n_queries=3)
    assert set(seen) == {True, False}
