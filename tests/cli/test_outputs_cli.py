"""Output folders filled in place by the CLI (demo, simulate, speech build)."""

from __future__ import annotations

import os

import pytest

from langboot._io import MARKER, atomic_directory, read_marker
from langboot.cli._outputs import folder_in_place, output_file
from langboot.errors import OutputPathError


def test_a_folder_filled_in_place_is_marked_and_can_be_rerun(tmp_path):
    out = tmp_path / "demo"
    with folder_in_place(out, "demo") as folder:
        assert read_marker(folder)["complete"] is False  # an interrupted run can be redone
        (folder / "data").mkdir()
        (folder / "data" / "x.txt").write_text("x")
    assert read_marker(out) == {**read_marker(out), "complete": True, "entries": ["data", "data/x.txt"]}
    with folder_in_place(out, "demo") as folder:
        (folder / "data" / "x.txt").write_text("y")
        with atomic_directory(folder / "report", kind="report") as tmp:  # a nested output, as the demo's report
            (tmp / "index.html").write_text("r")
    with folder_in_place(out, "demo"):
        pass
    (out / "mine.txt").write_text("mine")
    with pytest.raises(OutputPathError, match="mine.txt"), folder_in_place(out, "demo"):
        pass
    with pytest.raises(OutputPathError, match="'demo' output, not a 'corpus'"), folder_in_place(out, "corpus"):
        pass
    assert (out / "mine.txt").read_text() == "mine" and (out / MARKER).exists()


def test_force_moves_a_foreign_file_aside(tmp_path):
    p = tmp_path / "model.json"
    p.write_text("my notes")
    with pytest.raises(OutputPathError, match="--force to move it aside to model.json.orig"):
        output_file(p, "model")
    output_file(p, "model", force=True)
    assert (tmp_path / "model.json.orig").read_text() == "my notes" and not p.exists()
    assert sorted(os.listdir(tmp_path)) == ["model.json.orig"]


# -- the commands ----------------------------------------------------------------------
from typer.testing import CliRunner  # noqa: E402

from langboot.cli import app  # noqa: E402

runner = CliRunner()


def run(*args):
    r = runner.invoke(app, [str(a) for a in args])
    assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
    return r


def test_report_refuses_to_empty_a_folder_or_delete_the_data(tmp_path, shared_data):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    r = run("-q", "report", "--data", shared_data, "-o", mine)
    assert r.exit_code == 2 and "langboot did not write" in r.output
    assert (mine / "notes.txt").read_text() == "keep me"
    r = run("-q", "report", "--data", shared_data, "-o", shared_data)
    assert r.exit_code == 2 and "is the input" in r.output
    f = tmp_path / "file.html"
    f.write_text("mine")
    r = run("-q", "report", "--data", shared_data, "-o", f)
    assert r.exit_code == 2 and "existing file, not a folder" in r.output
    assert sorted(os.listdir(tmp_path)) == ["file.html", "mine"]  # nothing hidden under a dot name


def test_learn_output_paths(tmp_path, shared_data, monkeypatch):
    monkeypatch.chdir(tmp_path)
    bag = tmp_path / "copy_aff_bag.txt"
    bag.write_bytes((shared_data / "data" / "sent-1-5_lab_aff_bag.txt").read_bytes())
    r = run("learn", "--data", shared_data, "-o", shared_data / "data" / "sent-1-5_lab_aff_bag.txt")
    assert r.exit_code == 2 and "lies inside the input" in r.output
    (tmp_path / "sub").mkdir()
    for bad, match in ((bag, "langboot did not write"), (tmp_path / "sub", "is a folder"),
                       (bag / "x.json", "is a file, not a folder"), ("", "is empty|current folder"),
                       (".", "current folder"),
                       ("/proc/langboot/m.json", "lies in /proc")):
        r = run("learn", "--data", shared_data, "-o", bad)
        assert r.exit_code == 2 and "error:" in r.output, (bad, r.output)
        assert any(m in r.output for m in match.split("|")), (bad, r.output)
    assert bag.read_bytes() == (shared_data / "data" / "sent-1-5_lab_aff_bag.txt").read_bytes()
    assert run("learn", "--data", shared_data, "-o", "m.json").exit_code == 0
    assert run("learn", "--data", shared_data, "-o", "m.json").exit_code == 0  # an earlier model: replaced
    r = run("learn", "--data", shared_data, "-o", "m2.json", "--word-prior", "dirichlet:inf")
    assert r.exit_code == 2 and "finite number" in r.output and not (tmp_path / "m2.json").exists()
    r = run("instruct", "-m", "m.json", "-O", "Action=grasp green1 small circle", "grasps")
    assert r.exit_code == 2 and "'Action' is not an object feature" in r.output
    r = run("instruct", "-m", tmp_path, "-O", "green1 small circle", "grasps")
    assert r.exit_code == 2 and "expected a model file, found a directory" in r.output


def test_extra_cannot_replace_the_labeled_column(shared_data):
    r = run("reproduce", "--data", shared_data, "--extra",
            f"labeled={shared_data / 'data' / 'sent-all_mllr3_aff_bag.txt'}")
    assert r.exit_code == 2 and "would replace the corpus's own labeled descriptions" in r.output


def test_listen_n_best_zero_is_a_usage_error(tmp_path):
    r = run("speech", "listen", tmp_path / "x.wav", "--n-best", "0")
    assert r.exit_code == 2 and "Traceback" not in r.output
