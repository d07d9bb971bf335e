"""The package's one n_jobs convention (langboot._parallel, joblib's)."""

from __future__ import annotations

import os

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
