"""Served models (named, read-only, loaded at start-up), limits and the scene renderer."""

from __future__ import annotations

import numpy as np
import pytest

from langboot._json import to_jsonable
from langboot.errors import ModelFormatError
from langboot.service import ModelRegistry, ServedModel, ServiceLimits, UnknownModelError
from langboot.service.registry import models_from_data, models_from_files, parse_model_spec
from langboot.service.scene import SvgSceneRenderer
from langboot.tasks import TableObject, follow_instruction


def test_parse_model_spec(tmp_path):
    assert parse_model_spec("labeled=models/lab.json") == ("labeled", tmp_path.__class__("models/lab.json"))
    name, path = parse_model_spec("models/recognized.json")
    assert name == "recognized" and path.name == "recognized.json"
    with pytest.raises(ValueError, match="NAME=PATH"):
        parse_model_spec("=models/x.json")
    with pytest.raises(ValueError, match="NAME=PATH"):
        parse_model_spec("x=")


def test_models_from_files_round_trip(registry, tmp_path):
    demo = registry["demo"].model
    demo.save(tmp_path / "a.json")
    (served,) = models_from_files([f"mine={tmp_path / 'a.json'}"])
    assert served.name == "mine" and "600 examples, with affordances" in served.description
    table = ["yellow small circle", "blue big box"]
    want = follow_instruction(demo, table, "the robot picks the ball")
    got = follow_instruction(served.model, table, "the robot picks the ball")
    assert [c.probability for c in got.choices] == [c.probability for c in want.choices]
    with pytest.raises(ModelFormatError, match="model file not found"):
        models_from_files([f"x={tmp_path / 'missing.json'}"])


def test_registry_names(registry):
    model = registry["demo"].model
    with pytest.raises(ValueError, match="two models are named 'a'"):
        ModelRegistry([ServedModel("a", model, ""), ServedModel("a", model, "")])
    with pytest.raises(ValueError, match="at least one model"):
        ModelRegistry([])
    for bad in ("../etc/passwd", "", "a b", "x" * 41):
        with pytest.raises(ValueError, match="must be 1-40 letters"):
            ServedModel(bad, model, "")
    with pytest.raises(UnknownModelError, match="did you mean 'demo'"):
        registry["dem"]
    assert registry.default.name == "demo" and list(registry) == ["demo", "demo-no-affordances"]


def test_served_model_cache_computes_once(registry):
    calls = []
    served = ServedModel("cache-test", registry["demo"].model, "")
    assert served.cached("k", lambda: calls.append(1) or "v") == "v"
    assert served.cached("k", lambda: calls.append(1) or "w") == "v"
    assert calls == [1]


@pytest.mark.shared
def test_models_from_data_learns_the_four_conditions(shared_data, corpus):
    served = models_from_data(shared_data)
    assert [m.name for m in served] == ["labeled", "labeled-no-affordances", "recognized",
                                        "recognized-no-affordances"]
    assert [m.model.with_affordances for m in served] == [True, False, True, False]
    assert served[0].model.n_examples_ == len(corpus.labeled)
    assert served[2].model.n_examples_ == len(corpus.recognized)


def test_limits_are_validated():
    assert to_jsonable(ServiceLimits())["max_objects"] == 20
    with pytest.raises(ValueError, match="max_objects of ServiceLimits must be a positive number"):
        ServiceLimits(max_objects=0)
    with pytest.raises(ValueError, match="max_json_bytes of ServiceLimits must not exceed"):
        ServiceLimits(max_body_bytes=10, max_json_bytes=20)


def test_svg_renderer_draws_values_it_has_no_style_for():
    values = {"Color": ("red", "mauve"), "Shape": ("box", "cone"), "Size": ("tiny", "huge")}
    objs = [TableObject((("Color", "mauve"), ("Shape", "cone"), ("Size", "huge"))),
            TableObject((("Color", "red"), ("Shape", "box"), ("Size", "tiny")))]
    img = SvgSceneRenderer().render(objs, values, highlight=0, action="push")
    svg = img.data.decode()
    assert svg.count("<g") == 2 and "hsl(" in svg and "#d0412f" in svg and "push" in svg
    assert img.alt == ("A table with 2 objects: 1: mauve huge cone; 2: red tiny box. "
                       "The robot will push object 1 (mauve huge cone).")
    assert SvgSceneRenderer().render([], values).alt == "An empty table."


def test_served_models_answer_from_the_core_joint(registry):
    """The service answers typed instructions from the affordance joint; the answers are
    the contraction's (the library default) up to the last bits."""
    from langboot.bn import InferenceEngine

    served = registry["demo"]
    assert served.model.engine.core_joint
    table = ["yellow small circle", "green2 small box", "blue big box"]
    fast = follow_instruction(served.model, table, "the robot taps the big box and it slides")
    assert served.model.engine._core  # built by that query
    default = InferenceEngine(served.model.network_)
    words = [w for w in ("the", "robot", "taps", "big", "box", "and", "it", "slides") if w in served.model.vocabulary]
    want = default.query(("Action", "Color", "Shape", "Size"), {w: 1 for w in words})
    got = served.model.engine.query(("Action", "Color", "Shape", "Size"), {w: 1 for w in words})
    assert default._core is None
    np.testing.assert_allclose(got.probabilities, want.probabilities, rtol=1e-12, atol=1e-15)
    assert fast.evidence_probability == pytest.approx(float(want.evidence_probability[0]), rel=1e-12)
