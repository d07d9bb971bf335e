"""Teach mode under a real ``langboot serve`` subprocess: nothing acknowledged is lost.

* ``kill -9`` of the server while descriptions are being written: every description the
  server acknowledged is in the database afterwards, and the store's integrity check
  passes; a retry of the unacknowledged one with its request id stores it once.
* Two HTTP clients teaching one learner at once, N descriptions each, retrying on 409
  with the version they read again: exactly 2N descriptions are stored.
"""

from __future__ import annotations

import os
import signal
import subprocess
import threading

import httpx
import pytest

from tests.service.live import start_serve

pytest.importorskip("sqlalchemy")
pytestmark = pytest.mark.slow

TEXTS = ("the robot taps the ball and the ball rolls", "the robot grasps the big box and the box rises",
         "the robot touches the yellow ball and the ball is still")


def _start(db, model_file, log) -> tuple[subprocess.Popen, str]:
    return start_serve(["--model", f"demo={model_file}", "--scene", "svg", "--database", str(db)], log,
                       probe="/api/teach", timeout=60)


@pytest.fixture
def prepared(registry, tmp_path):
    """A database with learner ``kid`` and 3 experiences, and a model file to serve."""
    from langboot.store import TeachStore
    from langboot.world.simulator import simulate

    model_file = tmp_path / "demo.json"
    registry["demo"].model.save(model_file)
    db = tmp_path / "teach.sqlite"
    store = TeachStore.open(str(db))
    store.create_learner("kid", origin="empty")
    data = simulate(3, seed=0).dataset()
    for row in data.records():
        r = dict(zip(data.schema.names, row, strict=True))
        store.add_experience("kid", action=r["Action"], object=f"{r['Size']} {r['Color']} {r['Shape']}", record=r)
    store.close()
    return db, model_file, tmp_path / "serve.log"


def _describe(url: str, client: httpx.Client, k: int, rid: str, version: int) -> httpx.Response:
    return client.post(f"{url}/api/teach/learners/kid/experiences/{1 + k % 3}/describe",
                       json={"text": TEXTS[k % 3], "version": version, "request_id": rid}, timeout=30)


def test_kill_9_during_writes_loses_no_acknowledged_description(prepared):
    from langboot.store import TeachStore

    db, model_file, log = prepared
    proc, url = _start(db, model_file, log)
    acked: list[str] = []
    pending: list[str] = []
    try:
        with httpx.Client() as client:
            version = 0
            for k in range(1000):
                rid = f"w{k}"
                pending.append(rid)
                if k == 12:  # the server dies while this write is under way
                    threading.Timer(0.005, os.kill, (proc.pid, signal.SIGKILL)).start()
                try:
                    r = _describe(url, client, k, rid, version)
                except httpx.TransportError:
                    break
                assert r.status_code == 200, r.text
                acked.append(rid)
                pending.remove(rid)
                version = r.json()["learner"]["version"]
    finally:
        proc.kill()
        proc.wait(timeout=30)
    assert len(acked) >= 12 and len(pending) == 1
    store = TeachStore.open(str(db))
    try:
        stored = {d.request_id for d in store.descriptions("kid")}
        assert set(acked) <= stored
        assert store.check_integrity() == []
        assert store.learner("kid").version == len(stored)
    finally:
        store.close()
    # After a restart the unacknowledged write is retried with its request id: stored once.
    proc, url = _start(db, model_file, log)
    try:
        with httpx.Client() as client:
            version = client.get(f"{url}/api/teach/learners/kid").json()["version"]
            r = _describe(url, client, 12, pending[0], version)
            assert r.status_code in (200, 409), r.text
            if r.status_code == 409:  # it was stored before the kill but not acknowledged
                assert pending[0] in stored
            info = client.get(f"{url}/api/teach/learners/kid").json()
            assert info["n_descriptions"] == len(acked) + 1
            assert info["model"] == "teach:kid"  # the model is served again after the restart
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def test_two_clients_store_exactly_2n(prepared):
    from langboot.store import TeachStore

    db, model_file, log = prepared
    n = 15
    proc, url = _start(db, model_file, log)
    conflicts = [0, 0]
    errors: list[str] = []

    def teach(who: int) -> None:
        with httpx.Client() as client:
            for k in range(n):
                rid = f"c{who}-{k}"
                for _ in range(100):
                    version = client.get(f"{url}/api/teach/learners/kid").json()["version"]
                    r = _describe(url, client, k + who, rid, version)
                    if r.status_code == 200:
                        break
                    if r.status_code != 409:
                        errors.append(r.text)
                        return
                    conflicts[who] += 1
                else:
                    errors.append(f"{rid}: 100 conflicts")

    try:
        threads = [threading.Thread(target=teach, args=(w,)) for w in (0, 1)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=120)
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    assert errors == []
    store = TeachStore.open(str(db))
    try:
        ds = store.descriptions("kid")
        assert len(ds) == 2 * n
        assert sorted(d.request_id for d in ds) == sorted(f"c{w}-{k}" for w in (0, 1) for k in range(n))
        assert store.learner("kid").version == 2 * n
        assert store.check_integrity() == []
    finally:
        store.close()
