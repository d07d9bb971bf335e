"""`langboot instruct` and `langboot act` say which words they used, mapped and ignored (docs/language.md)."""

from __future__ import annotations

import importlib.util

import pytest
from typer.testing import CliRunner

from langboot.cli import app
from tests.helpers import cli_json

runner = CliRunner()
TABLE = ("--object", "yellow small circle", "--object", "green2 small box", "--object", "blue big box")


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    from langboot.bn import WordAffordanceModel
    from langboot.language.describer import describe_experiments
    from langboot.world import simulate

    sim = simulate(254, seed=0)
    path = tmp_path_factory.mktemp("words") / "model.json"
    WordAffordanceModel().fit(describe_experiments(sim.records, 5, seed=0).dataset()).save(path)
    return path


def run(*args):
    r = runner.invoke(app, [str(a) for a in args])
    assert r.exit_code == 0, r.output
    return r.stdout


def test_instruct_text_lists_mapped_and_ignored_words(model_file):
    out = run("instruct", "--model", model_file, *TABLE, "tap the red ball")
    assert "understood as: tap -> taps | tapped | tapping" in out
    assert "ignored, unknown: red (did you mean" in out
    assert "tap" in out and "yellow small circle" in out and "refused" not in out


def test_instruct_refuses_without_content_words(model_file):
    out = run("instruct", "--model", model_file, *TABLE, "flibber the wug")
    assert "refused:" in out and "ignored, unknown: flibber; wug" in out
    assert "p(action, object" not in out  # nothing was ranked
    out = run("instruct", "--model", model_file, *TABLE, "the robot has just")
    assert "refused:" in out and "'the', 'robot', 'has', 'just'" in out


def test_instruct_json_has_the_word_fields(model_file):
    d = cli_json("instruct", "--model", model_file, *TABLE, "--json", "pick up the bäll please")
    assert d["mapped"] == {"pick up": ["picks", "picked", "picking"]}
    assert d["ignored"] == ["bäll", "please"] and "ball" in d["suggestions"]["bäll"]
    assert "please" not in d["suggestions"]
    assert d["refusal"] is None and d["choices"][0]["action"] == "grasp"
    d = cli_json("instruct", "--model", model_file, *TABLE, "--json", "flibber the wug")
    assert d["refusal"] and d["choices"] == [] and d["impossible"] and d["ignored"] == ["flibber", "wug"]


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="needs the physics extra")
def test_act_does_not_execute_a_refused_instruction(model_file):
    out = run("act", "--model", model_file, "--no-camera", "--object", "small yellow ball", "flibber the wug")
    assert "refused" in out and "the robot does nothing" in out and "ignored, unknown: flibber; wug" in out
    d = cli_json("act", "--model", model_file, "--no-camera", "--object", "small yellow ball", "--json",
                 "make it roll")
    assert d["mapped"] == {"roll": ["rolls", "rolling"]} and d["ignored"] == ["make", "it"]
    assert not d["refused"] and d["action"] == "tap" and d["requested"] == ["rolls"]
