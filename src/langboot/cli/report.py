"""CLI commands of the report part (registered on import): ``tables``, ``staged``, ``report``.

``langboot structure`` (in :mod:`langboot.cli.core`) prints the parent-set groups as
text; the same grouping draws the report's group figures.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated

import typer

from langboot.cli import app
from langboot.cli._common import console, err_console, handle_errors, print_json
from langboot.cli.sweep import DaskWorkersOpt, SchedulerOpt
from langboot.data import read_corpus

DataOpt = Annotated[
    Path, typer.Option("--data", help="A bayesian_net/ folder in the authors' layout (config/, data/).")
]
SeedOpt = Annotated[int, typer.Option("--seed", help="Seed of the staged-learning samples.")]
JobsOpt = Annotated[int, typer.Option("--jobs", "-j", help="Worker processes (-1 = all cores).")]
RepsOpt = Annotated[int, typer.Option("--repetitions", help="Random samples per training size (paper: 50).")]
WithoutOpt = Annotated[
    bool, typer.Option("--without-affordances", help="Also run staged learning without affordances.")
]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")]
ForceOpt = Annotated[
    bool, typer.Option("--force", help="Move an existing file or folder that langboot did not write aside "
                                       "(to NAME.orig) instead of refusing; nothing is ever deleted.")
]


@contextlib.contextmanager
def _progress_bar(enabled: bool) -> Iterator:
    """A rich progress bar on stderr; yields ``update(step, done, total)``."""
    if not enabled:
        yield None
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("{task.description:<24}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=err_console, transient=True,
    ) as bar:
        tasks: dict = {}

        def update(step: str, done: int, total: int) -> None:
            if step not in tasks:
                tasks[step] = bar.add_task(step, total=total)
            bar.update(tasks[step], completed=done, total=total)

        yield update


def _models(corpus):
    from langboot.bn import WordAffordanceModel

    names = ["labeled"] + (["recognized"] if corpus.recognized_name is not None else [])
    return {n: WordAffordanceModel().fit(corpus.get(n)) for n in names}


@app.command()
@handle_errors
def tables(
    data: DataOpt,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    fmt: Annotated[str, typer.Option("--format", help="text, markdown, html or latex.")] = "text",
) -> None:
    """The paper's Tables IV (action-object selection) and V (ASR rescoring), for the
    networks learned on labeled and on recognized descriptions."""
    from langboot.report import tables as T

    renderers = {"text": T.render_text, "markdown": T.render_markdown, "html": T.render_html,
                 "latex": T.render_latex}
    if fmt not in renderers:
        raise ValueError(f"--format must be one of {', '.join(renderers)}; got {fmt!r}")
    corpus = read_corpus(data)
    result = T.example_tables(_models(corpus))
    if json_out:
        print_json(result)
        return
    # Plain stdout: the renderings are meant to be redirected into a file.
    typer.echo(renderers[fmt](result), nl=False)


@app.command()
@handle_errors
def staged(
    data: DataOpt,
    output: Annotated[Path, typer.Option("--output", "-o", help="CSV file of the per-run numbers.")],
    seed: SeedOpt = 0,
    jobs: JobsOpt = -1,
    repetitions: RepsOpt = 50,
    without_affordances: WithoutOpt = False,
    sizes: Annotated[
        str | None, typer.Option(help="Comma-separated training sizes (default 100, 300, ..., all).")
    ] = None,
    plot: Annotated[Path | None, typer.Option(help="Also draw the box plots (.svg or .png).")] = None,
    quiet: QuietOpt = False,
    force: ForceOpt = False,
    scheduler: SchedulerOpt = None,
    dask_workers: DaskWorkersOpt = None,
) -> None:
    """Staged learning (METHOD §7): accuracy against the number of training examples."""
    from langboot.cli._outputs import output_file
    from langboot.cli.sweep import backend
    from langboot.evaluation.staged import staged_learning

    output_file(output, "staged-csv", inputs=[data], force=force)  # before the work (issue 9)
    corpus = read_corpus(data)
    if corpus.instructions is None:
        raise ValueError(f"{data}: no judged instructions (data/instructions_judgement.txt)")
    sets = {"labeled": corpus.labeled}
    if corpus.recognized_name is not None:
        sets["recognized"] = corpus.recognized
    size_list = None
    if sizes:
        try:
            size_list = [int(s) for s in sizes.split(",") if s.strip()]
        except ValueError:
            raise ValueError(f"--sizes must be comma-separated integers; got {sizes!r}") from None
    topologies = ("with_affordances", "without_affordances") if without_affordances else ("with_affordances",)
    t0 = time.perf_counter()
    ctx, n_jobs = backend(scheduler, dask_workers, jobs)
    with ctx, _progress_bar(not quiet) as update:
        result = staged_learning(
            sets, corpus.instructions, sizes=size_list, repetitions=repetitions, topologies=topologies,
            seed=seed, n_jobs=n_jobs,
            progress=None if update is None else (lambda d, t: update("staged learning", d, t)),
        )
    elapsed = time.perf_counter() - t0
    result.write_csv(output)
    if plot is not None:
        from langboot.report.figures import staged_boxplots

        fmt = plot.suffix.lstrip(".") or "svg"
        staged_boxplots(result, plot.with_suffix(""), formats=(fmt,))
    from rich.table import Table

    t = Table(title=f"Staged learning: median accuracy over {repetitions} samples (seed {seed})")
    for col in ("data", "topology", "size", "soft", "hard"):
        t.add_column(col, justify="right" if col in ("size", "soft", "hard") else "left")
    for r in result.summary():
        t.add_row(r["dataset"], r["topology"].replace("_", " "), str(r["size"]),
                  f"{r['soft']['median']:.3f}", f"{r['hard']['median']:.3f}")
    console.print(t)
    console.print(f"{len(result.runs)} trainings in {elapsed:.1f} s -> {output}")


@app.command()
@handle_errors
def report(
    data: DataOpt,
    output: Annotated[Path, typer.Option("--output", "-o", help="Report folder (index.html inside).")],
    seed: SeedOpt = 0,
    jobs: JobsOpt = -1,
    repetitions: RepsOpt = 50,
    without_affordances: WithoutOpt = False,
    quiet: QuietOpt = False,
    force: ForceOpt = False,
) -> None:
    """Write the results report: structures, example tables, accuracy, staged learning, statistics.

    OUTPUT must be a new or empty folder or an earlier report; it is replaced in one
    atomic step when the report is complete.
    """
    from langboot.cli._outputs import output_folder
    from langboot.report import write_report

    output_folder(output, "report", inputs=[data], force=force)  # fails before the work (issue 9)
    corpus = read_corpus(data)
    t0 = time.perf_counter()
    with _progress_bar(not quiet) as update:
        index = write_report(corpus, output, seed=seed, n_jobs=jobs, repetitions=repetitions,
                             progress=update, without_affordances_staged=without_affordances, force=force)
    console.print(f"report written in {time.perf_counter() - t0:.1f} s: {index}")
