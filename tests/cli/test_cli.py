"""The command line, run for real through typer's runner."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from langboot.cli import app
from langboot.data import Corpus, write_corpus
from tests.helpers import cli_json, tiny_dataset

runner = CliRunner()


def run(*args: str):
    return runner.invoke(app, [str(a) for a in args])


def test_reproduce_json_is_one_document(shared_data, conditions):
    d = cli_json("reproduce", "--data", shared_data)
    assert [(c["descriptions"], c["topology"]) for c in d["scores"]] == [
        (n, t) for n in ("labeled", "recognized") for t in ("with_affordances", "without_affordances")]
    for got, want in zip(d["scores"], conditions.scores, strict=True):
        assert (got["soft"], got["hard"]) == (want.soft, want.hard)
    assert d["structure_score"] == "bic" and d["word_prior"] == "ml" and d["n_instructions"] == 53
    assert d["sources"]["labeled"].endswith("sent-1-5_lab_aff_bag.txt")
    assert d["sources"]["recognized"].endswith("sent-all_mllr3_aff_bag.txt")


def test_reproduce_table_text(shared_data):
    r = run("reproduce", "--data", shared_data)
    assert r.exit_code == 0, r.output
    assert "with affordances" in r.stdout and "without affordances" in r.stdout
    ours = r.stdout.split("beside the paper")[0]  # the comparison with the paper follows the table
    lines = [ln for ln in ours.splitlines() if "affordances" in ln]
    assert len(lines) == 2 and all(len([c for c in ln.split() if c[0].isdigit()]) == 4 for ln in lines)


@pytest.fixture(scope="module")
def model_file(shared_data, tmp_path_factory):
    out = tmp_path_factory.mktemp("m") / "model.json"
    r = run("learn", "--data", shared_data, "-o", out, "--bif", out.with_suffix(".bif"))
    assert r.exit_code == 0, r.output
    return out


def test_learn_bif_export_is_the_same_model(model_file):
    from langboot.bn import WordAffordanceModel

    saved = WordAffordanceModel.load(model_file).to_dict()
    back = WordAffordanceModel.from_bif(model_file.with_suffix(".bif"))
    # learn calibrates the refusal threshold; BIF holds the network only, not that calibration.
    assert saved.pop("refusal")["threshold"] < 0 and back.refusal_ is None
    assert back.to_dict() == saved  # settings, training size and CPTs (zero rows too)
    assert back.bif_evidence() and "seen_" in model_file.with_suffix(".bif").read_text()


def test_learn_structure_instruct_rescore(model_file):
    d = cli_json("structure", "--model", model_file)
    assert d["words"]["yellow"] == ["Color"]
    assert sorted(w for g in d["groups"] for w in g["words"]) == sorted(d["words"])
    r = run(
        "instruct",
        "--model",
        model_file,
        "--object",
        "green2 small box",
        "--object",
        "yellow medium circle",
        "rises yellow",
    )
    assert r.exit_code == 0, r.output
    assert "grasp" in r.stdout and "yellow medium circle" in r.stdout
    d = cli_json("instruct", "--model", model_file, "-O", "green2 small box", "rolls the small cube")
    assert d["impossible"] and d["inconsistent"]
    d = cli_json("rescore", "--model", model_file, "-O", "green2 small box", "-O", "blue big box",
                 "-H", "tapping small sliding:0.1", "-H", "tapped ball rolls:0.01")
    assert [h["words"] for h in d["hypotheses"]] == ["tapping small sliding", "tapped ball rolls"]
    assert d["best"] == "tapping small sliding"


def test_errors_are_one_clear_line(model_file, tmp_path):
    r = run("instruct", "--model", model_file, "-O", "green2 small cube", "grasps")
    assert r.exit_code == 2 and "unknown object feature 'cube'" in r.output
    r = run("instruct", "--model", model_file, "-O", "green2 small box", "")
    assert r.exit_code == 2 and "instruction is empty" in r.output
    r = run("instruct", "--model", tmp_path / "none.json", "-O", "green2 small box", "grasps")
    assert r.exit_code == 2 and "model file not found" in r.output
    r = run("reproduce", "--data", tmp_path / "nowhere")
    assert r.exit_code == 2 and "data folder not found" in r.output
    bad = tmp_path / "bad"
    ds = tiny_dataset()
    write_corpus(Corpus(bad, ds.schema, {"x_lab": ds}), bad)
    with open(bad / "data" / "x_lab_aff_bag.txt", "a") as fh:
        fh.write("grasp\tslow\n")
    r = run("learn", "--data", bad, "-o", tmp_path / "m.json")
    assert r.exit_code == 2 and "line 402" in r.output and "truncated row" in r.output
    assert not (tmp_path / "m.json").exists()


def test_learn_on_own_data_in_authors_layout(tmp_path):
    ds = tiny_dataset(n=300)
    write_corpus(Corpus(tmp_path, ds.schema, {"robot_lab": ds}), tmp_path / "c")
    r = run("learn", "--data", tmp_path / "c", "-o", tmp_path / "m.json", "--word-prior", "dirichlet:0.5")
    assert r.exit_code == 0, r.output
    d = json.loads((tmp_path / "m.json").read_text())
    assert d["settings"]["word_prior"] == {"kind": "dirichlet", "strength": 0.5}
