"""The benchmark scripts still run (one small round each); their timings are not asserted."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"

pytest.importorskip("pgmpy")
pytest.importorskip("pyagrum")


@pytest.fixture
def bench_path(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    yield
    for name in ("first_runs", "run", "_common", "pipelines_pgmpy", "pipelines_pyagrum"):
        sys.modules.pop(name, None)


@pytest.mark.slow
def test_first_runs_times_each_position(shared_data, bench_path):
    import first_runs

    out = first_runs.measure(str(shared_data), rounds=1, runs=3)
    assert [p["run"] for p in out["positions"]] == [1, 2, 3]
    for p in out["positions"]:
        assert 0 < p["training_ms"] < p["training_and_evaluation_ms"]
    assert len(out["load_average_after"]) == 3


def test_closed_loop_takes_seed_lists_and_ranges_and_refuses_others(bench_path):
    import argparse

    import closed_loop

    assert closed_loop.seed_list("0,1,2") == [0, 1, 2]
    assert closed_loop.seed_list("3-5") == [3, 4, 5]
    assert closed_loop.seed_list("0-2, 9") == [0, 1, 2, 9]
    for bad in ("0-x", "", "a"):
        with pytest.raises(argparse.ArgumentTypeError):
            closed_loop.seed_list(bad)
    sys.modules.pop("closed_loop", None)
