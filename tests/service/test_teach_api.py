"""Teach mode's JSON API (``/api/teach``) through FastAPI's TestClient, over a real store.

Experiences are put in the store from the symbolic world (acting needs the physics
world: tests/service/test_teach_browser.py acts through the page).
"""

from __future__ import annotations

import pytest

pytest.importorskip("sqlalchemy")

from langboot.language.describer import Describer  # noqa: E402
from langboot.world.simulator import simulate  # noqa: E402


def _records(n: int, seed: int) -> list[dict[str, str]]:
    data = simulate(n, seed=seed).dataset()
    return [dict(zip(data.schema.names, row, strict=True)) for row in data.records()]


def make_app(registry, db, *, token=None, local_only=True, speech=False):
    from langboot.experiments.teach import Teacher
    from langboot.service import ModelRegistry, create_app
    from langboot.service.teach import TeachService
    from langboot.store import TeachStore

    own = ModelRegistry(list(registry.values()))  # the learners' models go into this app's registry only
    store = TeachStore.open(str(db))
    teach = TeachService(Teacher(store), own, token=token, local_only=local_only)
    return create_app(own, teach=teach), store


@pytest.fixture
def teach_client(registry, tmp_path):
    from fastapi.testclient import TestClient

    app, store = make_app(registry, tmp_path / "teach.sqlite")
    with TestClient(app) as c:
        yield c, store


def _seed(store, name: str, records) -> list[int]:
    return [store.add_experience(name, action=r["Action"], object=f"{r['Size']} {r['Color']} {r['Shape']}",
                                 record=r, truth=r).id for r in records]


def test_teach_and_instruct_with_what_it_learned(teach_client):
    c, store = teach_client
    r = c.post("/api/teach/learners", json={"name": "kid"})
    assert r.status_code == 201 and r.json()["version"] == 0 and r.json()["model"] is None
    assert c.post("/api/teach/learners", json={"name": "kid"}).status_code == 409
    records = _records(40, 0)
    ids = _seed(store, "kid", records)
    d = Describer(seed=0)
    version = 0
    for _ in range(3):
        for i, rec in enumerate(records):
            r = c.post(f"/api/teach/learners/kid/experiences/{ids[i]}/describe",
                       json={"text": d.describe(rec, group=i).text, "version": version, "request_id": f"{version}"})
            assert r.status_code == 200, r.text
            version += 1
            assert r.json()["learner"]["version"] == version
    body = r.json()
    assert set(body) >= {"changes", "word", "before", "after", "seconds", "description"}
    info = c.get("/api/teach/learners/kid").json()
    assert info["model"] == "teach:kid" and info["n_descriptions"] == 120
    assert all(info["links"][w] == ["Color"] for w in ("yellow", "green", "blue"))
    assert len(info["experiences"]) == 40 and "descriptors" not in info["experiences"][0]
    # The instruct routes work on the learner's model.
    models = [m["name"] for m in c.get("/api/models").json()]
    assert "teach:kid" in models
    r = c.post("/api/models/teach:kid/instruct", json={"objects": ["yellow small circle", "blue big box"],
                                                        "instruction": "grasp the blue box"})
    assert r.status_code == 200, r.text
    assert r.json()["best"]["object"] == "blue big box"
    # A word's table before and after the last change.
    w = c.get("/api/teach/learners/kid/words/blue").json()
    assert w["after"]["parents"] == ["Color"] and w["version"] == 120


def test_versions_request_ids_undo_correct(teach_client):
    c, store = teach_client
    c.post("/api/teach/learners", json={"name": "kid"})
    ids = _seed(store, "kid", _records(3, 1))
    url = f"/api/teach/learners/kid/experiences/{ids[0]}/describe"
    first = c.post(url, json={"text": "the robot grasps the ball", "version": 0, "request_id": "abc"})
    assert first.status_code == 200
    # A retry with the same request id: the same description, nothing added.
    again = c.post(url, json={"text": "the robot grasps the ball", "version": 0, "request_id": "abc"})
    assert again.status_code == 200 and again.json()["description"]["id"] == first.json()["description"]["id"]
    assert len(store.descriptions("kid")) == 1
    # A client that saw version 0 writes after someone else: 409 with the current version.
    stale = c.post(url, json={"text": "the robot taps the ball", "version": 0})
    assert stale.status_code == 409 and stale.json()["error"]["current"] == 1
    c.post(url, json={"text": "the robot taps the blue ball", "version": 1})
    u = c.post("/api/teach/learners/kid/undo", json={"version": 2})
    assert u.status_code == 200 and u.json()["description"]["status"] == "undone"
    assert u.json()["learner"]["version"] == 3
    did = first.json()["description"]["id"]
    fixed = c.post(f"/api/teach/learners/kid/descriptions/{did}/correct",
                   json={"text": "the robot grasps the yellow ball", "version": 3})
    assert fixed.status_code == 200 and fixed.json()["description"]["text"] == "the robot grasps the yellow ball"
    assert [d.text for d in store.descriptions("kid")] == ["the robot grasps the yellow ball"]
    assert c.post("/api/teach/learners/kid/undo", json={"version": 3}).status_code == 409
    assert store.check_integrity() == []


def test_errors_and_limits(teach_client):
    c, store = teach_client
    c.post("/api/teach/learners", json={"name": "kid"})
    ids = _seed(store, "kid", _records(1, 2))
    url = f"/api/teach/learners/kid/experiences/{ids[0]}/describe"
    assert c.post(url, json={"text": "x" * 501, "version": 0}).status_code == 422
    assert c.post(url, content=b'{"text": "' + b"x" * 70000 + b'", "version": 0}',
                  headers={"content-type": "application/json"}).status_code == 413
    assert c.post(url, content=b"text", headers={"content-type": "text/plain"}).status_code == 415
    r = c.post("/api/teach/learners/kidd/experiences/1/describe", json={"text": "a ball", "version": 0})
    assert r.status_code == 404 and "did you mean 'kid'" in r.json()["error"]["message"]
    assert c.post("/api/teach/learners/kid/experiences/9/describe",
                  json={"text": "a ball", "version": 0}).status_code == 404
    assert c.get(f"/api/teach/learners/kid/experiences/{ids[0]}/media/clip").status_code == 404
    assert c.get(f"/api/teach/learners/kid/experiences/{ids[0]}/media/..%2Fetc").status_code == 404
    assert c.post("/api/teach/learners", json={"name": "../x"}).status_code == 422
    # No physics world in this app: acting is 503, not a crash.
    r = c.post("/api/teach/learners/kid/act", json={"objects": ["small yellow ball"]})
    assert r.status_code == 503 and r.json()["error"]["code"] == "physics_unavailable"
    page = c.get("/teach")
    assert page.status_code == 200 and "Say what happened" in page.text
    for f in ("teach.js", "teach.css"):
        assert c.get(f"/static/{f}").status_code == 200


@pytest.mark.parametrize("local_only", [True, False])
def test_token_and_read_only(registry, tmp_path, local_only):
    from fastapi.testclient import TestClient

    app, _ = make_app(registry, tmp_path / "t.sqlite", token="s3cret", local_only=local_only)
    with TestClient(app) as c:
        assert c.get("/api/teach").json()["policy"] == "token"
        assert c.post("/api/teach/learners", json={"name": "kid"}).status_code == 401
        bad = {"Authorization": "Bearer nope"}
        assert c.post("/api/teach/learners", json={"name": "kid"}, headers=bad).status_code == 401
        ok = {"Authorization": "Bearer s3cret"}
        assert c.post("/api/teach/learners", json={"name": "kid"}, headers=ok).status_code == 201
        assert c.get("/api/teach", headers=ok).json()["writable"] is True
    app, _ = make_app(registry, tmp_path / "r.sqlite", local_only=False)
    with TestClient(app) as c:
        info = c.get("/api/teach").json()
        assert info["policy"] == "read-only" and info["writable"] is False
        r = c.post("/api/teach/learners", json={"name": "kid"})
        assert r.status_code == 403 and r.json()["error"]["code"] == "read_only"
        assert c.get("/teach").status_code == 200


def test_learner_from_a_served_model_and_restart(registry, tmp_path):
    from fastapi.testclient import TestClient

    db = tmp_path / "m.sqlite"
    app, _ = make_app(registry, db)
    with TestClient(app) as c:
        r = c.post("/api/teach/learners", json={"name": "m", "origin": "model", "model": "demo"})
        assert r.status_code == 201 and r.json()["model"] == "teach:m"
        assert c.post("/api/models/teach:m/instruct", json={"objects": ["yellow small circle"],
                                                             "instruction": "grasp it"}).status_code == 200
    # A new app over the same database serves the learner's model from the start.
    app, _ = make_app(registry, db)
    with TestClient(app) as c:
        assert "teach:m" in [m["name"] for m in c.get("/api/models").json()]
