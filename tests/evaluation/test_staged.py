"""Staged learning (METHOD §7): reproducibility, parallel = serial, the paper's sizes."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.bn import WordAffordanceModel
from langboot.evaluation import evaluate
from langboot.evaluation.staged import (
    PAPER_SIZES,
    default_sizes,
    read_staged_csv,
    run_sample,
    staged_learning,
)


@pytest.fixture(scope="module")
def sets(corpus):
    return {"labeled": corpus.labeled, "recognized": corpus.recognized}


def test_default_sizes_are_the_papers():
    assert default_sizes(1270) == PAPER_SIZES == (100, 300, 500, 700, 900, 1100, 1270)
    assert default_sizes(254) == (100, 254)
    assert default_sizes(50) == (50,)


def test_run_sample_depends_only_on_its_key():
    a = run_sample(7, "labeled", 1270, 300, 4)
    assert np.array_equal(a, run_sample(7, "labeled", 1270, 300, 4))
    assert len(np.unique(a)) == 300 and a.min() >= 0 and a.max() < 1270  # without replacement
    assert not np.array_equal(a, run_sample(8, "labeled", 1270, 300, 4))
    assert not np.array_equal(a, run_sample(7, "recognized", 1270, 300, 4))
    assert not np.array_equal(a, run_sample(7, "labeled", 1270, 300, 5))
    assert sorted(run_sample(0, "labeled", 1270, 1270, 0)) == list(range(1270))


def test_one_and_two_workers_give_identical_numbers(sets, corpus):
    kw = dict(sizes=(60, 200), repetitions=3, topologies=("with_affordances", "without_affordances"), seed=11)
    serial = staged_learning(sets, corpus.instructions, n_jobs=1, **kw)
    parallel = staged_learning(sets, corpus.instructions, n_jobs=2, **kw)
    assert serial.runs == parallel.runs  # exact float equality, same order
    assert serial.to_csv() == parallel.to_csv()
    assert len(serial.runs) == 2 * 2 * 2 * 3
    other = staged_learning(sets, corpus.instructions, n_jobs=1, **{**kw, "seed": 12})
    assert other.runs != serial.runs


def test_a_run_is_the_model_learned_on_its_sample(sets, corpus):
    res = staged_learning({"recognized": sets["recognized"]}, corpus.instructions, sizes=(150,), repetitions=2,
                          seed=3, n_jobs=1)
    for run in res.runs:
        rows = run_sample(3, "recognized", 1270, 150, run.repetition)
        ev = evaluate(WordAffordanceModel().fit(sets["recognized"].subset(rows)), corpus.instructions)
        assert (run.soft, run.hard, run.impossible) == (ev.soft, ev.hard, int(ev.impossible.sum()))


def test_progress_and_csv_round_trip(sets, corpus, tmp_path):
    seen = []
    res = staged_learning({"labeled": sets["labeled"]}, corpus.instructions, sizes=(80,), repetitions=4, n_jobs=1,
                          progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (4, 4) and all(t == 4 for _, t in seen)
    res.write_csv(tmp_path / "runs.csv")
    assert tuple(read_staged_csv(tmp_path / "runs.csv")) == res.runs
    header = (tmp_path / "runs.csv").read_text().splitlines()[0]
    assert header == "dataset,topology,size,repetition,soft,hard,impossible"
    summ = res.summary()
    assert summ[0]["size"] == 80 and summ[0]["soft"]["median"] == pytest.approx(np.median(res.scores(
        "labeled", "with_affordances", 80)))


def test_invalid_parameters(sets, corpus):
    with pytest.raises(ValueError, match="sizes of staged_learning must lie in 1..1270"):
        staged_learning(sets, corpus.instructions, sizes=(2000,), repetitions=1)
    with pytest.raises(ValueError, match="repetitions of staged_learning must be a positive int"):
        staged_learning(sets, corpus.instructions, repetitions=0)
    with pytest.raises(ValueError, match="topologies of staged_learning"):
        staged_learning(sets, corpus.instructions, topologies=("none",))
    for bad in (0, 1.5, True, "2"):
        with pytest.raises(ValueError, match=r"n_jobs of staged_learning must be a non-zero int \(-1 = all cores\)"):
            staged_learning(sets, corpus.instructions, sizes=(10,), repetitions=1, n_jobs=bad)


@pytest.mark.slow
def test_more_data_helps_on_average(sets, corpus):
    res = staged_learning(sets, corpus.instructions, sizes=(100, 1270), repetitions=5, n_jobs=2)
    for d in sets:
        assert res.scores(d, "with_affordances", 100).mean() < res.scores(d, "with_affordances", 1270).mean()
    # with all 1270 examples every repetition is the full-data model of the accuracy table
    full = res.scores("labeled", "with_affordances", 1270)
    assert np.allclose(full, evaluate(WordAffordanceModel().fit(sets["labeled"]), corpus.instructions).soft)


@pytest.mark.parametrize("backend", ["threading", "multiprocessing"])
def test_a_backend_chosen_by_the_caller_gives_the_same_numbers(sets, corpus, backend):
    # joblib.parallel_config(backend=...) is honoured (a Dask backend plugs in the same
    # way); n_jobs=None takes the caller's n_jobs too. The multiprocessing backend ships
    # tasks with plain pickle: every task is a module-level function on picklable data.
    import joblib

    kw = dict(sizes=(60,), repetitions=3, topologies=("with_affordances", "without_affordances"), seed=5)
    serial = staged_learning(sets, corpus.instructions, n_jobs=1, **kw)
    with joblib.parallel_config(backend=backend, n_jobs=2):
        other = staged_learning(sets, corpus.instructions, n_jobs=None, **kw)
    assert other.runs == serial.runs
    # threads run in this process; the multiprocessing backend's workers are other processes
    assert (set(other.worker_cpu_s) == set(serial.worker_cpu_s)) == (backend == "threading")


def test_a_failing_worker_is_reported(sets, corpus):
    # an invalid model parameter fails inside the worker processes and in this one
    with pytest.raises(ValueError, match="structure_score of WordAffordanceModel"):
        staged_learning(sets, corpus.instructions, sizes=(50,), repetitions=8, n_jobs=2, structure_score="nope")


def test_seed_0_runs_are_the_numbers_recorded_before_joblib(sets, corpus):
    """tests/golden/before_refactor.json ``staged_seed0_r3`` was recorded with the
    hand-written scheduler (before staged learning moved to joblib): every run, bit for bit."""
    import json
    from pathlib import Path

    golden = json.loads((Path(__file__).parents[1] / "golden" / "before_refactor.json").read_text())
    res = staged_learning(sets, corpus.instructions, repetitions=3, seed=0, n_jobs=2,
                          topologies=("with_affordances", "without_affordances"))
    got = [dict(r.__dict__) for r in res.runs]
    key = lambda r: (r["dataset"], r["topology"], r["size"], r["repetition"])  # noqa: E731
    assert sorted(got, key=key) == sorted(golden["staged_seed0_r3"], key=key)
