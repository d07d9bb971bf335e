"""CLI commands of the world part (registered on import): ``demo`` and ``world simulate``."""

import enum
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from langboot.cli import app
from langboot.cli._common import (
    DEFAULT_JOBS,
    ForceOpt,
    JobsOpt,
    JsonOpt,
    SeedOpt,
    State,
    console,
    emit_json,
    err_console,
    handle_errors,
    n_jobs,
)
from langboot.cli.core import accuracy_table
from langboot.errors import MissingExtraError, missing_extra


class WorldKind(enum.StrEnum):
    """Which simulated world: the documented rules, or MuJoCo physics."""

    symbolic = "symbolic"
    physics = "physics"


world_app = typer.Typer(
    name="world",
    help="The simulated robot world: experiments, descriptions, instructions.",
    no_args_is_help=True,
)
app.add_typer(world_app, name="world")


def _speech_pipeline(cache_dir: Path, jobs: int, on_progress):
    """The real speech pipeline (espeak-ng + pocketsphinx, cached), or the extra to install."""
    try:
        import langboot.speech.corpus  # noqa: F401
    except ImportError as exc:
        raise MissingExtraError("speech", getattr(exc, "name", None) or "langboot.speech", needed_by="--speech",
                                hint="and espeak-ng: apt-get install espeak-ng") from None
    from langboot.experiments.demo import speech_pipeline

    return speech_pipeline(cache_dir, jobs, on_progress)


def _word_meaning_table(model) -> Table:
    from langboot.data.lexicon import WORD_GROUPS

    groups = WORD_GROUPS
    t = Table(title="What some words attached to (their parents in the learned network)")
    t.add_column("words")
    t.add_column("word")
    t.add_column("parents")
    parents = model.structure_.parents
    for label, words in groups.items():
        for i, w in enumerate(words):
            t.add_row(label if i == 0 else "", w, ", ".join(parents.get(w, ())) or "[dim]none[/]")
    return t


@app.command()
@handle_errors
def demo(
    seed: SeedOpt = 0,
    experiments: Annotated[int, typer.Option(min=1, help="Experiments to simulate (the paper: 254).")] = 254,
    descriptions_per_experiment: Annotated[
        int, typer.Option("--descriptions-per-experiment", min=1, help="Descriptions of each experiment.")
    ] = 5,
    perception: Annotated[
        bool, typer.Option("--perception/--no-perception", help="Learn from X-means clusters of the continuous "
                                                                "descriptors instead of the true categories.")
    ] = False,
    speech: Annotated[
        bool, typer.Option("--speech/--no-speech", help="Also learn from the descriptions as spoken (espeak-ng) and "
                                                        "recognized (pocketsphinx); cached in OUTPUT/speech-cache.")
    ] = False,
    output: Annotated[
        Path, typer.Option("--output", "-o", help="Folder for the simulated data (authors' layout) and the report.")
    ] = Path("langboot-demo"),
    report: Annotated[
        bool, typer.Option("--report/--no-report", help="Write the results report (when langboot.report is "
                                                        "installed) to OUTPUT/report.")
    ] = True,
    report_repetitions: Annotated[
        int, typer.Option(min=1, help="Staged-learning repetitions per training size in the report (paper: 50).")
    ] = 3,
    jobs: JobsOpt = DEFAULT_JOBS,
    json_out: JsonOpt = False,
    world: Annotated[
        WorldKind, typer.Option(help="symbolic (fast, the default) or physics (MuJoCo: the robot learns from its "
                                     "own camera, joints and touch sensors; needs langboot[physics]).")
    ] = WorldKind.symbolic,
    cache: Annotated[
        Path | None, typer.Option(help="Cache of simulated physics experiments (default ~/.cache/langboot/physics).")
    ] = None,
    force: ForceOpt = False,
) -> None:
    """The whole idea on a simulated robot: experiments, descriptions, learning, instructions.

    Needs no robot and no data: langboot makes the world, its descriptions and the instructions' ground truth.
    """
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    if world == WorldKind.physics:
        from langboot.cli.physics import DEFAULT_CACHE, physics_demo

        pipeline = _speech_pipeline(output / "speech-cache", n_jobs(jobs), lambda d, n: None) if speech else None
        from langboot.cli._outputs import folder_in_place

        with folder_in_place(output, "demo", force=force):
            physics_demo(seed=seed, experiments=experiments, descriptions_per_experiment=descriptions_per_experiment,
                         speech_pipeline=pipeline, output=output, jobs=n_jobs(jobs),
                         cache_dir=DEFAULT_CACHE if cache is None else cache, json_out=json_out)
        return

    from langboot.cli._outputs import folder_in_place
    from langboot.experiments.demo import run_demo, write_demo_corpus

    t0 = time.perf_counter()
    workers = n_jobs(jobs)
    with folder_in_place(output, "demo", force=force), Progress(
            SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
            console=err_console, transient=True, disable=State.quiet) as bar:
        task = bar.add_task("starting", total=None)

        def step(name: str) -> None:
            bar.update(task, description=name)

        pipeline = None
        if speech:
            def on_speech(done: int, total: int) -> None:
                bar.update(task, description=f"speaking and recognizing descriptions ({done}/{total})")

            pipeline = _speech_pipeline(output / "speech-cache", workers, on_speech)
        result = run_demo(seed=seed, n_experiments=experiments, n_descriptions=descriptions_per_experiment,
                          perception=perception, speech=pipeline, progress=step)
        step("writing the data")
        data_dir = write_demo_corpus(result, output / "data")
        report_path = None
        report_note = ""
        if report:
            try:
                from langboot.report import write_report
            except ImportError as exc:
                why = missing_extra(exc)
                report_note = f"report skipped: {why or exc}"
            else:
                def on_report(name: str, done: int, total: int) -> None:
                    bar.update(task, description=f"report: {name} ({done}/{total})")

                from langboot.data import read_corpus

                report_path = write_report(read_corpus(data_dir), output / "report", seed=seed, n_jobs=workers,
                                           repetitions=report_repetitions, progress=on_report,
                                           title="langboot demo: a simulated robot")
    elapsed = time.perf_counter() - t0
    if json_out:
        from langboot.experiments.demo import summary

        emit_json("demo", {**summary(result), "data": str(data_dir),
                           "report": None if report_path is None else str(report_path), "report_note": report_note})
        return
    _print_demo(result, seed, descriptions_per_experiment, data_dir, report_path, report_note, elapsed)


def _print_demo(result, seed, descriptions_per_experiment, data_dir, report_path, report_note, elapsed) -> None:
    sim = result.simulation
    console.print(f"[bold]Simulated world[/]: {len(sim)} experiments x {descriptions_per_experiment} descriptions "
                  f"= {len(result.descriptions)} examples (seed {seed})")
    for s in result.descriptions.sentences[:3]:
        console.print(f"  [italic]{s.text}[/]")
    if result.cluster_report is not None:
        t = Table(title="Perception: X-means clusters against the simulator's true categories")
        for col in ("node", "true values", "clusters found", "adjusted Rand index", "named correctly"):
            t.add_column(col, justify="right" if col != "node" else "left")
        for sc in result.cluster_report.scores:
            t.add_row(sc.node, str(sc.n_true), str(sc.n_found), f"{sc.ari:.3f}", f"{100 * sc.agreement:.1f}%")
        console.print(t)
    console.print(accuracy_table(result.conditions,
                                 f"Prediction accuracy on {len(result.instructions)} built-in instructions", digits=3))
    by_kind = result.accuracy_by_kind("labeled")
    t = Table(title="Soft accuracy by kind of instruction (labeled descriptions)")
    for col in ("kind", "instructions", "with affordances", "without"):
        t.add_column(col, justify="left" if col == "kind" else "right")
    for kind, cells in by_kind.items():
        w, wo = cells["with_affordances"], cells["without_affordances"]
        t.add_row(kind, str(w["n"]), f"{w['soft']:.3f}", f"{wo['soft']:.3f}")
    console.print(t)
    console.print(_word_meaning_table(result.conditions.model("labeled", "with_affordances")))
    from langboot.experiments.demo import DEMO_TABLE

    t = Table(title="Following instructions; on the table: " + ", ".join(str(o) for o in DEMO_TABLE))
    t.add_column("instruction")
    t.add_column("the robot would")
    t.add_column("p(a, F_o | W)", justify="right")
    t.add_column("the world's rules")
    from langboot.world.instructions import is_impossible

    for ex in result.examples:
        truth = "[red]impossible[/]" if is_impossible(ex.instruction) else "possible"
        if ex.impossible:
            t.add_row(ex.instruction, f"[yellow]nothing: {ex.verdict}[/]", "0", truth)
        else:
            t.add_row(ex.instruction, f"{ex.action} the {ex.object}", f"{ex.probability:.3f}", truth)
    console.print(t)
    console.print(
        "[dim]The world's rules are the ground truth; an impossible request that still gets a "
        "choice shows what the robot heard in its noisy experiences (sensor glitches and failed "
        "actions put effect words next to objects that cannot show them).[/]"
    )
    console.print(f"data (authors' layout): {data_dir}  [dim](langboot reproduce --data {data_dir})[/]")
    if report_path is not None:
        console.print(f"report: {report_path}")
    elif report_note:
        console.print(f"[dim]{escape(report_note)}[/]")
    console.print(f"[dim]done in {elapsed:.1f} s[/]")


@world_app.command("simulate")
@handle_errors
def simulate_cmd(
    output: Annotated[Path, typer.Option("--output", "-o", help="Folder to write (the authors' layout).")],
    seed: SeedOpt = 0,
    experiments: Annotated[int, typer.Option(min=1, help="Experiments to simulate.")] = 254,
    descriptions_per_experiment: Annotated[
        int, typer.Option("--descriptions-per-experiment", min=1, help="Descriptions of each experiment.")
    ] = 5,
    descriptors: Annotated[
        bool, typer.Option("--descriptors/--no-descriptors", help="Also write the continuous sensory "
                                                                  "descriptors (OUTPUT/perception/descriptors.txt).")
    ] = False,
    json_out: JsonOpt = False,
    engine: Annotated[
        WorldKind, typer.Option("--world", "--engine", help="symbolic (rules, fast, the default) or physics "
                                "(MuJoCo; writes descriptors when the camera is on, and OUTPUT/physics/outcomes.json).")
    ] = WorldKind.symbolic,
    camera: Annotated[bool, typer.Option("--camera/--no-camera", help="physics: render the robot's camera.")] = True,
    jobs: JobsOpt = DEFAULT_JOBS,
    cache: Annotated[Path | None, typer.Option(help="physics: cache of simulated experiments.")] = None,
    force: ForceOpt = False,
) -> None:
    """Simulate experiments and write them, described, with the built-in instructions."""
    if engine == WorldKind.physics:
        from langboot.cli._outputs import folder_in_place
        from langboot.cli.physics import DEFAULT_CACHE, physics_simulate

        with folder_in_place(output, "corpus", force=force):
            physics_simulate(output=output, seed=seed, experiments=experiments,
                             descriptions_per_experiment=descriptions_per_experiment, jobs=n_jobs(jobs), camera=camera,
                             cache_dir=DEFAULT_CACHE if cache is None else cache)
        return
    from langboot.cli._outputs import folder_in_place
    from langboot.experiments.demo import simulate_corpus

    with folder_in_place(output, "corpus", force=force):
        written = simulate_corpus(output, seed=seed, n_experiments=experiments,
                                  n_descriptions=descriptions_per_experiment, descriptors=descriptors)
    if json_out:
        emit_json("world simulate", written)
        return
    console.print(f"wrote {written.n_experiments} experiments, {written.n_descriptions} descriptions and "
                  f"{written.n_instructions} instructions to {output}")
