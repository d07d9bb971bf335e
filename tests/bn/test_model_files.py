"""Hostile model files and oversized networks: clear errors, bounded memory."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from langboot import limits
from langboot.bn import Prior, WordAffordanceModel
from langboot.bn.structure import Structure
from langboot.errors import LangbootError, LimitExceededError, ModelFormatError


@pytest.fixture(scope="module")
def model_dict(labeled_model):
    return labeled_model.to_dict()


def load_text(tmp_path, text):
    p = tmp_path / "m.json"
    p.write_text(text, encoding="utf-8")
    return WordAffordanceModel.load(p)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d.update(structure=list(d["structure"].items())), "'structure' must be an object; got a list"),
        (lambda d: d.update(cpts=list(d["cpts"].values())), "'cpts' must be an object; got a list"),
        (lambda d: d["settings"].update(max_fan_in="1e999"),
         r"settings.max_fan_in: the parameter max_fan_in of WordAffordanceModel must be an int in the range "
         r"\[0, inf\); got '1e999' instead"),
        (lambda d: d["settings"].update(structure_score="aic"),
         "settings.structure_score: the parameter structure_score of WordAffordanceModel must be one of 'bic', "
         "'bdeu', 'k2'; got 'aic' instead"),
        (lambda d: d["settings"].pop("structure_score"), "settings.structure_score is missing"),
        (lambda d: d["settings"].update(with_affordances=1),
         "settings.with_affordances: the parameter with_affordances of WordAffordanceModel must be a bool; got 1"),
        (lambda d: d["settings"].update(non_stochastic="Action"),
         "settings.non_stochastic: the parameter non_stochastic of WordAffordanceModel must be a sequence"),
        (lambda d: d["settings"].update(ess=-1), r"settings.ess: .* real number in the range \(0, inf\); got -1"),
        (lambda d: d["settings"].update(word_prior="ml"), r"settings.word_prior: .*got 'ml' instead \(a prior must "
                                                           "be an object"),
        (lambda d: d["training"].update(n_examples=-3), "training.n_examples must be a non-negative integer"),
        (lambda d: d["schema"][0].update(name=""), "must be a non-empty string"),
        (lambda d: d["schema"][0].update(values=[1, 2]), "values must be non-empty strings"),
        (lambda d: d["structure"].update(Action=["rises"]), "not a node|cycle|shape"),
        (lambda d: d["cpts"].pop("rises"), "no CPT for node"),
        (lambda d: d["cpts"].update(Action=[float("nan")] * 3), "NaN or infinite"),
        (lambda d: d["settings"]["word_prior"].update(strength=float("inf"), kind="dirichlet"),
         "settings.word_prior: the parameter word_prior of WordAffordanceModel must be .*finite number > 0"),
    ],
)
def test_invalid_model_files_name_the_problem(tmp_path, model_dict, edit, match):
    d = copy.deepcopy(model_dict)
    edit(d)
    with pytest.raises(ModelFormatError, match="m.json: .*(" + match + ")"):
        load_text(tmp_path, json.dumps(d))


def test_infinite_numbers_huge_integers_and_deep_nesting(tmp_path, model_dict):
    text = json.dumps(model_dict)
    with pytest.raises(ModelFormatError, match="settings.max_fan_in: the parameter max_fan_in of WordAffordanceModel "
                                               r"must be an int in the range \[0, inf\); got inf instead"):
        load_text(tmp_path, text.replace('"max_fan_in": 10', '"max_fan_in": 1e999'))
    with pytest.raises(ModelFormatError, match="training.n_examples must be a non-negative integer; got inf"):
        load_text(tmp_path, text.replace('"n_examples": 1270', '"n_examples": 1e999'))
    with pytest.raises(ModelFormatError, match="Exceeds the limit \\(4300 digits\\)"):
        load_text(tmp_path, text.replace('"n_examples": 1270', '"n_examples": ' + "9" * 5000))
    with pytest.raises(LimitExceededError, match="JSON nesting depth: .* max_json_depth = 64"):
        load_text(tmp_path, "[" * 100_000 + "]" * 100_000)
    with pytest.raises(LimitExceededError, match="JSON nesting depth: 70 exceeds the limit max_json_depth"):
        load_text(tmp_path, "[" * 70 + "]" * 70)
    assert load_text(tmp_path, "\ufeff" + text).n_examples_ == 1270  # a BOM is fine


def test_a_folder_or_fifo_is_not_a_model(tmp_path):
    import os

    with pytest.raises(ModelFormatError, match="expected a model file, found a directory"):
        WordAffordanceModel.load(tmp_path)
    os.mkfifo(tmp_path / "fifo.json")
    with pytest.raises(ModelFormatError, match="found a FIFO"):
        WordAffordanceModel.load(tmp_path / "fifo.json")


def test_a_long_parent_chain_listed_child_first():
    names = [f"n{i}" for i in range(5000)]
    s = Structure(tuple((names[i], (names[i + 1],) if i + 1 < len(names) else ()) for i in range(len(names))))
    order = s.topological_order()
    assert order[0] == "n4999" and order[-1] == "n0"
    with pytest.raises(ValueError, match="directed cycle: n0 -> n1 -> n0"):
        Structure((("n0", ("n1",)), ("n1", ("n0",))))


def test_a_chain_model_is_refused_by_a_limit_not_a_traceback(tmp_path, model_dict):
    # 1,000 binary affordance nodes, each the parent of the one before: 2^1000 joint configurations.
    n = 1000
    d = copy.deepcopy(model_dict)
    d["schema"] = [{"name": f"a{i}", "kind": "affordance", "values": ["x", "y"]} for i in range(n)]
    d["structure"] = {f"a{i}": ([f"a{i + 1}"] if i + 1 < n else []) for i in range(n)}
    d["cpts"] = {f"a{i}": ([[0.5, 0.5]] * 2 if i + 1 < n else [0.5, 0.5]) for i in range(n)}
    with pytest.raises(LimitExceededError, match="m.json: joint size of the affordance nodes"):
        load_text(tmp_path, json.dumps(d))


def test_prior_strength_must_be_finite():
    for text in ("dirichlet:inf", "bdeu:1e999", "dirichlet:nan", "dirichlet:-1"):
        with pytest.raises(ValueError, match="strength of Prior must be a finite number > 0"):
            Prior.parse(text)


def test_inference_and_counting_stop_at_the_table_limit(corpus, labeled_model):
    with limits.override(max_table_size=1000), pytest.raises(LimitExceededError, match="max_table_size = 1000"):
        WordAffordanceModel().fit(corpus.labeled)
    # A fresh engine (no cached contraction) against a tiny limit.
    from langboot.bn.inference import InferenceEngine

    engine = InferenceEngine(labeled_model.network_)
    with limits.override(max_table_size=50), pytest.raises(LimitExceededError, match="exact inference"):
        engine.query_batch(["Action", "Color", "Shape", "Size"], {"rises": np.ones(4, dtype=int)})
    p = engine.query_batch(["Action"], {"rises": np.ones(4, dtype=int)})
    assert np.allclose(p.probabilities.sum(axis=1), 1)


def test_limits_come_from_the_environment(monkeypatch):
    # The process reads its environment once (tests/test_limits.py); a command line reads
    # it as it starts, through from_environment.
    monkeypatch.setenv("LANGBOOT_MAX_CARDINALITY", "7")
    with limits.override(limits.from_environment()):
        assert limits.get("max_cardinality") == 7
        with pytest.raises(LimitExceededError, match="LANGBOOT_MAX_CARDINALITY=N"):
            limits.check_schema({"A": 8}, ["A"])
    monkeypatch.setenv("LANGBOOT_MAX_CARDINALITY", "lots")
    with pytest.raises(ValueError, match="LANGBOOT_MAX_CARDINALITY must be a number"):
        limits.from_environment()
    with pytest.raises(ValueError, match="unknown limit"):
        limits.get("max_everything")
    assert issubclass(LimitExceededError, LangbootError)


def as_version_1(d: dict) -> dict:
    """A model file as langboot wrote it before format version 2: the structure score under ``score``."""
    old = copy.deepcopy(d)
    old["format_version"] = 1
    old["settings"] = {("score" if k == "structure_score" else k): v for k, v in old["settings"].items()}
    return old


def test_version_1_files_still_load_and_are_saved_as_version_2(tmp_path, labeled_model, model_dict):
    from langboot.bn.persistence import FORMAT_VERSION, READABLE_VERSIONS

    assert (FORMAT_VERSION, READABLE_VERSIONS) == (2, (1, 2))
    old = as_version_1(model_dict)
    old["settings"]["score"] = "bdeu"  # the setting is read from the old key, not defaulted
    back = load_text(tmp_path, json.dumps(old))
    assert back.settings_ == {**labeled_model.settings_, "structure_score": "bdeu"}
    assert back.structure_score == "bdeu" and back.structure_ == labeled_model.structure_
    a = labeled_model.posterior(["Action", "Size"], words="the robot taps the big box")
    b = back.posterior(["Action", "Size"], words="the robot taps the big box")
    np.testing.assert_array_equal(a.probabilities, b.probabilities)
    back.save(tmp_path / "again.json")
    again = json.loads((tmp_path / "again.json").read_text())
    assert again["format_version"] == 2 and again["settings"]["structure_score"] == "bdeu"
    assert "score" not in again["settings"]


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        # each version has its own key: the new key in a version-1 file, the old one in a version-2 file
        (lambda d: {**as_version_1(d), "settings": d["settings"]}, "settings.score is missing"),
        (lambda d: {**d, "settings": as_version_1(d)["settings"]}, "settings.structure_score is missing"),
        (lambda d: {**as_version_1(d), "settings": {**as_version_1(d)["settings"], "score": "mdl"}},
         "settings.score: the parameter structure_score of WordAffordanceModel must be one of 'bic', 'bdeu', 'k2'; "
         "got 'mdl' instead"),
        (lambda d: {**d, "format_version": True},
         r"unsupported model format_version True \(this langboot reads 1, 2\)"),
        (lambda d: {**d, "format_version": 2.0}, "unsupported model format_version 2.0"),
    ],
)
def test_each_format_version_is_read_by_its_own_rules(tmp_path, model_dict, edit, match):
    with pytest.raises(ModelFormatError, match="m.json: " + match):
        load_text(tmp_path, json.dumps(edit(model_dict)))
