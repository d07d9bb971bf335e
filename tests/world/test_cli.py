"""``langboot demo`` and ``langboot world simulate`` through typer's runner."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from langboot.cli import app
from langboot.data import read_corpus

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_demo_small(tmp_path):
    r = run("demo", "--experiments", 60, "--descriptions-per-experiment", 2, "--no-report", "-o", tmp_path / "d")
    assert r.exit_code == 0, r.output
    assert "with affordances" in r.output and "without affordances" in r.output
    assert "Following instructions" in r.output
    corpus = read_corpus(tmp_path / "d" / "data")
    assert corpus.labeled.n_examples == 120


def test_demo_perception(tmp_path):
    r = run("demo", "--experiments", 120, "--perception", "--no-report", "-o", tmp_path / "d")
    assert r.exit_code == 0, r.output
    out = " ".join(r.output.split())
    assert "Perception: X-means clusters" in out and "Rand" in out


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--experiments", "0"], "--experiments"),
        (["--seed", "-1"], "--seed"),
        (["--descriptions-per-experiment", "many"], "--descriptions-per-experiment"),
        (["--bogus"], "No such option"),
    ],
)
def test_demo_malformed_options(args, match, tmp_path):
    r = run("demo", *args, "-o", tmp_path / "d")
    assert r.exit_code == 2
    assert match in r.output
    assert not (tmp_path / "d").exists()


def test_demo_speech_unavailable_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "langboot.speech.corpus", None)  # import fails
    r = run("demo", "--speech", "--experiments", 5, "--no-report", "-o", tmp_path / "d")
    assert r.exit_code == 2
    out = " ".join(r.output.split())
    assert "--speech needs" in out and "pip install 'langboot[speech]'" in out and "apt-get install espeak-ng" in out
    assert len(r.output.strip().splitlines()) == 1


def test_world_simulate(tmp_path):
    out = tmp_path / "w"
    r = run("world", "simulate", "-o", out, "--experiments", 30, "--descriptions-per-experiment", 3, "--descriptors")
    assert r.exit_code == 0, r.output
    corpus = read_corpus(out)
    assert corpus.labeled.n_examples == 90 and len(corpus.experiments.ids) == 30
    assert len((out / "data" / "sentences.txt").read_text().splitlines()) == 90
    assert (out / "perception" / "descriptors.txt").exists()


@pytest.mark.slow
def test_make_demo_from_a_fresh_folder_without_shared(tmp_path):
    """The default demo, as ``make demo`` runs it, from a folder with no ../shared.

    (Its speed is measured, not asserted: the demo prints its own time.)
    """
    assert not (tmp_path.parent / "shared").exists()
    exe = Path(sys.executable).with_name("langboot")
    env = {k: v for k, v in os.environ.items() if k != "LANGBOOT_DATA"}
    p = subprocess.run([str(exe), "demo"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "done in" in p.stdout
    assert (tmp_path / "langboot-demo" / "data" / "config" / "affdata.txt").exists()
