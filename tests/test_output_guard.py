"""The one output guard: what is never written, standard output, folders filled in
place, and write errors that name the file.

As root, a test could replace ``/dev/null``: these tests only check that the guard refuses
*before* any write; devices and links are simulated with a FIFO and a link in ``tmp_path``.
"""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from langboot._io import (
    MARKER,
    check_output,
    in_place,
    is_stdout,
    read_marker,
    refuse_special,
    write_bytes_atomic,
    write_text_atomic,
)
from langboot.cli._outputs import folder_in_place, output_file, printed_output
from langboot.errors import OutputPathError

SPECIAL = ["/dev/null", "/dev/zero", "/dev/full", "/proc/self/environ", "/sys/kernel/x", "/dev/shm/langboot-x"]


@pytest.mark.parametrize("path", SPECIAL)
@pytest.mark.parametrize("force", [False, True])
def test_devices_and_the_kernels_files_are_refused_force_or_not(path, force):
    before = os.lstat(path) if os.path.lexists(path) else None
    with pytest.raises(OutputPathError, match="never writes, renames or replaces"):
        check_output(path, force=force)
    with pytest.raises(OutputPathError, match="never writes"):
        write_text_atomic(path, "x")  # the last line of defence refuses too
    if before is not None:
        after = os.lstat(path)
        assert (after.st_mode, after.st_ino, after.st_rdev) == (before.st_mode, before.st_ino, before.st_rdev)
    assert not os.path.lexists(path + ".orig")


@pytest.mark.parametrize("force", [False, True])
def test_a_fifo_or_a_link_to_a_device_is_never_renamed_aside(tmp_path, force):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    link = tmp_path / "null.json"
    link.symlink_to("/dev/null")
    for p in (fifo, link):
        with pytest.raises(OutputPathError, match="FIFO|lies in /dev"):
            output_file(p, "model", force=force)
        with pytest.raises(OutputPathError):
            write_bytes_atomic(p, b"x")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and os.readlink(link) == "/dev/null"
    assert sorted(os.listdir(tmp_path)) == ["null.json", "pipe"]  # no NAME.orig


def test_a_socket_is_refused(tmp_path):
    import socket

    path = tmp_path / "s"
    with socket.socket(socket.AF_UNIX) as s:
        s.bind(str(path))
        with pytest.raises(OutputPathError, match="a socket"):
            refuse_special(path)


@pytest.mark.parametrize("name", ["-", "/dev/stdout", "/dev/fd/1", "/proc/self/fd/1"])
def test_standard_output_is_a_plan_not_a_file(name):
    assert is_stdout(name)
    plan = check_output(name, force=True)
    assert plan.stdout and plan.aside is None
    with pytest.raises(OutputPathError, match="standard output"):
        check_output(name, kind="dir")


def test_writing_to_standard_output_prints(tmp_path):
    code = ("from langboot._io import write_text_atomic, write_bytes_atomic\n"
            "write_text_atomic('-', 'text\\n'); write_bytes_atomic('/dev/stdout', b'bytes\\n')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, cwd=tmp_path, timeout=60,
                       env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert r.returncode == 0, r.stderr
    assert r.stdout == b"text\nbytes\n" and os.listdir(tmp_path) == []
    assert os.path.islink("/dev/stdout")


def test_a_write_error_names_the_file(tmp_path):
    """A full disk, simulated by a file size limit: the error names the output."""
    out = tmp_path / "big.txt"
    code = ("import resource, signal\n"
            "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
            "resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))\n"
            "from langboot._io import write_text_atomic\n"
            f"write_text_atomic({str(out)!r}, 'x' * 100_000)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert r.returncode != 0
    last = r.stderr.strip().splitlines()[-1]
    assert "File too large" in last and str(out) in last, last
    assert os.listdir(tmp_path) == []  # the temporary file was removed


# -- the "also write what is printed" option ------------------------------------------------
def test_the_printed_output_refuses_inputs_and_foreign_files(tmp_path):
    model = tmp_path / "model.json"
    model.write_text('{"format": "langboot-model"}')
    mine = tmp_path / "notes.txt"
    mine.write_text("mine")
    with pytest.raises(OutputPathError, match="is the input"):
        printed_output(model, inputs=[model])
    with pytest.raises(OutputPathError, match="langboot did not write") as info:
        printed_output(mine)
    assert "--force" not in str(info.value)  # these commands have none
    with pytest.raises(OutputPathError, match="lies in /dev"):
        printed_output(Path("/dev/null"))
    out = tmp_path / "table.txt"
    assert printed_output(out).existing == "none"
    from langboot.cli._common import recording

    with recording(out):
        pass
    try:
        os.getxattr(out, "user.langboot")
    except OSError:
        pytest.skip("this file system keeps no extended attributes")
    assert printed_output(out).existing == "earlier"  # langboot's own: replaced next time
    assert printed_output(Path("-")).stdout


# -- folders filled in place ----------------------------------------------------------------
def test_an_earlier_complete_output_is_marked_unfinished_before_the_first_write(tmp_path):
    out = tmp_path / "corpus"
    with folder_in_place(out, "corpus") as folder:
        write_text_atomic(folder / "data" / "a.txt", "1")
    assert read_marker(out)["complete"] is True
    with folder_in_place(out, "corpus") as folder:  # a re-run: killed half-way, it must not look complete
        assert read_marker(out)["complete"] is False
        write_text_atomic(folder / "data" / "a.txt", "2")
    assert read_marker(out)["complete"] is True and read_marker(out)["entries"] == ["data", "data/a.txt"]
    with pytest.raises(RuntimeError), folder_in_place(out, "corpus"):
        raise RuntimeError("killed")
    assert read_marker(out)["complete"] is False


def test_a_link_planted_in_an_earlier_output_is_refused(tmp_path):
    out, elsewhere = tmp_path / "corpus", tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "a.txt").write_text("someone's")
    with folder_in_place(out, "corpus") as folder:
        write_text_atomic(folder / "data" / "a.txt", "1")
    (out / "data" / "a.txt").unlink()
    (out / "data").rmdir()
    (out / "data").symlink_to(elsewhere)  # listed in the marker, but now a link
    with pytest.raises(OutputPathError, match="symbolic link.*data"), folder_in_place(out, "corpus"):
        pass
    assert (elsewhere / "a.txt").read_text() == "someone's"


def test_writes_inside_a_folder_in_place_never_follow_a_link(tmp_path):
    out, elsewhere = tmp_path / "demo", tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "judgement.txt").write_text("someone's")
    with folder_in_place(out, "demo") as folder:
        (folder / "data").symlink_to(elsewhere)  # planted while the run goes on
        with pytest.raises(OutputPathError, match="never follows a link"):
            write_text_atomic(folder / "data" / "judgement.txt", "mine")
        write_text_atomic(folder / "config" / "deep" / "x.txt", "ok")  # real folders are created
        (folder / "data").unlink()
    assert (elsewhere / "judgement.txt").read_text() == "someone's"
    assert (out / "config" / "deep" / "x.txt").read_text() == "ok"
    # outside a folder in place, a link the user chose is followed as usual
    (tmp_path / "mine").symlink_to(elsewhere)
    write_text_atomic(tmp_path / "mine" / "y.txt", "y")
    assert (elsewhere / "y.txt").read_text() == "y"


def test_in_place_needs_a_checked_folder(tmp_path):
    with pytest.raises(OutputPathError), in_place(check_output(tmp_path / "f.txt"), "demo"):
        pass
    assert not (tmp_path / "f.txt").exists() and not (tmp_path / MARKER).exists()
