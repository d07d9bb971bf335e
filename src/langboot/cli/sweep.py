"""CLI command ``sweep`` (registered on import), and the Dask options shared by the
commands that run parallel work (``sweep``, ``staged``, ``speech build``)."""

import time
from pathlib import Path
from typing import Annotated

import typer

from langboot.cli import app
from langboot.cli._common import console, err_console, handle_errors

SchedulerOpt = Annotated[
    str | None,
    typer.Option("--scheduler", help="Run the work on the Dask scheduler at this address (tcp://host:8786)."),
]
DaskWorkersOpt = Annotated[
    int | None,
    typer.Option("--dask-workers", help="Run the work on a local Dask cluster of N worker processes."),
]


def backend(scheduler: str | None, dask_workers: int | None, jobs: int) -> tuple[object, int]:
    """The execution backend context for the options, and the n_jobs to use inside it."""
    from langboot._dask import execution_backend

    ctx = execution_backend(scheduler=scheduler, dask_workers=dask_workers)
    # On Dask, joblib's n_jobs=-1 means every worker of the cluster.
    return ctx, (-1 if scheduler is not None or dask_workers is not None else jobs)


def _ints(text: str, what: str) -> list[int]:
    try:
        return [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ValueError(f"{what} must be comma-separated integers; got {text!r}") from None


def _words(text: str) -> list[str]:
    return [s.strip() for s in text.split(",") if s.strip()]


@app.command()
@handle_errors
def sweep(
    data: Annotated[Path, typer.Option("--data", help="A bayesian_net/ folder in the authors' layout.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="The table: .csv or .json (by suffix).")],
    structure_score: Annotated[
        str, typer.Option("--score", help="Structure scores, comma separated (bic, bdeu, k2).")
    ] = "bic",
    word_prior: Annotated[
        str, typer.Option("--word-prior", help="Word CPT priors, comma separated (ml, dirichlet:A, bdeu:ESS).")
    ] = "ml",
    fan_in: Annotated[str, typer.Option("--fan-in", help="Fan-in limits, comma separated.")] = "10",
    sizes: Annotated[
        str | None, typer.Option("--sizes", help="Training sizes, comma separated (default: all).")
    ] = None,
    seeds: Annotated[str, typer.Option("--seeds", help="Seeds of the training samples, comma separated.")] = "0",
    without_affordances: Annotated[
        bool, typer.Option("--without-affordances", help="Also sweep the baseline network (no affordance arcs).")
    ] = False,
    datasets: Annotated[
        str, typer.Option("--datasets", help="labeled, recognized or both (comma separated).")
    ] = "labeled",
    jobs: Annotated[int, typer.Option("--jobs", "-j", help="Local worker processes (-1 = all cores).")] = -1,
    scheduler: SchedulerOpt = None,
    dask_workers: DaskWorkersOpt = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
) -> None:
    """A grid over structure score, word prior, fan-in, training size and seed: one tidy table (CSV/JSON)."""
    from langboot._io import write_text_atomic
    from langboot.data import read_corpus
    from langboot.experiments.sweep import sweep as run_sweep

    if output.suffix.lower() not in (".csv", ".json"):
        raise ValueError(f"--output must end in .csv or .json; got {output}")
    from langboot.cli._outputs import output_file

    output_file(output, "sweep", inputs=[data])  # a bad path fails now, not after the work
    corpus = read_corpus(data)
    if corpus.instructions is None:
        raise ValueError(f"{data}: no judged instructions (data/instructions_judgement.txt)")
    sets = {}
    for name in _words(datasets):
        if name not in ("labeled", "recognized"):
            raise ValueError(f"--datasets takes labeled and recognized; got {name!r}")
        sets[name] = corpus.get(name)
    ctx, n_jobs = backend(scheduler, dask_workers, jobs)
    t0 = time.perf_counter()
    with ctx:
        if quiet:
            table = _run(run_sweep, sets, corpus, structure_score, word_prior, fan_in, sizes, seeds,
                         without_affordances, n_jobs, None)
        else:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            with Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                          console=err_console, transient=True) as bar:
                task = bar.add_task("sweep", total=None)
                table = _run(run_sweep, sets, corpus, structure_score, word_prior, fan_in, sizes, seeds,
                             without_affordances, n_jobs, lambda d, t: bar.update(task, completed=d, total=t))
    elapsed = time.perf_counter() - t0
    if output.suffix.lower() == ".csv":
        write_text_atomic(output, table.to_csv(index=False, float_format="%.17g"))
    else:
        write_text_atomic(output, table.to_json(orient="records", double_precision=15, indent=1) + "\n")
    console.print(table.to_string(index=False, float_format=lambda x: f"{x:.4f}"), soft_wrap=True)
    where = (f"Dask scheduler {scheduler}" if scheduler else f"{dask_workers} local Dask workers"
             if dask_workers else f"joblib, n_jobs={jobs}")
    console.print(f"{len(table)} points in {elapsed:.1f} s ({where}) -> {output}", soft_wrap=True)


def _run(fn, sets, corpus, structure_score, word_prior, fan_in, sizes, seeds, without_affordances, n_jobs,
         progress):
    return fn(
        sets, corpus.instructions, structure_scores=_words(structure_score), word_priors=_words(word_prior),
        fan_ins=_ints(fan_in, "--fan-in"), sizes=_ints(sizes, "--sizes") if sizes else None,
        seeds=_ints(seeds, "--seeds"), with_affordances=(True, False) if without_affordances else (True,),
        n_jobs=n_jobs, progress=progress,
    )
