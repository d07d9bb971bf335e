"""The limits are no global state: an override holds in its own thread or task, and in the
workers it is handed to, and nowhere else; the environment is read once."""

from __future__ import annotations

import asyncio
import json
import os
import subprocess
import sys
import threading
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import joblib
import pytest
from joblib import delayed

from langboot import limits
from langboot._parallel import Parallel, run_tasks, with_current_limits
from langboot.errors import LimitExceededError


def _table_limit(_: object = None) -> tuple[int, int]:
    return int(limits.get("max_table_size")), os.getpid()


def _table_limit_under(snapshot: limits.Limits) -> int:
    with limits.override(snapshot):
        return int(limits.get("max_table_size"))


def test_an_override_in_one_thread_does_not_change_another_threads_limits():
    default = limits.get("max_table_size")
    inside, entered, seen = threading.Event(), threading.Event(), {}

    def overriding() -> None:
        with limits.override(max_table_size=1234):
            seen["overriding"] = limits.get("max_table_size")
            entered.set()
            inside.wait(10)
        seen["overriding after"] = limits.get("max_table_size")

    def other() -> None:
        entered.wait(10)
        seen["other"] = limits.get("max_table_size")
        with pytest.raises(LimitExceededError):
            limits.check("max_table_size", default + 1, "a table")
        limits.check("max_table_size", 2000, "a table")  # over the other thread's 1234, within its own limit
        inside.set()

    threads = [threading.Thread(target=overriding), threading.Thread(target=other)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(20)
    assert seen == {"overriding": 1234, "other": default, "overriding after": default}
    assert "LANGBOOT_MAX_TABLE_SIZE" not in os.environ


def test_an_override_holds_in_its_asyncio_task_only():
    async def task(value: int | None) -> int:
        if value is None:
            await asyncio.sleep(0.01)
            return int(limits.get("max_nodes"))
        with limits.override(max_nodes=value):
            await asyncio.sleep(0.02)  # the other tasks run meanwhile
            return int(limits.get("max_nodes"))

    async def main() -> list[int]:
        return list(await asyncio.gather(task(7), task(None), task(9)))

    assert asyncio.run(main()) == [7, limits.DEFAULTS.max_nodes, 9]


def test_overrides_nest_and_validate():
    with limits.override(max_nodes=50) as outer:
        assert outer.max_nodes == 50 and limits.current() == outer
        with limits.override(max_cardinality=3) as inner:
            assert (inner.max_nodes, inner.max_cardinality) == (50, 3)
        assert limits.get("max_cardinality") == limits.DEFAULTS.max_cardinality
        with limits.override(limits.DEFAULTS, max_json_depth=5) as fresh:  # a snapshot replaces, then values
            assert fresh == limits.Limits(max_json_depth=5)
    assert limits.current() == limits.DEFAULTS
    with limits.override(max_table_size=1e3, max_audio_seconds=80) as typed:
        assert typed.max_table_size == 1000 and isinstance(typed.max_table_size, int)
        assert isinstance(typed.max_audio_seconds, float)
    for bad in ({"max_nodes": 0}, {"max_nodes": -1}, {"max_nodes": "5"}, {"max_nodes": True},
                {"max_nodes": float("nan")}, {"max_nodes": float("inf")}):
        with pytest.raises(ValueError, match="the limit max_nodes must be"), limits.override(**bad):
            pass
    with pytest.raises(ValueError, match="unknown limit 'max_everything'"), limits.override(max_everything=1):
        pass
    with pytest.raises(ValueError, match="takes a Limits snapshot"), limits.override({"max_nodes": 1}):
        pass


def test_a_worker_process_sees_the_parents_override_when_handed_explicitly():
    ctx = __import__("multiprocessing").get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=ctx) as pool, limits.override(max_table_size=4321):
        handed = pool.submit(_table_limit_under, limits.current()).result()
        not_handed = pool.submit(_table_limit).result()[0]
    assert handed == 4321
    assert not_handed == limits.DEFAULTS.max_table_size  # the override is not in the environment


@pytest.mark.parametrize("backend", ["loky", "threading"])
def test_parallel_tasks_run_under_the_callers_limits(backend):
    """run_tasks and langboot's Parallel hand the caller's limits to every worker."""
    with joblib.parallel_config(backend=backend), limits.override(max_table_size=999):
        out = list(run_tasks((delayed(_table_limit)(i) for i in range(4)), 2))
        direct = Parallel(n_jobs=2)(delayed(_table_limit)(i) for i in range(4))
        plain = joblib.Parallel(n_jobs=2)(with_current_limits(delayed(_table_limit)(i) for i in range(4)))
    assert {v for v, _ in out} == {v for v, _ in direct} == {v for v, _ in plain} == {999}
    if backend == "loky":
        assert os.getpid() not in {p for _, p in out + direct}
    # Outside the block the same (reused) workers are back at the defaults.
    again = list(run_tasks((delayed(_table_limit)(i) for i in range(4)), 2))
    assert {v for v, _ in again} == {limits.DEFAULTS.max_table_size}


def test_threads_given_the_context_see_the_override():
    import contextvars

    with limits.override(max_nodes=11), ThreadPoolExecutor(1) as pool:
        bare = pool.submit(limits.get, "max_nodes").result()
        handed = pool.submit(contextvars.copy_context().run, limits.get, "max_nodes").result()
    assert (bare, handed) == (limits.DEFAULTS.max_nodes, 11)


def test_the_environment_is_read_once_at_first_use():
    """A process's LANGBOOT_<NAME> holds for the process; changing the variable later does not."""
    code = ("import os, json; from langboot import limits\n"
            "first = limits.get('max_cardinality')\n"
            "os.environ['LANGBOOT_MAX_CARDINALITY'] = '9'\n"
            "print(json.dumps([first, limits.get('max_cardinality'), limits.from_environment().max_cardinality]))")
    env = {**os.environ, "LANGBOOT_MAX_CARDINALITY": "7", "PYTHONPATH": os.pathsep.join(sys.path)}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == [7, 7, 9]


def test_from_environment_reads_every_variable():
    env = {"LANGBOOT_MAX_CARDINALITY": "7", "LANGBOOT_MAX_AUDIO_SECONDS": "2.5", "LANGBOOT_MAX_NODES": " "}
    got = limits.from_environment(env)
    assert got == limits.Limits(max_cardinality=7, max_audio_seconds=2.5)
    assert limits.from_environment({}) == limits.DEFAULTS
    with pytest.raises(ValueError, match="LANGBOOT_MAX_NODES must be a number; got 'lots'"):
        limits.from_environment({"LANGBOOT_MAX_NODES": "lots"})
    with pytest.raises(ValueError, match="LANGBOOT_MAX_NODES must be positive; got '-3'"):
        limits.from_environment({"LANGBOOT_MAX_NODES": "-3"})
