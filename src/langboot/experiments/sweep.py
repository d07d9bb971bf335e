"""A sweep over learning settings: score, word prior, fan-in, training size, seed.

Every point of the grid is one independent task (learn on a sample of the training
size, score on the judged instructions), handed to joblib (:mod:`langboot._parallel`):
locally on worker processes, or on a Dask cluster inside
:func:`langboot._dask.execution_backend`. A point's training sample is drawn as in
staged learning (:func:`langboot.evaluation.staged.run_sample`, repetition 0), from
(seed, dataset, size) only, so the table is the same whichever backend and however many
workers run it. The result is one tidy table: one row per grid point.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass

from joblib import delayed

from langboot._parallel import check_n_jobs, run_tasks
from langboot.bn.model import WordAffordanceModel
from langboot.bn.priors import Prior
from langboot.bn.scores import SCORES
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.evaluation.accuracy import evaluate
from langboot.evaluation.staged import run_sample

#: Columns of the sweep table, in order.
COLUMNS = (
    "dataset", "structure_score", "word_prior", "max_fan_in", "with_affordances", "size", "seed",
    "soft", "hard", "impossible", "arcs", "word_arcs",
)


@dataclass(frozen=True)
class SweepPoint:
    """One point of the grid and its scores (one row of the table)."""

    dataset: str
    structure_score: str
    word_prior: str
    max_fan_in: int
    with_affordances: bool
    size: int
    seed: int
    soft: float
    hard: float
    impossible: int  # instructions whose evidence had probability 0
    arcs: int
    word_arcs: int  # arcs into word nodes


def _point(dataset: Dataset, name: str, instructions: Instructions, spec: tuple) -> SweepPoint:
    structure_score, prior_text, fan_in, with_aff, size, seed = spec
    rows = run_sample(seed, name, len(dataset), size, 0)
    model = WordAffordanceModel(
        with_affordances=with_aff, structure_score=structure_score, word_prior=Prior.parse(prior_text),
        max_fan_in=fan_in,
    ).fit(dataset.subset(rows))
    ev = evaluate(model, instructions)
    words = set(dataset.schema.word_names)
    arcs = sum(len(ps) for _, ps in model.structure_)
    word_arcs = sum(len(ps) for n, ps in model.structure_ if n in words)
    return SweepPoint(name, structure_score, prior_text, fan_in, with_aff, size, seed, ev.soft, ev.hard,
                      int(ev.impossible.sum()), arcs, word_arcs)


def sweep(
    datasets: Mapping[str, Dataset],
    instructions: Instructions,
    *,
    structure_scores: Sequence[str] = ("bic",),
    word_priors: Sequence[str] = ("ml",),
    fan_ins: Sequence[int] = (10,),
    sizes: Sequence[int] | None = None,
    seeds: Sequence[int] = (0,),
    with_affordances: Sequence[bool] = (True,),
    n_jobs: int | None = -1,
    progress: Callable[[int, int], None] | None = None,
):
    """Learn and score every point of the grid; one tidy table.

    Parameters
    ----------
    datasets : mapping name -> Dataset
    instructions : Instructions
    structure_scores : sequence of {"bic", "bdeu", "k2"}
        Structure scores (``structure_score``).
    word_priors : sequence of str
        Word CPT priors as :meth:`Prior.parse` reads them: ``"ml"`` (the paper),
        ``"dirichlet:0.5"``, ``"bdeu:1"``.
    fan_ins : sequence of int
        Fan-in limits (``max_fan_in``).
    sizes : sequence of int, optional
        Training sizes (default: each dataset's full size); each at most the dataset's.
    seeds : sequence of int
    with_affordances : sequence of bool
        Topologies (True: the paper's network; False: its baseline).
    n_jobs : int or None
        joblib's convention (:mod:`langboot._parallel`).
    progress : callable(done, total), optional

    Returns
    -------
    pandas.DataFrame
        One row per point, columns :data:`COLUMNS`, in grid order (datasets, structure
        scores, priors, fan-ins, topologies, sizes, seeds).
    """
    import pandas as pd

    n_jobs = check_n_jobs(n_jobs, "sweep")
    for s in structure_scores:
        if s not in SCORES:
            raise ValueError(f"the parameter structure_scores of sweep takes {', '.join(SCORES)}; got {s!r}")
    for p in word_priors:
        Prior.parse(p)  # raises with the bad text
    for f in fan_ins:
        if isinstance(f, bool) or not isinstance(f, int) or f < 0:
            raise ValueError(f"the parameter fan_ins of sweep takes non-negative ints; got {f!r}")
    if not datasets:
        raise ValueError("the parameter datasets of sweep must name at least one dataset")
    specs: list[tuple[str, tuple]] = []
    for name, ds in datasets.items():
        point_sizes = tuple(sizes) if sizes else (len(ds),)
        for size in point_sizes:
            if not 1 <= size <= len(ds):
                raise ValueError(f"training size {size} is outside 1..{len(ds)} (dataset {name!r})")
        for score, prior, fan, aff, size, seed in itertools.product(
            structure_scores, word_priors, fan_ins, with_affordances, point_sizes, seeds
        ):
            specs.append((name, (score, prior, int(fan), bool(aff), int(size), int(seed))))
    tasks = (delayed(_point)(datasets[name], name, instructions, spec) for name, spec in specs)
    rows = []
    for k, point in enumerate(run_tasks(tasks, n_jobs), start=1):
        rows.append(asdict(point))
        if progress:
            progress(k, len(specs))
    return pd.DataFrame(rows, columns=list(COLUMNS))
