"""Output folders filled in place by the CLI (demo, simulate, speech build) (issue 9)."""

from __future__ import annotations

import os

import pytest

from langboot._io import MARKER, read_marker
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
