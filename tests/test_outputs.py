"""Output-path safety (langboot._io): nothing langboot did not write is ever lost."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys

import pytest

from langboot._io import (
    MARKER,
    atomic_directory,
    atomic_write,
    check_output,
    exchange,
    read_marker,
    remove_stale,
    write_text_atomic,
)
from langboot.errors import OutputPathError


def make_report(path, files=("index.html",)):
    with atomic_directory(path, kind="report") as tmp:
        for f in files:
            (tmp / f).write_text(f"new {f}")
    return path


def test_fresh_and_empty_folders_are_written(tmp_path):
    make_report(tmp_path / "new")
    assert (tmp_path / "new" / "index.html").read_text() == "new index.html"
    marker = read_marker(tmp_path / "new")
    assert marker["kind"] == "report" and marker["entries"] == ["index.html"]
    (tmp_path / "empty").mkdir()
    make_report(tmp_path / "empty")
    assert (tmp_path / "empty" / "index.html").exists()


def test_a_folder_of_someone_elses_files_is_refused_and_kept(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    with pytest.raises(OutputPathError, match="langboot did not write.*thesis.tex.*--force"):
        make_report(out)
    assert (out / "thesis.tex").read_text() == "years of work"
    assert sorted(os.listdir(tmp_path)) == ["mine"]  # no temporary left behind


def test_force_moves_a_foreign_folder_aside_never_deletes_it(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    with atomic_directory(out, kind="report", force=True) as tmp:
        (tmp / "index.html").write_text("report")
    assert (tmp_path / "mine.orig" / "thesis.tex").read_text() == "years of work"
    assert (out / "index.html").read_text() == "report"


def test_an_earlier_report_is_replaced_but_not_with_added_files(tmp_path):
    out = make_report(tmp_path / "r", ("index.html", "old.svg"))
    make_report(out, ("index.html",))
    assert sorted(os.listdir(out)) == [MARKER, "index.html"]  # old.svg went with the old report
    (out / "notes.txt").write_text("my notes")
    with pytest.raises(OutputPathError, match=r"plus 1 entries langboot did not write \(notes.txt\)"):
        make_report(out)
    assert (out / "notes.txt").read_text() == "my notes"
    # A report of another kind is not a report.
    with atomic_directory(tmp_path / "m", kind="acoustic-model") as tmp:
        (tmp / "x").write_text("x")
    with pytest.raises(OutputPathError, match="'acoustic-model' output, not a 'report'"):
        make_report(tmp_path / "m")


def test_outputs_that_are_inside_or_hold_an_input_are_refused(tmp_path):
    data = tmp_path / "data"
    (data / "config").mkdir(parents=True)
    bag = data / "x_aff_bag.txt"
    bag.write_text("bag")
    with pytest.raises(OutputPathError, match="is the input"):
        check_output(data, kind="dir", inputs=[data])
    with pytest.raises(OutputPathError, match="is the input"):
        check_output(bag, kind="file", inputs=[bag])
    with pytest.raises(OutputPathError, match="lies inside the input"):
        check_output(data / "config" / "model.json", kind="file", inputs=[data])
    with pytest.raises(OutputPathError, match="holds the input"):
        check_output(tmp_path, kind="dir", inputs=[data])
    link = tmp_path / "link"
    link.symlink_to(data)
    with pytest.raises(OutputPathError, match="is the input"):
        check_output(link, kind="dir", inputs=[data])
    assert bag.read_text() == "bag"


@pytest.mark.parametrize(
    ("make", "arg", "kind", "match"),
    [
        (lambda p: p.mkdir(), "out", "file", "is a folder; give a file name"),
        (lambda p: p.write_text("x"), "out/x.json", "file", "is a file, not a folder"),
        (lambda p: None, "", "file", "is empty"),
        (lambda p: None, ".", "dir", "current folder or one of its parents"),
        (lambda p: None, "..", "dir", "current folder or one of its parents"),
        (lambda p: None, "/proc/langboot-test/x.json", "file", "lies in /proc"),
        (lambda p: p.write_text("someone's"), "out", "file", "langboot did not write"),
        (lambda p: p.write_text("someone's"), "out", "dir", "existing file, not a folder"),
    ],
)
def test_bad_output_paths_fail_before_the_work(tmp_path, monkeypatch, make, arg, kind, match):
    monkeypatch.chdir(tmp_path)
    make(tmp_path / "out")
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(OutputPathError, match=match):
        check_output(arg, kind=kind)
    assert sorted(os.listdir(tmp_path)) == before


def test_recognized_earlier_files_are_replaced(tmp_path):
    p = tmp_path / "model.json"
    p.write_text(json.dumps({"format": "langboot-model"}))
    plan = check_output(p, kind="file", recognize=lambda q: json.loads(q.read_text())["format"] == "langboot-model")
    assert plan.existing == "earlier"
    p.write_text("not json")
    with pytest.raises(OutputPathError):
        check_output(p, kind="file", recognize=lambda q: json.loads(q.read_text())["format"] == "langboot-model")


def test_a_failed_build_keeps_the_old_report_and_leaves_nothing(tmp_path):
    out = make_report(tmp_path / "r")
    with pytest.raises(RuntimeError), atomic_directory(out, kind="report") as tmp:
        (tmp / "index.html").write_text("half")
        raise RuntimeError("boom")
    assert (out / "index.html").read_text() == "new index.html"
    assert sorted(os.listdir(tmp_path)) == ["r"]


def test_outputs_respect_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        write_text_atomic(tmp_path / "a.txt", "x")
        make_report(tmp_path / "r")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o640
    assert stat.S_IMODE((tmp_path / "r").stat().st_mode) == 0o750
    assert stat.S_IMODE((tmp_path / "r" / MARKER).stat().st_mode) == 0o640


def test_exchange_swaps_two_folders_in_one_step(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "1").write_text("a")
    (tmp_path / "b").mkdir()
    assert exchange(tmp_path / "a", tmp_path / "b")  # ext4/tmpfs on Linux: supported
    assert (tmp_path / "b" / "1").read_text() == "a" and not os.listdir(tmp_path / "a")


def test_leftovers_of_a_killed_process_are_removed_by_the_next_run(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    stale = tmp_path / f".r.langboot-tmp-{pid}-abc.tmp"
    stale.mkdir()
    (stale / "index.html").write_text("half")
    stale_file = tmp_path / f".m.json.langboot-tmp-{pid}-x.tmp"
    stale_file.write_text("half")
    alive = tmp_path / f".r.langboot-tmp-{os.getppid()}-abc.tmp"  # a running process: kept
    alive.mkdir()
    assert remove_stale(tmp_path / "r") == [stale]
    with atomic_write(tmp_path / "m.json") as fh:
        fh.write("{}")
    assert not stale_file.exists() and alive.exists()


def test_earlier_langboot_files_are_recognized(tmp_path, labeled_model):
    from functools import partial

    from langboot._io import MODEL_FILE, STAGED_CSV, starts_with
    from langboot.speech.audio import is_langboot_wav, write_wav

    model = tmp_path / "m.json"
    labeled_model.save(model)
    assert check_output(model, kind="file", recognize=partial(starts_with, pattern=MODEL_FILE)).existing == "earlier"
    bag = tmp_path / "b.txt"
    bag.write_text("Action\tColor\n")
    for pattern in (MODEL_FILE, STAGED_CSV):
        with pytest.raises(OutputPathError, match="langboot did not write"):
            check_output(bag, kind="file", recognize=partial(starts_with, pattern=pattern))
    wav = tmp_path / "a.wav"
    import numpy as np

    write_wav(wav, 0.1 * np.ones(1600))
    assert is_langboot_wav(wav) and not is_langboot_wav(bag)
    import soundfile as sf

    sf.write(tmp_path / "theirs.wav", np.zeros(1600), 16000)
    assert not is_langboot_wav(tmp_path / "theirs.wav")
