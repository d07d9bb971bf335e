"""Every number the project printed before the application layer still comes out, to the bit.

The reference values in tests/golden/before_refactor.json were recorded by running the
code of the commit before "LAYOUT LANDED" (Table VI with BIC and BDeu, Tables IV/V,
staged learning for seed 0, the demo with and without perception). The computations
did not change, only where they live, so the comparison is exact (==), not approximate.
"""

from __future__ import annotations

import dataclasses

import pytest

from langboot._json import to_jsonable
from langboot.experiments.demo import summary
from langboot.experiments.examples import example_tables
from tests.helpers import golden

GOLDEN = golden()


def test_tables_iv_and_v_are_unchanged(models):
    assert to_jsonable(example_tables(models)) == GOLDEN["tables"]


def test_staged_learning_seed_0_is_unchanged(corpus):
    from langboot.evaluation.staged import staged_learning

    st = staged_learning({"labeled": corpus.labeled, "recognized": corpus.recognized}, corpus.instructions,
                         repetitions=3, topologies=("with_affordances", "without_affordances"), seed=0, n_jobs=1)
    assert [dataclasses.asdict(r) for r in st.runs] == GOLDEN["staged_seed0_r3"]


@pytest.mark.parametrize("perception", [False, True], ids=["true-symbols", "perception"])
def test_demo_numbers_are_unchanged(demo_results, perception):
    from langboot.world.instructions import is_impossible

    got = to_jsonable(summary(demo_results(perception)))
    got.pop("seconds")
    want = dict(GOLDEN["demo_perception" if perception else "demo"])
    # The demo's instruction-following examples changed in one way only: the calibrated
    # refusal (docs/refusal.md) now refuses requests the world's rules make impossible,
    # which the paper's exact-zero rule carried out. Everything else is bit for bit.
    examples = []
    for w, g in zip(want["examples"], got["examples"], strict=True):
        # The verdict and its reason are new fields: the verdict agrees with the refusal.
        assert (g.pop("verdict") != "possible") == g["impossible"] and (g.pop("reason") is None) is False
        if g["impossible"] and not w["impossible"]:
            assert is_impossible(g["instruction"]), g
            w = g
        examples.append(w)
    want["examples"] = examples
    assert got == want
