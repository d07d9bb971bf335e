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
