"""Losing nothing: kill -9 during writes, and two writers on one learner (SQLite and PostgreSQL)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from langboot.store import TeachStore
from tests.store.conftest import RECORD

ROOT = Path(__file__).resolve().parents[2]


def _writer(url: str, tag: str, n: int, mode: str = "plain", start: Path | None = None) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(ROOT)])}
    args = [sys.executable, "-m", "tests.store._writer", url, "alice", tag, str(n), mode]
    return subprocess.Popen(args + ([str(start)] if start else []), stdout=subprocess.PIPE, text=True, env=env,
                            cwd=ROOT)


def _learner(url: str, n_experiences: int = 4) -> None:
    with TeachStore.open(url) as s:
        s.create_learner("alice", origin="empty")
        for i in range(n_experiences):
            s.add_experience("alice", action="grasp", object=f"box {i}", record=RECORD)


def _acks(lines) -> dict[int, str]:
    return {int(f[1]): f[2] for f in (line.split() for line in lines) if f and f[0] == "ack"}


@pytest.mark.slow
def test_kill_9_loses_no_acknowledged_description(store_url):
    """A writer is killed with SIGKILL at random moments; everything it acknowledged is there."""
    _learner(store_url)
    rng = np.random.default_rng(20)
    acked: dict[int, str] = {}
    for run in range(3):
        p = _writer(store_url, f"run{run}", 100_000)
        assert p.stdout.readline().strip() == "ready"
        wait = int(rng.integers(5, 60))  # acknowledgements to wait for, then a random moment
        lines = [p.stdout.readline() for _ in range(wait)]
        time.sleep(float(rng.uniform(0, 0.02)))
        p.send_signal(signal.SIGKILL)
        rest, _ = p.communicate()  # acknowledged before the kill, still in the pipe
        assert p.returncode == -signal.SIGKILL, "killed mid-run, not finished"
        got = _acks(lines + rest.splitlines())
        assert len(got) >= wait
        assert not set(got) & set(acked)
        acked.update(got)
    with TeachStore.open(store_url) as s:
        assert s.check_integrity() == []
        stored = {d.id: d.request_id for d in s.descriptions("alice")}
        assert {i: stored.get(i) for i in acked} == acked  # every acknowledged one, with its request
        learner = s.learner("alice")
        # a write that committed but was killed before it printed its id is there too: never more
        assert learner.version == len(stored) == len(s.writes("alice")) >= len(acked)
        assert [d.version for d in s.descriptions("alice")] == list(range(1, learner.version + 1))


def _run_two(url: str, n: int, mode: str, tmp_path: Path) -> list[str]:
    start = tmp_path / f"go-{mode}"
    ps = [_writer(url, f"{mode}-{k}", n, mode, start) for k in range(2)]
    for p in ps:
        assert p.stdout.readline().strip() == "ready"
    start.touch()  # both start writing at once
    outs = [p.communicate(timeout=120)[0] for p in ps]
    assert [p.returncode for p in ps] == [0, 0]
    return outs


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["plain", "versioned"])
def test_two_writers_store_exactly_2n(store_url, mode, tmp_path):
    n = 40
    _learner(store_url)
    outs = _run_two(store_url, n, mode, tmp_path)
    with TeachStore.open(store_url) as s:
        descs = s.descriptions("alice")
        assert len(descs) == 2 * n
        assert sorted(d.request_id for d in descs) == sorted(f"{mode}-{k}-{i}" for k in range(2) for i in range(n))
        assert sorted(d.version for d in descs) == list(range(1, 2 * n + 1))
        assert s.learner("alice").version == 2 * n and s.check_integrity() == []
    acked = [_acks(o.splitlines()) for o in outs]
    assert sum(map(len, acked)) == 2 * n and not set(acked[0]) & set(acked[1])
    if mode == "versioned":
        # each writer's stale attempts were refused, never stored: versions stay 1..2N above
        stale = [int(line.split()[1]) for o in outs for line in o.splitlines() if line.startswith("stale")]
        assert len(stale) == 2


def test_a_stale_write_is_refused_not_lost(store_url):
    """Two handles read version 0; the second write with that version gets StaleVersionError."""
    from langboot.store import StaleVersionError

    _learner(store_url)
    with TeachStore.open(store_url) as a, TeachStore.open(store_url) as b:
        seen_a, seen_b = a.learner("alice").version, b.learner("alice").version
        a.add_description("alice", 1, text="first", expected_version=seen_a)
        with pytest.raises(StaleVersionError) as err:
            b.add_description("alice", 1, text="second", expected_version=seen_b)
        b.add_description("alice", 1, text="second", expected_version=err.value.current)
        assert [d.text for d in a.descriptions("alice")] == ["first", "second"]
