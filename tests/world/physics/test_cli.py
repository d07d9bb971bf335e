"""The physics commands, run for real through typer's runner."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from langboot.cli import app

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    from langboot.experiments.demo import run_demo

    path = tmp_path_factory.mktemp("model") / "model.json"
    run_demo(n_experiments=254, seed=0).conditions.model("labeled").save(path)
    return path


def test_world_simulate_physics_writes_the_authors_layout(tmp_path, physics_world):
    out = tmp_path / "sim"
    r = run("world", "simulate", "--engine", "physics", "--experiments", 4, "--no-camera", "-o", out,
            "--cache", tmp_path / "cache", "--jobs", 1)
    assert r.exit_code == 0, r.output
    assert "wrote 4 physics experiments" in r.stdout
    assert len((out / "config" / "affdata.txt").read_text().splitlines()) == 5
    outcomes = json.loads((out / "physics" / "outcomes.json").read_text())
    assert len(outcomes["events"]) == 4
    assert not (out / "perception").exists()  # no camera, no descriptors
    assert list((tmp_path / "cache").glob("physics-*.json"))


def test_physics_stats_shows_the_shipped_table():
    r = run("world", "physics-stats", "--json")
    assert r.exit_code == 0, r.output
    stats = json.loads(r.stdout)["result"]
    assert len(stats["cells"]) == 18
    for cell in stats["cells"].values():
        assert sum(cell["events"].values()) == pytest.approx(1.0)


def test_act_runs_an_instruction_and_writes_video_and_still(tmp_path, model_file, camera_world):
    gif, png = tmp_path / "a.gif", tmp_path / "s.png"
    r = run("act", "--model", model_file, "--object", "small yellow ball", "--object", "medium green2 box",
            "rolls the ball", "--video", gif, "--still", png, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)["result"]
    assert d["action"] == "tap" and d["object"] == "small yellow ball" and not d["refused"]
    assert d["requested"] == ["rolls"] and d["achieved"] is (d["true_effect"] == "rolls")
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a") and png.read_bytes()[:4] == b"\x89PNG"


def test_act_refuses_what_is_impossible_here(model_file, physics_world):
    r = run("act", "--model", model_file, "--object", "big yellow box", "--no-camera", "rolls the small ball")
    assert r.exit_code == 0, r.output
    assert "impossible here" in r.stdout and "the robot does nothing" in r.stdout


@pytest.mark.parametrize(("args", "message"), [
    (["--object", "small yelow ball"], "did you mean 'yellow'"),
    ([], "at least one object"),
    (["--object", "small yellow ball", "--video", "x.avi"], "must end in .gif or .mp4"),
])
def test_act_bad_input(model_file, args, message, tmp_path, physics_world):
    if "x.avi" in args:
        args = [a if a != "x.avi" else str(tmp_path / "x.avi") for a in args]
    r = run("act", "--model", model_file, *args, "rolls the ball")
    assert r.exit_code == 2, r.output
    assert message in r.output


def test_act_with_an_mjcf_that_fails_to_load(tmp_path, model_file, physics_world):
    bad = tmp_path / "scene.xml"
    bad.write_text("<mujoco><worldbody><body></worldbody></mujoco>")
    r = run("act", "--model", model_file, "--object", "small yellow ball", "--scene", bad, "--no-camera",
            "rolls the ball")
    assert r.exit_code == 2
    assert "scene.xml: the MJCF model fails to load" in r.output


def test_without_the_physics_extra_a_one_line_message(model_file, monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "mujoco", None)  # as if mujoco were not installed
    r = run("act", "--model", model_file, "--object", "small yellow ball", "rolls the ball")
    assert r.exit_code == 2
    assert "pip install 'langboot[physics]'" in r.output and "Traceback" not in r.output


def test_physics_curve_jobs_follow_joblibs_convention(tmp_path, camera_world):
    from langboot.experiments.physics import PhysicsSettings, simulate_physics

    simulate_physics(PhysicsSettings(n_experiments=16, seed=0), cache_dir=tmp_path, n_jobs=1)  # cached
    r = run("world", "physics-curve", "--experiments", 16, "--sizes", 16, "--repetitions", 1, "--jobs", -1,
            "--cache", tmp_path, "--json")
    assert r.exit_code == 0, r.output  # -1 = all cores, as every other command
    rows = json.loads(r.stdout)["result"]["rows"]
    assert {row["topology"] for row in rows} == {"with_affordances", "without_affordances"}
    r = run("world", "physics-curve", "--jobs", 0)
    assert r.exit_code == 2 and "--jobs must not be 0" in r.output
    with pytest.raises(ValueError, match="n_jobs of simulate_physics"):
        simulate_physics(PhysicsSettings(n_experiments=1), n_jobs=0)


def test_act_says_what_the_robot_does_in_english(model_file, physics_world):
    r = run("act", "--model", model_file, "--object", "big blue box", "touches the big blue box", "--no-camera")
    assert r.exit_code == 0, r.output
    assert "the robot touches the big blue box" in r.stdout and "touchs" not in r.stdout


def test_gym_score_prints_both_agents(model_file):
    r = run("world", "gym-score", "--model", model_file, "--episodes", 2, "--requests", 2, "--objects", 2, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)["result"]
    assert [a["agent"] for a in d["agents"]] == ["random", "learned model"]
    assert all(a["requests"] == 4 and 0 <= a["mean_reward"] <= 1 for a in d["agents"])
    assert d["difference"]["mean"] == pytest.approx(d["agents"][1]["mean_reward"] - d["agents"][0]["mean_reward"])
    text = run("world", "gym-score", "--model", model_file, "--episodes", 2, "--requests", 2, "--objects", 2)
    assert text.exit_code == 0, text.output
    assert "learned model" in text.stdout and "difference" in text.stdout
    assert f"{d['agents'][1]['mean_reward']:.3f}" in text.stdout  # the same seeds, the same numbers
