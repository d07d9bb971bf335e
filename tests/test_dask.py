"""Dask as the execution backend: a real LocalCluster of 2 workers gives the local results."""

from __future__ import annotations

import pytest

from langboot._dask import execution_backend
from langboot.evaluation.staged import staged_learning
from langboot.experiments.sweep import COLUMNS, sweep


@pytest.fixture(scope="module")
def data(corpus):
    return {"labeled": corpus.labeled, "recognized": corpus.recognized}, corpus.instructions


def test_staged_learning_and_sweep_on_dask_equal_local(data):
    sets, instructions = data
    kw = {"sizes": (100, 400), "repetitions": 2, "topologies": ("with_affordances", "without_affordances")}
    local = staged_learning(sets, instructions, seed=0, n_jobs=1, **kw)
    grid = {"structure_scores": ("bic", "k2"), "fan_ins": (1, 10), "sizes": (300,), "seeds": (0, 1)}
    table_local = sweep({"labeled": sets["labeled"]}, instructions, n_jobs=1, **grid)
    # Worker processes, as on a real cluster (tasks and results are pickled).
    with execution_backend(dask_workers=2) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        on_dask = staged_learning(sets, instructions, seed=0, n_jobs=-1, **kw)
        table_dask = sweep({"labeled": sets["labeled"]}, instructions, n_jobs=-1, **grid)
    assert on_dask.runs == local.runs
    assert len(local.runs) == 2 * 2 * 2 * 2
    assert table_dask.equals(table_local)
    assert tuple(table_local.columns) == COLUMNS and len(table_local) == 8


def test_sweep_at_full_size_is_the_paper_condition(data):
    """A sweep point with the paper's settings on all 1270 examples is Table VI's cell."""
    from langboot.bn import WordAffordanceModel
    from langboot.evaluation.accuracy import evaluate

    sets, instructions = data
    t = sweep({"labeled": sets["labeled"]}, instructions, n_jobs=1, fan_ins=(10, 1))
    ev = evaluate(WordAffordanceModel().fit(sets["labeled"]), instructions)
    full = t[t.max_fan_in == 10].iloc[0]
    assert full["size"] == 1270 and full["soft"] == ev.soft and full["hard"] == ev.hard
    assert full["arcs"] == 66  # the authors' data: 66 arcs (benchmarks/README.md)
    assert t[t.max_fan_in == 1].iloc[0]["word_arcs"] <= 49


def test_backend_options_are_checked():
    with pytest.raises(ValueError, match="not both"), execution_backend(scheduler="tcp://x:1", dask_workers=2):
        pass
    with pytest.raises(ValueError, match="dask_workers must be >= 1; got 0"), execution_backend(dask_workers=0):
        pass
    with execution_backend() as client:  # neither: local joblib
        assert client is None


def test_sweep_arguments_are_checked(data):
    sets, instructions = data
    with pytest.raises(ValueError, match="structure_scores of sweep takes bic, bdeu, k2; got 'aic'"):
        sweep(sets, instructions, structure_scores=("aic",))
    with pytest.raises(ValueError, match="training size 5000 is outside 1..1270"):
        sweep({"labeled": sets["labeled"]}, instructions, sizes=(5000,))
    with pytest.raises(ValueError, match="Prior must be"):
        sweep(sets, instructions, word_priors=("laplace",))
