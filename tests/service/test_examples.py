"""``POST .../examples``: instructions made of the model's own words, each followed as the page will."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tests.service.test_api import error_of


def _tables(registry, n_tables: int = 12, seed: int = 5):
    """Random tables of 1-5 distinct objects over the model's values (seeded)."""
    values = registry["demo"].feature_values
    kinds = [" ".join((c, s, sh)) for c, sh, s in itertools.product(values["Color"], values["Shape"], values["Size"])]
    rng = np.random.default_rng(seed)
    return [[kinds[k] for k in rng.choice(len(kinds), size=int(rng.integers(1, 6)), replace=False)]
            for _ in range(n_tables)]


@pytest.mark.parametrize("model", ["demo", "demo-no-affordances"])
def test_examples_use_known_words_and_are_followed(client, registry, model):
    vocabulary = set(registry[model].model.vocabulary)
    offered = 0
    for table in _tables(registry):
        r = client.post(f"/api/models/{model}/examples", json={"objects": table})
        assert r.status_code == 200, r.text
        body = r.json()
        assert len(body["examples"]) <= min(4, len(table))
        for e in body["examples"]:
            assert set(e["instruction"].split()) <= vocabulary
            answer = client.post(f"/api/models/{model}/instruct",
                                 json={"objects": table, "instruction": e["instruction"]}).json()
            assert not answer["impossible"] and answer["out_of_vocabulary"] == []
            best = answer["best"]
            assert (best["action"], best["object_index"], best["p"]) == (e["action"], e["object_index"], e["p"])
            assert table[e["object_index"]] == e["object"]
            offered += 1
    assert offered >= 12  # most tables get examples


def test_value_names_point_to_their_values(client, registry):
    """Every name is a vocabulary word whose parents include its node, and says more for its value than for others."""
    served = registry["demo"]
    names = client.post("/api/models/demo/examples", json={"objects": ["yellow small circle"]}).json()["names"]
    model, st = served.model, served.model.structure_
    assert set(names) == {"Action", "Size", "Color", "Shape"}
    assert names["Color"]["yellow"] == "yellow" and names["Color"]["blue"] == "blue"
    assert set(names["Action"]) == set(served.actions)
    for node, named in names.items():
        for value, word in named.items():
            assert word in model.vocabulary and node in st.parents_of(word)
            p = model.posterior((node,), words=[word]).probabilities[0]
            prior = model.engine.query((node,)).probabilities[0]
            k = list(model.schema_[node].values).index(value)
            assert p[k] > prior[k], (node, value, word)
    assert "the" not in {w for named in names.values() for w in named.values()}


def test_examples_errors(client):
    error_of(client.post("/api/models/demo/examples", json={"objects": []}), 422, "no_objects")
    error_of(client.post("/api/models/demo/examples", json={"objects": ["purple small circle"]}), 422, "unknown_value")
    error_of(client.post("/api/models/nope/examples", json={"objects": ["yellow small circle"]}), 404, "unknown_model")
    error_of(client.post("/api/models/demo/examples", content=b"{}", headers={"content-type": "text/plain"}), 415,
             "unsupported_media_type")
