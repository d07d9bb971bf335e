"""Every path a command writes goes through the one output guard.

The authors' data is copied to ``tmp_path`` first: on the code before the guard, these
commands overwrote their inputs. Devices are simulated with FIFOs; ``/dev/null`` itself
is only checked through the guard, which refuses before any write.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from langboot._io import MARKER, read_marker
from langboot.cli import app

runner = CliRunner()


def run(*args):
    r = runner.invoke(app, [str(a) for a in args])
    assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
    return r


def cli(*args, cwd=None):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    return subprocess.run([sys.executable, "-m", "langboot", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


@pytest.fixture()
def data(tmp_path, shared_data):
    d = tmp_path / "bayesian_net"
    shutil.copytree(shared_data, d)
    return d


@pytest.fixture()
def model(tmp_path, labeled_model):
    p = tmp_path / "model.json"
    labeled_model.save(p)
    return p


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


# -- item 1: -o of the commands that also write what they print -------------------------------
def test_reproduce_never_overwrites_its_data(data):
    before = _snapshot(data)
    for target in (data / "config" / "networkDefinition.txt", data / "data" / "sent-1-5_lab_aff_bag.txt"):
        r = run("reproduce", "--data", data, "-o", target)
        assert r.exit_code == 2 and "lies inside the input" in r.output, r.output
    assert _snapshot(data) == before


def test_structure_refuses_its_model_and_a_users_file_then_replaces_its_own(tmp_path, model):
    before = model.read_bytes()
    r = run("structure", "--model", model, "-o", model)
    assert r.exit_code == 2 and "is the input" in r.output and model.read_bytes() == before
    mine = tmp_path / "notes.txt"
    mine.write_text("mine")
    r = run("structure", "--model", model, "--json", "-o", mine)
    assert r.exit_code == 2 and "langboot did not write" in r.output and mine.read_text() == "mine"
    out = tmp_path / "structure.txt"
    r = run("structure", "--model", model, "-o", out)
    assert r.exit_code == 0, r.output
    assert "Words and their parents" in out.read_text()
    if not _keeps_xattrs(tmp_path):
        pytest.skip("this file system keeps no extended attributes: a printed output is not recognized")
    r = run("structure", "--model", model, "-o", out)  # a re-run replaces what langboot wrote
    assert r.exit_code == 0, r.output


def _keeps_xattrs(folder: Path) -> bool:
    probe = folder / "xattr-probe"
    probe.write_text("")
    try:
        os.setxattr(probe, "user.langboot-probe", b"1")
        return True
    except OSError:
        return False
    finally:
        probe.unlink()


def test_rescore_and_instruct_refuse_a_device(model):
    from langboot.cli._outputs import printed_output
    from langboot.errors import OutputPathError

    with pytest.raises(OutputPathError):  # the guard's answer first: on failure nothing below runs
        printed_output(Path("/dev/null"))
    for args in (("rescore", "-H", "ball:1"), ("instruct", "grasp the ball")):
        r = run(*args, "--model", model, "--object", "green2 small box", "-o", "/dev/null")
        assert r.exit_code == 2 and "lies in /dev" in r.output, r.output
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_printed_output_to_standard_output_prints_once(tmp_path, model):
    from langboot._io import check_output

    assert check_output("/dev/stdout").stdout  # the guard's answer first: nothing is written below
    for name in ("/dev/stdout", "-"):
        r = cli("structure", "--model", model, "-o", name, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        assert r.stdout.count("Words and their parents") == 1
    assert os.listdir(tmp_path) == ["model.json"] and os.path.islink("/dev/stdout")


# -- item 2: --force never renames a device aside ---------------------------------------------
def test_learn_force_never_renames_a_fifo_or_dev_null(tmp_path, data):
    from langboot._io import check_output
    from langboot.errors import OutputPathError

    with pytest.raises(OutputPathError):  # the guard's answer first: on failure nothing below runs
        check_output("/dev/null", force=True)
    fifo = tmp_path / "model.json"
    os.mkfifo(fifo)
    for target in (fifo, "/dev/null"):
        r = run("learn", "--data", data, "-o", target, "--force")
        assert r.exit_code == 2 and ("FIFO" in r.output or "lies in /dev" in r.output), r.output
        assert "pass --force" not in r.output  # the refusal no longer suggests it
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert not os.path.lexists(str(fifo) + ".orig") and not os.path.lexists("/dev/null.orig")


@pytest.mark.slow
def test_learn_to_standard_output_prints_the_model_and_the_message_on_stderr(tmp_path, data):
    r = cli("learn", "--data", data, "-o", "-", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["format"] == "langboot-model" and "learned from" in r.stderr
    assert sorted(os.listdir(tmp_path)) == ["bayesian_net"]


# -- staged --plot, act --still/--video/--learn/--record --------------------------------------
def test_staged_plot_is_checked_before_the_work(tmp_path, data):
    before = _snapshot(data)
    bag = data / "data" / "sent-1-5_lab_aff_bag.txt"
    r = run("staged", "--data", data, "-o", tmp_path / "runs.csv", "--plot", bag.with_suffix(".svg"))
    assert r.exit_code == 2 and "lies inside the input" in r.output, r.output
    mine = tmp_path / "mine.svg"
    mine.write_text("<svg/>")
    r = run("staged", "--data", data, "-o", tmp_path / "runs.csv", "--plot", mine)
    assert r.exit_code == 2 and "langboot did not write" in r.output and mine.read_text() == "<svg/>"
    r = run("staged", "--data", data, "-o", tmp_path / "runs.csv", "--plot", tmp_path / "plot.json")
    assert r.exit_code == 2 and "--plot" in r.output and ".svg" in r.output
    assert _snapshot(data) == before and not (tmp_path / "runs.csv").exists()


@pytest.fixture()
def physics():
    pytest.importorskip("mujoco")


def test_act_checks_every_file_it_writes_before_the_work(tmp_path, model, physics):
    args = ("act", "rolls the ball", "--model", model, "--object", "small yellow ball")
    before = model.read_bytes()
    r = run(*args, "--still", model)
    assert r.exit_code == 2 and "--still" in r.output and ".png" in r.output and "missing entry" not in r.output
    r = run(*args, "--still", model.with_suffix(".png").with_name("x.png"), "--video", model)
    assert r.exit_code == 2 and ".gif" in r.output
    still = tmp_path / "model.png"
    still.symlink_to(model)
    r = run(*args, "--still", still)
    assert r.exit_code == 2 and "is the input" in r.output
    mine = tmp_path / "record"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    r = run(*args, "--record", mine)
    assert r.exit_code == 2 and "--record" in r.output and "langboot did not write" in r.output
    fifo = tmp_path / "still.png"
    os.mkfifo(fifo)
    r = run(*args, "--still", fifo, "--force")
    assert r.exit_code == 2 and "FIFO" in r.output and stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert model.read_bytes() == before and (mine / "notes.txt").read_text() == "mine"


# -- item 10: re-running into an earlier output ----------------------------------------------
def test_world_simulate_refuses_a_link_planted_in_its_earlier_output(tmp_path):
    out, elsewhere = tmp_path / "corpus", tmp_path / "judged"
    assert run("world", "simulate", "-o", out, "--experiments", 20, "--descriptions-per-experiment", 1).exit_code == 0
    assert read_marker(out)["complete"] is True
    elsewhere.mkdir()
    (elsewhere / "instructions_judgement.txt").write_text("someone's judgements")
    shutil.rmtree(out / "data")
    (out / "data").symlink_to(elsewhere)
    r = run("world", "simulate", "-o", out, "--experiments", 20, "--descriptions-per-experiment", 1)
    assert r.exit_code == 2 and "symbolic link" in r.output, r.output
    assert (elsewhere / "instructions_judgement.txt").read_text() == "someone's judgements"
    assert os.listdir(elsewhere) == ["instructions_judgement.txt"]


def test_a_killed_rerun_is_not_taken_for_a_complete_output(tmp_path):
    out = tmp_path / "corpus"
    assert run("world", "simulate", "-o", out, "--experiments", 20, "--descriptions-per-experiment", 1).exit_code == 0
    marker = out / MARKER
    # the re-run is killed after its first write: a file it cannot write stops it there
    (out / "config" / "affdata.txt").unlink()
    os.mkfifo(out / "config" / "affdata.txt")
    r = run("world", "simulate", "-o", out, "--experiments", 20, "--descriptions-per-experiment", 1)
    assert r.exit_code == 2
    assert json.loads(marker.read_text())["complete"] is False


# -- item 15: speech build --cache inside --data -----------------------------------------------
def test_speech_build_cache_may_not_lie_in_the_data(tmp_path, data):
    pytest.importorskip("pocketsphinx")
    before = _snapshot(data)
    r = run("speech", "build", "--data", data, "-o", tmp_path / "build", "--cache", data / "cache", "--limit", 1)
    assert r.exit_code == 2 and "--cache" in r.output and "input" in r.output, r.output
    assert _snapshot(data) == before and not (data / "cache").exists()
