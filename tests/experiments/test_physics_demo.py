"""The physics demo end to end (slow: real MuJoCo experiments with the camera)."""

from __future__ import annotations

import json
import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")


@pytest.mark.slow
def test_demo_world_physics_learns_from_its_own_senses(tmp_path):
    from typer.testing import CliRunner

    from langboot.cli import app

    r = CliRunner().invoke(app, ["demo", "--world", "physics", "--experiments", "120", "-o", str(tmp_path / "d"),
                                 "--cache", str(tmp_path / "cache"), "--jobs", "1", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)["result"]  # exactly one JSON document
    clusters = d["physics"]["clusters"]
    print("\nARI per variable:", {k: round(v["ari"], 3) for k, v in clusters.items()})
    # colour, shape and size are found as they are; every effect variable gets a few clusters
    assert clusters["Color"]["n_found"] == 4 and clusters["Color"]["ari"] > 0.9
    assert clusters["Shape"]["n_found"] == 2 and clusters["Shape"]["ari"] > 0.8
    assert clusters["Size"]["n_found"] == 3 and clusters["Size"]["ari"] > 0.9
    for node in ("ObjVel", "ObjHandVel", "HandVel", "Contact"):
        assert 2 <= clusters[node]["n_found"] <= 6
    t6 = d["physics"]["table6"]["labeled"]
    print("soft accuracy with / without affordances:", t6["with_affordances"]["soft"],
          t6["without_affordances"]["soft"])
    assert t6["with_affordances"]["soft"] > t6["without_affordances"]["soft"]
    parents = d["physics"]["structure_with_affordances"]["labeled"]
    for w in ("the", "robot", "baltazar", "he"):  # words that refer to nothing perceived
        assert not parents.get(w)
    assert "Color" in parents["yellow"] and "Shape" in parents["ball"]
    loop = d["closed_loop"]
    print("closed loop:", loop)
    assert loop["n_possible"] > 5 and loop["achieved_share"] > 0.3
    assert (tmp_path / "d" / "model.json").is_file()
    assert (tmp_path / "d" / "data" / "perception" / "descriptors.txt").is_file()
