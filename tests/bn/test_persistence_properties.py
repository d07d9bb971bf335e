"""Model files round-trip exactly, for any small dataset (property-based)."""

from __future__ import annotations

import json

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from langboot.bn import Prior, WordAffordanceModel
from langboot.bn.bif import to_bif
from langboot.data import Dataset
from tests.helpers import tiny_schema


@st.composite
def datasets(draw):
    n = draw(st.integers(5, 60))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    data = rng.integers(0, 2, size=(n, len(tiny_schema())))
    return Dataset(tiny_schema(), data)


@settings(max_examples=40, deadline=None)
@given(datasets(), st.sampled_from(["bic", "bdeu", "k2"]), st.booleans(), st.sampled_from(["ml", "dirichlet:0.5"]))
def test_json_round_trip(ds, score, with_aff, word_prior):
    m = WordAffordanceModel(
        structure_score=score, with_affordances=with_aff, word_prior=Prior.parse(word_prior), non_stochastic=("Action",)
    ).fit(ds)
    back = WordAffordanceModel.from_dict(json.loads(json.dumps(m.to_dict())))
    assert back.structure_ == m.structure_
    assert back.settings_ == m.settings_  # the settings fit used (validated values)
    for n in m.structure_.nodes:
        np.testing.assert_array_equal(back.network_.cpts[n], m.network_.cpts[n])
    for words in ("grasps", "rolls the", ""):
        a = m.posterior(["Action", "ObjVel"], words=words)
        b = back.posterior(["Action", "ObjVel"], words=words)
        np.testing.assert_array_equal(a.probabilities, b.probabilities)
        np.testing.assert_array_equal(a.evidence_probability, b.evidence_probability)


def test_bif_text_lists_every_node_and_zero_rows():
    rng = np.random.default_rng(0)
    data = rng.integers(0, 2, size=(40, 5))
    data[:, 1] = 0  # ObjVel never fast: rows for ObjVel=fast are unseen
    data[:, 3] = data[:, 0]
    m = WordAffordanceModel(non_stochastic=("Action",)).fit_parameters(
        Dataset(tiny_schema(), data),
        WordAffordanceModel(non_stochastic=("Action",)).fit(Dataset(tiny_schema(), data)).structure_,
    )
    text = to_bif(m.network_)
    for v in tiny_schema():
        assert f"variable {v.name} {{" in text
    assert "absent" in text and " - " not in text
    assert text.count("probability (") == len(tiny_schema())
