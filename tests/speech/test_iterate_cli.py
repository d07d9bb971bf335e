"""`langboot speech iterate` end to end on a real (tiny) spoken corpus of the demo world."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from langboot.cli import app
from langboot.data import read_corpus
from tests.helpers import cli_json

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.mark.slow
def test_build_iterate_reproduce(espeak, pocketsphinx, tmp_path):
    world = tmp_path / "world"
    r = run("demo", "-o", world, "--experiments", 6, "--descriptions-per-experiment", 2, "--no-report")
    assert r.exit_code == 0, r.output
    build = tmp_path / "build"
    r = run("speech", "build", "--data", world / "data", "-o", build, "--lattice", "--lattice-wbeam", "1e-20",
            "-j", 1)
    assert r.exit_code == 0, r.output
    settings = json.loads((build / "speech" / "settings.json").read_text())["settings"]
    assert settings["lattice_wbeam"] == 1e-20 and settings["lattice"] is True
    out = tmp_path / "iterated"
    r = run("speech", "iterate", "--build", build, "-o", out, "--rounds", 2, "--folds", 2)
    assert r.exit_code == 0, r.output
    for text in ("transcripts", "learning", "1-best", "transcriptions", "lambda by held-out log-likelihood"):
        assert text in r.stdout
    corpus = read_corpus(out)
    assert corpus.recognized_name == "sent-all_langboot_iterated"
    assert len(corpus.recognized) == 12
    rounds = json.loads((out / "iterate" / "result.json").read_text())["rounds"]
    assert rounds[0]["round"] == 0 and 2 <= len(rounds) <= 3
    d = cli_json("reproduce", "--data", out, "--iterated", out)
    assert {"ours, 1-best", "ours, iterated"} <= {c["descriptions"] for c in d["scores"]}
    # the likelihood-ratio context score is a setting, recorded with the result
    out2 = tmp_path / "iterated-ratio"
    r = run("speech", "iterate", "--build", build, "-o", out2, "--rounds", 1, "--folds", 2, "--lambda", 1,
            "--context-score", "ratio")
    assert r.exit_code == 0, r.output
    assert json.loads((out2 / "iterate" / "result.json").read_text())["settings"]["context_score"] == "ratio"
    r = run("speech", "iterate", "--build", build, "-o", tmp_path / "x", "--context-score", "bayes")
    assert r.exit_code == 2 and "bayes" in r.output


def test_iterate_needs_a_build(tmp_path):
    r = run("speech", "iterate", "--build", tmp_path, "-o", tmp_path / "out")
    assert r.exit_code == 2
    assert "error" in r.output
