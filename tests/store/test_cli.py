"""``langboot teach list | export | import | check``."""

from __future__ import annotations

import json

from langboot.store import TeachStore
from tests.helpers import run_cli
from tests.store.conftest import RECORD


def test_teach_commands(tmp_path, monkeypatch):
    db = str(tmp_path / "t.sqlite")
    with TeachStore.open(db) as s:
        s.create_learner("ann", origin="empty")
        s.add_experience("ann", action="grasp", object="blue small box", record=RECORD)
        s.add_description("ann", 1, text="the robot grasps the blue box")
    r = run_cli("teach", "list", "--database", db, "--json")
    assert r.exit_code == 0, r.stderr
    rows = json.loads(r.stdout)["result"]["learners"]
    assert [(x["name"], x["experiences"], x["descriptions"], x["version"]) for x in rows] == [("ann", 1, 1, 1)]
    monkeypatch.setenv("LANGBOOT_DATABASE", db)
    r = run_cli("teach", "export", "ann", "-o", str(tmp_path / "out"))
    assert r.exit_code == 0, r.stderr
    assert (tmp_path / "out" / "data" / "ann_lab_aff_bag.txt").is_file()
    r = run_cli("teach", "import", str(tmp_path / "out"), "--name", "ann2", "--json")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["result"]["learner"]["descriptions"] == 1
    r = run_cli("teach", "check")
    assert r.exit_code == 0 and "sound (2 learners)" in r.stdout
    r = run_cli("teach", "export", "anm", "-o", str(tmp_path / "x"))
    assert r.exit_code == 2 and "did you mean 'ann'" in r.stderr
    r = run_cli("teach", "import", str(tmp_path / "out"))
    assert r.exit_code == 2 and "'ann' exists already" in r.stderr


def test_a_broken_database_fails_the_check(tmp_path):
    db = str(tmp_path / "t.sqlite")
    with TeachStore.open(db) as s:
        s.create_learner("ann", origin="empty")
        from sqlalchemy import text

        with s._engine.begin() as conn:
            conn.execute(text("UPDATE learners SET version = 3"))
    r = run_cli("teach", "check", "--database", db)
    assert r.exit_code == 2 and "version 3 but its 0 description writes" in r.stdout
