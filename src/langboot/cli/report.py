"""CLI commands of the report part (registered on import): ``tables``, ``staged``, ``report``."""

import enum
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer

from langboot.cli import app
from langboot.cli._common import (
    DEFAULT_JOBS,
    DataOpt,
    ForceOpt,
    JobsOpt,
    JsonOpt,
    OutputOpt,
    SeedOpt,
    console,
    emit_json,
    handle_errors,
    n_jobs,
    progress_bar,
    recording,
)
from langboot.cli.sweep import DaskWorkersOpt, SchedulerOpt

RepsOpt = Annotated[int, typer.Option("--repetitions", min=1, help="Random samples per training size (paper: 50).")]
BaselineOpt = Annotated[
    bool, typer.Option("--baseline/--no-baseline",
                       help="Also run staged learning without affordances (the paper's baseline; twice the time).")
]


class Format(enum.StrEnum):
    """Output formats of ``langboot tables``."""
    text = "text"
    markdown = "markdown"
    html = "html"
    latex = "latex"


@app.command()
@handle_errors
def tables(
    data: DataOpt,
    json_out: JsonOpt = False,
    fmt: Annotated[Format, typer.Option("--format", help="How to print the tables.")] = Format.text,
    output: OutputOpt = None,
) -> None:
    """The paper's Tables IV (action-object selection) and V (ASR rescoring), for the
    networks learned on labeled and on recognized descriptions."""
    from langboot.bn import WordAffordanceModel
    from langboot.data import read_corpus
    from langboot.experiments.conditions import corpus_datasets
    from langboot.experiments.examples import example_tables

    corpus = read_corpus(data)
    result = example_tables({n: WordAffordanceModel().fit(ds) for n, ds in corpus_datasets(corpus).items()})
    if json_out:
        from langboot.experiments.paper import beside_paper, compare_table4, compare_table5

        emit_json("tables", result, output, paper=beside_paper(compare_table4(result) + compare_table5(result)))
        return
    from langboot.report import tables as T

    renderers = {Format.text: T.render_text, Format.markdown: T.render_markdown, Format.html: T.render_html,
                 Format.latex: T.render_latex}
    text = renderers[fmt](result)
    if output is not None:
        from langboot._io import is_stdout, write_text_atomic
        from langboot.cli._outputs import PRINTED_TAG

        if not is_stdout(output):
            write_text_atomic(output, text, tag=PRINTED_TAG)
    # Plain stdout: the renderings are meant to be redirected into a file.
    typer.echo(text, nl=False)


@dataclass(frozen=True)
class StagedSummary:
    """What ``langboot staged`` did (its ``--json`` result): the runs as CSV and their summary."""
    csv: str
    n_runs: int
    seed: int
    repetitions: int
    seconds: float
    summary: object  # pandas frame: median, quartiles, mean per (dataset, topology, size)


@app.command()
@handle_errors
def staged(
    data: DataOpt,
    output: Annotated[Path, typer.Option("--output", "-o", help="CSV file of the per-run numbers.")],
    seed: SeedOpt = 0,
    jobs: JobsOpt = DEFAULT_JOBS,
    repetitions: RepsOpt = 50,
    baseline: BaselineOpt = False,
    sizes: Annotated[
        str | None, typer.Option(help="Comma-separated training sizes (default 100, 300, ..., all).")
    ] = None,
    plot: Annotated[Path | None, typer.Option(help="Also draw the box plots (.svg or .png).")] = None,
    force: ForceOpt = False,
    scheduler: SchedulerOpt = None,
    dask_workers: DaskWorkersOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Staged learning (docs/method.md#staged): accuracy against the number of training examples."""
    from langboot.cli._outputs import output_file, output_suffix
    from langboot.cli.sweep import backend
    from langboot.data import read_corpus
    from langboot.data.conditions import Topology
    from langboot.evaluation.staged import staged_learning
    from langboot.experiments.conditions import corpus_datasets
    from langboot.experiments.report import staged_frame

    output_file(output, "staged-csv", inputs=[data], force=force)  # a bad path fails now, not after the work
    if plot is not None:  # the figure's file is checked like any output
        output_suffix(plot, (".svg", ".png", ".pdf"), "--plot")
        output_file(plot, "figure", inputs=[data, output], force=force, option="--plot")
    corpus = read_corpus(data)
    if corpus.instructions is None:
        raise ValueError(f"{data}: no judged instructions (data/instructions_judgement.txt)")
    size_list = None
    if sizes:
        try:
            size_list = [int(s) for s in sizes.split(",") if s.strip()]
        except ValueError:
            raise ValueError(f"--sizes must be comma-separated integers; got {sizes!r}") from None
    topologies = tuple(t.value for t in Topology) if baseline else (Topology.WITH_AFFORDANCES.value,)
    t0 = time.perf_counter()
    ctx, workers = backend(scheduler, dask_workers, n_jobs(jobs))
    with ctx, progress_bar() as update:
        result = staged_learning(
            corpus_datasets(corpus), corpus.instructions, sizes=size_list, repetitions=repetitions,
            topologies=topologies, seed=seed, n_jobs=workers,
            progress=lambda d, t: update("staged learning", d, t),
        )
    elapsed = time.perf_counter() - t0
    result.write_csv(output)
    if plot is not None:
        from langboot.report.figures import staged_boxplots

        fmt = plot.suffix.lstrip(".") or "svg"
        staged_boxplots(result, plot.with_suffix(""), formats=(fmt,))
    summary = staged_frame(result)
    if json_out:
        emit_json("staged", StagedSummary(str(output), len(result.runs), seed, repetitions, elapsed, summary))
        return
    from rich.table import Table

    t = Table(title=f"Staged learning: median accuracy over {repetitions} samples (seed {seed})")
    for col in ("data", "topology", "size", "soft", "hard"):
        t.add_column(col, justify="right" if col in ("size", "soft", "hard") else "left")
    for r in summary.itertuples():
        t.add_row(r.dataset, r.topology.replace("_", " "), str(r.size), f"{r.soft_median:.3f}",
                  f"{r.hard_median:.3f}")
    console.print(t)
    console.print(f"{len(result.runs)} trainings in {elapsed:.1f} s -> {output}")


@dataclass(frozen=True)
class ReportWritten:
    """Where ``langboot report`` wrote the report and how long it took (its ``--json`` result)."""
    index: str
    seconds: float


@app.command()
@handle_errors
def report(
    data: DataOpt,
    output: Annotated[Path, typer.Option("--output", "-o", help="Report folder (index.html inside).")],
    seed: SeedOpt = 0,
    jobs: JobsOpt = DEFAULT_JOBS,
    repetitions: RepsOpt = 50,
    baseline: BaselineOpt = False,
    force: ForceOpt = False,
    json_out: JsonOpt = False,
    iterated: Annotated[
        Path | None, typer.Option("--iterated", help="An output folder of `langboot speech iterate --study`: "
                                                     "adds the iterative-learning section.")
    ] = None,
) -> None:
    """Write the results report: structures, example tables, accuracy, staged learning, statistics.

    OUTPUT must be a new or empty folder or an earlier report; it is replaced in one
    atomic step when the report is complete.
    """
    from langboot.cli._outputs import output_folder
    from langboot.data import read_corpus
    from langboot.report import write_report

    output_folder(output, "report", inputs=[data, iterated], force=force)  # a bad path fails now, not after the work
    corpus = read_corpus(data)
    t0 = time.perf_counter()
    with progress_bar() as update:
        index = write_report(corpus, output, seed=seed, n_jobs=n_jobs(jobs), repetitions=repetitions,
                             progress=update, without_affordances_staged=baseline, force=force,
                             iterated=iterated)
    done = ReportWritten(str(index), time.perf_counter() - t0)
    if json_out:
        emit_json("report", done)
        return
    with recording(None):
        console.print(f"report written in {done.seconds:.1f} s: {index}")
