"""The package's one n_jobs convention (langboot._parallel, joblib's)."""

from __future__ import annotations

import os
import threading
import time

import joblib
import pytest
from joblib import delayed

from langboot._parallel import check_n_jobs, effective_workers, run_tasks


def _square_and_pid(x: int) -> tuple[int, int]:
    return x * x, os.getpid()


def test_n_jobs_convention():
    assert check_n_jobs(1, "f") == 1 and check_n_jobs(-1, "f") == -1 and check_n_jobs(None, "f") is None
    assert effective_workers(-1) == (os.cpu_count() or 1)
    assert effective_workers(1) == 1
    assert effective_workers(None) == 1  # outside parallel_config: this process
    with joblib.parallel_config(n_jobs=3):
        assert effective_workers(None) == 3
    for bad in (0, 2.0, False, "1"):
        with pytest.raises(ValueError, match=r"the parameter n_jobs of f must be a non-zero int \(-1 = all cores\)"):
            check_n_jobs(bad, "f")


@pytest.mark.parametrize("n_jobs", [1, 2, -1])
def test_results_come_in_task_order_for_any_number_of_workers(n_jobs):
    out = list(run_tasks((delayed(_square_and_pid)(x) for x in range(40)), n_jobs))
    assert [v for v, _ in out] == [x * x for x in range(40)]
    pids = {p for _, p in out}
    assert (pids == {os.getpid()}) == (n_jobs == 1)  # more than one worker: worker processes


def test_the_callers_backend_is_used():
    with joblib.parallel_config(backend="threading", n_jobs=2):
        out = list(run_tasks((delayed(_square_and_pid)(x) for x in range(10)), None))
    assert out == [(x * x, os.getpid()) for x in range(10)]  # threads of this process
    # a backend that cannot stream results (multiprocessing) gives them all, in order
    with joblib.parallel_config(backend="multiprocessing", n_jobs=2):
        out = list(run_tasks((delayed(_square_and_pid)(x) for x in range(10)), None))
    assert [v for v, _ in out] == [x * x for x in range(10)] and os.getpid() not in {p for _, p in out}


def test_prefer_threads_is_only_a_hint():
    out = list(run_tasks((delayed(_square_and_pid)(x) for x in range(4)), 2, prefer="threads"))
    assert {p for _, p in out} == {os.getpid()}
    with joblib.parallel_config(backend="loky"):
        out = list(run_tasks((delayed(_square_and_pid)(x) for x in range(4)), 2, prefer="threads"))
    assert os.getpid() not in {p for _, p in out}


def test_a_signal_whose_clean_up_fails_still_ends_as_the_signal(monkeypatch):
    """SIGTERM caught loky starting an executor; its shutdown then raised RuntimeError,
    and the CLI exited 1 with a traceback instead of 143 (seen in CI)."""
    import os
    import signal

    from langboot._process import Terminated, terminate_on_sigterm

    assert threading.current_thread() is threading.main_thread()  # or SIGTERM kills pytest
    killed: list[int] = []  # kill_children would stop this test process's own workers
    monkeypatch.setattr("langboot._process.kill_children", lambda: killed.append(1))
    with pytest.raises(Terminated) as info, terminate_on_sigterm():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        finally:
            raise RuntimeError("cannot join thread before it is started")
    assert info.value.code == 128 + signal.SIGTERM
    assert isinstance(info.value.__cause__, RuntimeError)
    assert killed == [1]

    # and a signal whose exception was swallowed on the way out still ends the process
    with pytest.raises(Terminated), terminate_on_sigterm():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        except SystemExit:
            pass
    assert killed == [1, 1]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_a_worker_started_for_a_parent_already_gone_exits(tmp_path):
    import subprocess
    import sys

    code = ("import os; os.environ['LANGBOOT_PARENT_PID'] = '999999999'\n"
            "from langboot._process import watch_parent_from_start; watch_parent_from_start()\n"
            "print('survived')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 143 and "survived" not in r.stdout
    ok = subprocess.run([sys.executable, "-c", code.replace("'999999999'", "str(os.getppid())")],
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0 and "survived" in ok.stdout
