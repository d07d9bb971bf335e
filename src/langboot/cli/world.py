"""CLI commands of the world part (registered on import): ``demo`` and ``world simulate``."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from langboot.cli import app
from langboot.cli._common import console, err_console, handle_errors
from langboot.cli.core import accuracy_table
from langboot.errors import LangbootError

world_app = typer.Typer(
    name="world",
    help="The simulated robot world: experiments, descriptions, instructions.",
    no_args_is_help=True,
)
app.add_typer(world_app, name="world")


class SpeechUnavailableError(LangbootError, RuntimeError):
    """--speech was asked for but the speech pipeline cannot run here."""


def _speech_pipeline(cache_dir: Path, jobs: int, on_progress):
    """The real speech pipeline (espeak-ng + pocketsphinx, cached), or a clear error."""
    try:
        import langboot.speech.corpus  # noqa: F401
    except ImportError as exc:
        raise SpeechUnavailableError(
            f"--speech needs the speech pipeline, which cannot be imported here ({exc}); install the "
            "speech extra of langboot with pip (pocketsphinx, soundfile, jiwer) and espeak-ng with "
            "apt-get install espeak-ng"
        ) from None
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
    seed: Annotated[int, typer.Option(min=0, help="Seed of the simulation, descriptions and clustering.")] = 0,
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
    jobs: Annotated[int, typer.Option("--jobs", "-j", min=1, help="Worker processes (speech, report).")] = 2,
    world: Annotated[
        str, typer.Option(help="symbolic (fast, the default) or physics (MuJoCo: the robot learns from its own "
                               "camera, joints and touch sensors; needs langboot[physics]).")
    ] = "symbolic",
    cache: Annotated[
        Path | None, typer.Option(help="Cache of simulated physics experiments (default ~/.cache/langboot/physics).")
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Move an existing OUTPUT that langboot did not write aside "
                                                        "(to NAME.orig) instead of refusing.")] = False,
    json_out: Annotated[bool, typer.Option("--json", help="physics: print one JSON object.")] = False,
) -> None:
    """The whole idea on a simulated robot: experiments, descriptions, learning, instructions.

    Needs no robot and no data: langboot makes the world, its descriptions and the instructions' ground truth.
    """
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    if world not in ("symbolic", "physics"):
        raise typer.BadParameter(f"--world must be symbolic or physics; got {world!r}")
    if world == "physics":
        from langboot.cli.physics import DEFAULT_CACHE, physics_demo

        pipeline = _speech_pipeline(output / "speech-cache", jobs, lambda d, n: None) if speech else None
        from langboot.cli._outputs import folder_in_place

        with folder_in_place(output, "demo", force=force):
            physics_demo(seed=seed, experiments=experiments, descriptions_per_experiment=descriptions_per_experiment,
                         speech_pipeline=pipeline, output=output, jobs=jobs,
                         cache_dir=DEFAULT_CACHE if cache is None else cache, json_out=json_out)
        return

    from langboot.cli._outputs import folder_in_place
    from langboot.experiments.demo import run_demo, write_demo_corpus

    t0 = time.perf_counter()
    with folder_in_place(output, "demo", force=force), Progress(
            SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
            console=err_console, transient=True) as bar:
        task = bar.add_task("starting", total=None)

        def step(name: str) -> None:
            bar.update(task, description=name)

        pipeline = None
        if speech:
            def on_speech(done: int, total: int) -> None:
                bar.update(task, description=f"speaking and recognizing descriptions ({done}/{total})")

            pipeline = _speech_pipeline(output / "speech-cache", jobs, on_speech)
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
                report_note = f"report skipped: langboot.report is not available ({exc})"
            else:
                def on_report(name: str, done: int, total: int) -> None:
                    bar.update(task, description=f"report: {name} ({done}/{total})")

                from langboot.data import read_corpus

                report_path = write_report(read_corpus(data_dir), output / "report", seed=seed, n_jobs=jobs,
                                           repetitions=report_repetitions, progress=on_report,
                                           title="langboot demo: a simulated robot")
    elapsed = time.perf_counter() - t0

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
    console.print(_word_meaning_table(result.models[("labeled", "with_affordances")]))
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
            t.add_row(ex.instruction, "[yellow]nothing: impossible here[/]", "0", truth)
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
        console.print(f"[dim]{report_note}[/]")
    console.print(f"[dim]done in {elapsed:.1f} s[/]")


@world_app.command("simulate")
@handle_errors
def simulate_cmd(
    output: Annotated[Path, typer.Option("--output", "-o", help="Folder to write (the authors' layout).")],
    seed: Annotated[int, typer.Option(min=0, help="Seed.")] = 0,
    experiments: Annotated[int, typer.Option(min=1, help="Experiments to simulate.")] = 254,
    descriptions_per_experiment: Annotated[
        int, typer.Option("--descriptions-per-experiment", min=1, help="Descriptions of each experiment.")
    ] = 5,
    descriptors: Annotated[
        bool, typer.Option("--descriptors/--no-descriptors", help="Also write the continuous sensory "
                                                                  "descriptors (OUTPUT/perception/descriptors.txt).")
    ] = False,
    engine: Annotated[
        str, typer.Option(help="symbolic (rules, fast, the default) or physics (MuJoCo; writes descriptors when "
                               "the camera is on, and OUTPUT/physics/outcomes.json).")
    ] = "symbolic",
    camera: Annotated[bool, typer.Option("--camera/--no-camera", help="physics: render the robot's camera.")] = True,
    jobs: Annotated[int, typer.Option("--jobs", "-j", min=1, help="physics: worker processes.")] = 2,
    cache: Annotated[Path | None, typer.Option(help="physics: cache of simulated experiments.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Move an existing OUTPUT that langboot did not write aside "
                                                        "(to NAME.orig) instead of refusing.")] = False,
) -> None:
    """Simulate experiments and write them, described, with the built-in instructions."""
    if engine not in ("symbolic", "physics"):
        raise typer.BadParameter(f"--engine must be symbolic or physics; got {engine!r}")
    if engine == "physics":
        from langboot.cli._outputs import folder_in_place
        from langboot.cli.physics import DEFAULT_CACHE, physics_simulate

        with folder_in_place(output, "corpus", force=force):
            physics_simulate(output=output, seed=seed, experiments=experiments,
                             descriptions_per_experiment=descriptions_per_experiment, jobs=jobs, camera=camera,
                             cache_dir=DEFAULT_CACHE if cache is None else cache)
        return
    import numpy as np

    from langboot._io import write_text_atomic
    from langboot.data import Corpus, Schema, write_corpus
    from langboot.data.descriptors import write_descriptors
    from langboot.experiments.demo import LABELED_NAME
    from langboot.language.describer import describe_experiments
    from langboot.world import make_instructions, simulate

    world_rng, language_rng = np.random.default_rng(seed).spawn(2)
    sim = simulate(experiments, seed=world_rng, descriptors=descriptors)
    desc = describe_experiments(sim.records, descriptions_per_experiment, seed=language_rng)
    schema = Schema.paper()
    corpus = Corpus(output, schema, {LABELED_NAME: desc.dataset(schema)}, sim.experiments(schema),
                    make_instructions())
    from langboot.cli._outputs import folder_in_place

    with folder_in_place(output, "corpus", force=force):
        write_corpus(corpus, output)
        write_text_atomic(output / "data" / "sentences.txt", "".join(t + "\n" for t in desc.texts))
        if sim.descriptors is not None:
            write_descriptors(sim.descriptors, sim.ids, output / "perception" / "descriptors.txt")
    console.print(f"wrote {len(sim)} experiments, {len(desc)} descriptions and {len(corpus.instructions)} "
                  f"instructions to {output}")
