"""CLI of the physics world (registered on import): ``act``, ``world physics-stats`` and the
physics variants of ``demo`` and ``world simulate`` (called from :mod:`langboot.cli.world`)."""

import contextlib
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape
from rich.table import Table

from langboot._json import to_jsonable
from langboot.cli import app
from langboot.cli._common import (
    DEFAULT_JOBS,
    ForceOpt,
    JobsOpt,
    State,
    console,
    emit_json,
    err_console,
    handle_errors,
    n_jobs,
)
from langboot.cli.world import world_app
from langboot.errors import require_extra

if TYPE_CHECKING:
    from rich.progress import Progress

#: What the physics world needs (the physics extra).
PHYSICS_MODULES = ("mujoco", "imageio", "PIL", "skimage", "sklearn")

DEFAULT_CACHE = Path.home() / ".cache" / "langboot" / "physics"


def _bar() -> "Progress":
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    console=err_console, transient=True, disable=State.quiet)


def physics_demo(*, seed: int, experiments: int, descriptions_per_experiment: int, speech_pipeline, output: Path,
                 jobs: int, cache_dir: Path | None, json_out: bool = False) -> None:
    """``langboot demo --world physics``: learn from MuJoCo experience, report like the demo."""
    require_extra("physics", *PHYSICS_MODULES)
    from langboot.cli.core import accuracy_table
    from langboot.cli.world import _word_meaning_table
    from langboot.experiments.demo import DEMO_TABLE, run_demo, summary, write_demo_corpus
    from langboot.experiments.physics import PhysicsSettings
    from langboot.experiments.physics_demo import run_physics_demo

    t0 = time.perf_counter()
    settings = PhysicsSettings(n_experiments=experiments, seed=seed)
    with _bar() as bar:
        task = bar.add_task("physics experiments", total=experiments)

        def on_sim(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        def step(name: str) -> None:
            bar.update(task, description=name)

        result, run, loop = run_physics_demo(settings, n_descriptions=descriptions_per_experiment,
                                             speech=speech_pipeline, cache_dir=cache_dir, n_jobs=jobs, progress=step,
                                             simulation_progress=on_sim, closed_loop=True)
        step("the symbolic world, for comparison")
        symbolic = run_demo(seed=seed, n_experiments=experiments, n_descriptions=descriptions_per_experiment,
                            perception=True)
        step("writing the data")
        data_dir = write_demo_corpus(result, output / "data")
        model_path = output / "model.json"
        result.conditions.model("labeled").save(model_path)
    elapsed = time.perf_counter() - t0
    if json_out:
        emit_json("demo", {"physics": summary(result), "symbolic": summary(symbolic), "events": _counts(run.events),
                    "closed_loop": loop.summary(), "closed_loop_results": to_jsonable(loop.results),
                    "data": str(data_dir), "model": str(model_path), "seconds": elapsed})
        return
    console.print(f"[bold]Physics world (MuJoCo)[/]: {len(run)} experiments x {descriptions_per_experiment} "
                  f"descriptions = {len(result.descriptions)} examples (seed {seed})")
    ev = _counts(run.events)
    console.print("  what happened: " + ", ".join(f"{k} {v}" for k, v in ev.items()))
    for s in result.descriptions.sentences[:3]:
        console.print(f"  [italic]{s.text}[/]")
    t = Table(title="Perception: X-means clusters of the robot's own senses against the physics' truth")
    for col in ("node", "true values", "clusters found", "adjusted Rand index", "named correctly",
                "symbolic world: ARI"):
        t.add_column(col, justify="right" if col != "node" else "left")
    sym = symbolic.cluster_report
    assert result.cluster_report is not None and sym is not None
    for sc in result.cluster_report.scores:
        t.add_row(sc.node, str(sc.n_true), str(sc.n_found), f"{sc.ari:.3f}", f"{100 * sc.agreement:.1f}%",
                  f"{sym[sc.node].ari:.3f}")
    console.print(t)
    import dataclasses

    both = dataclasses.replace(result.conditions, models={}, evaluations={}, scores=tuple(
        dataclasses.replace(sc, descriptions=f"{world} {sc.descriptions}")
        for world, res in (("physics", result), ("symbolic", symbolic)) for sc in res.conditions.scores))
    console.print(accuracy_table(both, f"Prediction accuracy on {len(result.instructions)} built-in instructions "
                                 "(physics: ground truth from measured physics)", digits=3))
    t = Table(title="Soft accuracy by kind of instruction (labeled descriptions)")
    for col in ("kind", "instructions", "physics: with", "physics: without", "symbolic: with", "symbolic: without"):
        t.add_column(col, justify="left" if col == "kind" else "right")
    pk, sk = result.accuracy_by_kind("labeled"), symbolic.accuracy_by_kind("labeled")
    for kind, cells in pk.items():
        t.add_row(kind, str(cells["with_affordances"]["n"]), f"{cells['with_affordances']['soft']:.3f}",
                  f"{cells['without_affordances']['soft']:.3f}", f"{sk[kind]['with_affordances']['soft']:.3f}",
                  f"{sk[kind]['without_affordances']['soft']:.3f}")
    console.print(t)
    console.print(_word_meaning_table(result.conditions.model("labeled")))
    t = Table(title="Following instructions; on the table: " + ", ".join(str(o) for o in DEMO_TABLE))
    t.add_column("instruction")
    t.add_column("the robot would")
    t.add_column("p(a, F_o | W)", justify="right")
    for ex in result.examples:
        if ex.impossible:
            t.add_row(ex.instruction, f"[yellow]nothing: {ex.verdict}[/]", "0")
        else:
            t.add_row(ex.instruction, f"{ex.action} the {ex.object}", f"{ex.probability:.3f}")
    console.print(t)
    _closed_loop_table(loop)
    console.print(f"data (authors' layout, perceived symbols, descriptors in perception/): {data_dir}")
    console.print(f"model: {model_path}  [dim](langboot act --model {model_path} --experience {data_dir} "
                  f"--object 'small yellow ball' \"rolls the ball\")[/]")
    console.print(f"[dim]done in {elapsed:.1f} s; simulated experiments are cached in {cache_dir}[/]")


def _closed_loop_table(loop) -> None:
    from langboot.experiments.act import STUDY_TABLE

    s = loop.summary()
    t = Table(title="Closing the loop on " + ", ".join(str(o) for o in STUDY_TABLE))
    for col in ("instruction", "possible here", "the robot", "asked for", "happened", "it saw", "ok"):
        t.add_column(col)
    for r, possible in zip(loop.results, loop.possible, strict=True):
        did = "refused" if r.refused else f"{r.action} the {r.object}"
        ok = ("[green]yes[/]" if r.achieved else "[red]no[/]") if not r.refused else (
            "[green]refused[/]" if not possible else "[red]refused[/]")
        t.add_row(r.instruction, "yes" if possible else "[yellow]no[/]", did, "/".join(sorted(r.requested)),
                  r.true_effect or "", r.perceived_effect or "", ok)
    console.print(t)
    console.print(
        f"possible requests: {s['n_possible']}; the requested effect happened in "
        f"[bold]{100 * s['achieved_share']:.0f}%[/] ({100 * s['achieved_share_of_executed']:.0f}% of those executed; "
        f"{s['possible_refused']} wrongly refused); impossible requests: {s['n_impossible']}, refused "
        f"[bold]{100 * s['impossible_refused_share']:.0f}%[/]; the robot's perception of the effect agreed with "
        f"the physics in {100 * s['perception_agrees']:.0f}% of the executed actions")


def _counts(items) -> dict[str, int]:
    out: dict[str, int] = {}
    for e in items:
        out[e] = out.get(e, 0) + 1
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def physics_simulate(*, output: Path, seed: int, experiments: int, descriptions_per_experiment: int,
                     jobs: int, camera: bool, cache_dir: Path | None) -> None:
    """``langboot world simulate --engine physics``: physics experiments in the authors' layout."""
    require_extra("physics", *PHYSICS_MODULES)
    from langboot.experiments.physics import PhysicsSettings, simulate_physics

    settings = PhysicsSettings(n_experiments=experiments, seed=seed, camera=camera)
    with _bar() as bar:
        task = bar.add_task("physics experiments", total=experiments)
        run = simulate_physics(settings, cache_dir=cache_dir, n_jobs=jobs,
                               progress=lambda d, n: bar.update(task, completed=d, total=n))
    n_desc, n_instr = write_physics_corpus(run, output, descriptions_per_experiment=descriptions_per_experiment,
                                           seed=seed)
    console.print(f"wrote {len(run)} physics experiments (true categories), {n_desc} descriptions and "
                  f"{n_instr} instructions to {output}"
                  + ("" if camera else " [dim](no camera: no descriptors)[/]"))


def write_physics_corpus(run, output: Path, *, descriptions_per_experiment: int, seed: int) -> tuple[int, int]:
    """Write a physics run in the authors' layout (true categories), described, with the built-in
    instructions, ``physics/outcomes.json`` and (camera on) ``perception/descriptors.txt``.
    Returns (descriptions, instructions) written."""
    import numpy as np

    from langboot._io import write_text_atomic
    from langboot.data import Corpus, Schema, write_corpus
    from langboot.data.descriptors import write_descriptors
    from langboot.experiments.demo import LABELED_NAME
    from langboot.experiments.physics import describing_records, physics_rules
    from langboot.language.describer import describe_experiments
    from langboot.world import make_instructions

    language_rng = np.random.default_rng(seed).spawn(2)[0]
    desc = describe_experiments(describing_records(run), descriptions_per_experiment, seed=language_rng)
    schema = Schema.paper()
    corpus = Corpus(output, schema, {LABELED_NAME: desc.dataset(schema, run.truth)}, run.experiments(schema=schema),
                    make_instructions(rules=physics_rules()))
    write_corpus(corpus, output)
    write_text_atomic(output / "data" / "sentences.txt", "".join(t + "\n" for t in desc.texts))
    write_text_atomic(output / "physics" / "outcomes.json", json.dumps(
        {"events": list(run.events), "concepts": list(run.concepts),
         "measures": {k: v.tolist() for k, v in run.measures.items()}, "params": [dict(p) for p in run.params]}))
    if run.descriptors is not None:
        write_descriptors(run.descriptors, run.ids, output / "perception" / "descriptors.txt")
    return len(desc), len(corpus.instructions)


@world_app.command("physics-stats")
@handle_errors
def physics_stats(
    measure: Annotated[int, typer.Option(min=0, help="Measure anew with N episodes per action, shape and size "
                                                     "(0: show the table shipped with langboot).")] = 0,
    seed: Annotated[int, typer.Option(min=0)] = 0,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """What each action does to each shape and size in the physics world (effect statistics)."""
    from langboot.experiments.physics import STATISTICS_FILE, effect_statistics

    if measure:
        with _bar() as bar:
            task = bar.add_task("episodes", total=measure * 18)
            stats = effect_statistics(measure, seed=seed, progress=lambda d, n: bar.update(task, completed=d))
    else:
        from langboot._io import read_input_json

        stats = read_input_json(STATISTICS_FILE, what="effect statistics")
    if json_out:
        emit_json("world physics-stats", stats)
        return
    t = Table(title=f"Effects in the physics world ({stats['n_per_cell']} episodes per row)")
    for col in ("action", "shape", "size", "events", "travel (cm)", "rise (cm)", "contact (s)"):
        t.add_column(col, justify="right" if "(" in col else "left")
    for key, cell in stats["cells"].items():
        a, s, z = key.split("/")
        events = ", ".join(f"{e} {100 * p:.0f}%" for e, p in sorted(cell["events"].items(), key=lambda kv: -kv[1]))
        t.add_row(a, s, z, events, f"{100 * cell['travel']:.1f}", f"{100 * cell['rise']:.1f}",
                  f"{cell['contact']:.2f}")
    console.print(t)


@app.command("act")
@handle_errors
def act_cmd(
    instruction: Annotated[str, typer.Argument(help="What to do, e.g. \"rolls the ball\".")],
    model: Annotated[Path, typer.Option("--model", "-m", help="A model file (langboot learn, or the physics "
                                                              "demo's model.json).")],
    objects: Annotated[list[str] | None, typer.Option("--object", "-O", help="An object on the table, e.g. 'small "
                                                                             "yellow ball' (repeatable, up to 7).")
                       ] = None,
    experience: Annotated[Path | None, typer.Option(help="The data folder of the physics demo (its perceived "
                                                         "experiments): the robot then reports what it saw.")] = None,
    video: Annotated[Path | None, typer.Option(help="Write the executed action as a GIF or MP4.")] = None,
    still: Annotated[Path | None, typer.Option(help="Write a still of the scene (PNG).")] = None,
    scene: Annotated[Path | None, typer.Option(help="An MJCF scene file (default: langboot's own).")] = None,
    seed: Annotated[int, typer.Option(min=0)] = 0,
    camera: Annotated[bool, typer.Option("--camera/--no-camera", help="Render the robot's camera.")] = True,
    attempts: Annotated[int, typer.Option(min=1, help="When the robot sees the requested effect did not happen, "
                                                      "it tries the next feasible pair, up to this many actions.")
                        ] = 2,
    record: Annotated[Path | None, typer.Option(help="Append every executed action, as the robot perceived it, to "
                                                     "this experience folder (authors' layout).")] = None,
    learn: Annotated[Path | None, typer.Option(help="Write a model whose affordance tables also count the recorded "
                                                    "experience (needs --experience and --record).")] = None,
    force: ForceOpt = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Carry out an instruction in the physics world, see whether it worked, and learn from it."""
    require_extra("physics", *PHYSICS_MODULES)
    from langboot.bn import WordAffordanceModel
    from langboot.data.lexicon import present_verb
    from langboot.experiments.act import EffectPerceiver, act
    from langboot.world.physics.errors import SceneError
    from langboot.world.physics.objects import PhysicalObject
    from langboot.world.physics.world import PhysicsWorld

    table = [PhysicalObject.parse(o) for o in objects or []]
    if not table:
        raise SceneError("a scene needs at least one object on the table; give --object (e.g. 'small yellow ball')")
    if video is not None and video.suffix.lower() not in (".gif", ".mp4", ".m4v", ".mov"):
        raise ValueError(f"the video file must end in .gif or .mp4; got {video.name!r}")
    if (video or still or experience) and not camera:
        raise typer.BadParameter("--video, --still and --experience need the camera (drop --no-camera)")
    if learn is not None and (experience is None or record is None):
        raise typer.BadParameter("--learn needs --experience (what the model learned from) and --record (what it "
                                 "did since)")
    # Every file and folder act writes is checked before the work.
    from langboot.cli._outputs import output_file, output_folder, output_suffix

    inputs = [model, experience, scene]
    output_suffix(still, (".png", ".jpg", ".jpeg"), "--still")
    for path, kind, option in ((still, "image", "--still"), (video, "video", "--video"),
                               (learn, "model", "--learn")):
        if path is not None:
            output_file(path, kind, inputs=[*inputs, record], force=force, option=option)
            inputs.append(path)
    record_plan = None
    if record is not None:
        record_plan = output_folder(record, "experience", inputs=inputs, force=force, option="--record")
    m = WordAffordanceModel.load(model)
    perceiver = None
    if experience is not None:
        from langboot.data import read_corpus
        from langboot.data.descriptors import read_descriptors

        corpus = read_corpus(experience)
        ids, desc = read_descriptors(experience / "perception" / "descriptors.txt")
        ds = corpus.experiments.dataset
        recs = [dict(zip(ds.schema.names, row, strict=True)) for row in ds.records()]
        if list(ids) != list(corpus.experiments.ids):
            raise ValueError(f"{experience}: perception/descriptors.txt and config/affdata.txt list different "
                             f"experiments")
        # The labeled descriptions are description-major (row i describes experiment i mod n,
        # as in the authors' file): the robot's words for each experience's effect.
        from langboot.experiments.act import experience_concepts, word_grounding

        n_exp = len(corpus.experiments.ids)
        bags = corpus.get("labeled").bags()
        grounding = word_grounding(desc, [r["Action"] for r in recs],
                                   experience_concepts(bags, [i % n_exp for i in range(len(bags))], n_exp),
                                   [r["Shape"] for r in recs])
        perceiver = EffectPerceiver(desc, tuple(recs), naming="words", grounding=grounding)
    # Closed here, on this thread: a GL context left to the garbage collector is freed at any
    # moment, which releases whatever context is current, also another world's mid-render.
    with contextlib.closing(PhysicsWorld(scene, camera=camera)) as world:
        # The object's own descriptors (scikit-image) only when they are written as experience,
        # the colour still only when it is one of them or is written.
        r = act(m, table, instruction, world=world, perceiver=perceiver, seed=seed, video=video is not None,
                attempts=attempts, object_descriptors=record is not None, still=still is not None)
        added = 0
        if record_plan is not None:
            from langboot._io import in_place
            from langboot.experiments.act import record_experience

            with in_place(record_plan, "experience"):
                added = record_experience(record, [r], m.schema_)
        if learn is not None:
            from langboot.data import read_corpus
            from langboot.data.io import read_experiments

            assert experience is not None and record is not None
            trained = read_corpus(experience)
            data = trained.get("labeled")
            per = max(1, len(data) // max(1, len(trained.experiments.ids)))
            recorded = read_experiments(record / "config" / "affdata.txt", m.schema_)
            m.with_experience(data, recorded.dataset, weight=per).save(learn)
        if video is not None and r.video is not None:
            from langboot.world.physics.media import write_animation

            write_animation(r.video, video, frame_dt=r.video_dt)
        if still is not None:
            from langboot.world.physics.media import write_still
            from langboot.world.physics.world import CameraSettings

            if r.still is not None:
                write_still(r.still, still)
            else:  # refused: show the scene as it is
                import numpy as np

                from langboot.experiments.act import placements

                world.reset(placements(table), np.random.default_rng(seed))
                write_still(world.render(CameraSettings().still), still)
    if json_out:
        emit_json("act", {**to_jsonable(r), "recorded": added, "learned": None if learn is None else str(learn)})
        return
    from langboot.cli._words import print_words

    console.print("on the table: " + ", ".join(str(o) for o in table))
    print_words(r.mapped, r.ignored, r.suggestions)
    if r.refused:
        why = r.reason or "no action on these objects fits the words"
        console.print(f"[yellow]{instruction!r}: refused ({r.verdict})[/], the robot does nothing: {escape(why)}",
                      soft_wrap=True)
    else:
        asked = " or ".join(sorted(r.requested))
        for k, a in enumerate(r.attempts, 1):
            seen = "it could not see the object" if a.perceived_effect is None else f"it saw: {a.perceived_effect}"
            console.print(f"attempt {k}: the robot {present_verb(a.action)} the {a.object} (p = {a.probability:.3f}); "
                          f"{seen}  [dim](simulator: {a.true_effect}, {a.event})[/]")
        if r.requested:
            if r.perceived_achieved:
                console.print(f"[green]it saw {asked} happen[/]")
            elif r.perceived_effect is None:
                console.print(f"it cannot tell whether {asked} happened (give --experience to perceive)")
            else:
                console.print(f"[red]it saw that {asked} did not happen[/] in {len(r.attempts)} attempt(s)")
            truth = "[green]happened[/]" if r.achieved else "[red]did not happen[/]"
            console.print(f"[dim]checked against the simulator: {asked}[/] {truth}")
    if record is not None:
        console.print(f"experience: {added} action(s) added to {record}")
    if learn is not None:
        console.print(f"model with the new experience: {learn}")
    if video is not None:
        console.print(f"video: {video}")
    if still is not None:
        console.print(f"still: {still}")


@world_app.command("physics-curve")
@handle_errors
def physics_curve(
    experiments: Annotated[int, typer.Option(min=2, help="Physics experiments simulated (10x the paper).")] = 2540,
    sizes: Annotated[str, typer.Option(help="Training sizes in experiments, comma-separated.")] = "254,635,1270,2540",
    repetitions: Annotated[int, typer.Option(min=1, help="Random draws per size below the full run.")] = 3,
    seed: Annotated[int, typer.Option(min=0)] = 0,
    speech: Annotated[bool, typer.Option("--speech/--no-speech", help="Also the spoken curve (espeak-ng + "
                                                                      "pocketsphinx; slow, cached).")] = False,
    jobs: JobsOpt = DEFAULT_JOBS,
    cache: Annotated[Path | None, typer.Option(help="Cache of simulated physics experiments.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Learning curves on physics experience: does more data close the gap between the models?"""
    from langboot.experiments.physics import PhysicsSettings, simulate_physics
    from langboot.experiments.physics_curves import learning_curve

    size_list = [int(s) for s in sizes.split(",") if s.strip()]
    jobs = n_jobs(jobs)
    pipeline = None
    if speech:
        from langboot.cli.world import _speech_pipeline

        pipeline = _speech_pipeline((cache or DEFAULT_CACHE) / "speech", jobs, lambda d, n: None)
    with _bar() as bar:
        task = bar.add_task("physics experiments", total=experiments)
        run = simulate_physics(PhysicsSettings(n_experiments=experiments, seed=seed),
                               cache_dir=cache or DEFAULT_CACHE, n_jobs=jobs,
                               progress=lambda d, n: bar.update(task, completed=d, total=n))
        bar.update(task, description="learning", completed=0, total=None)
        rows = learning_curve(run, size_list, repetitions=repetitions, seed=seed, speech=pipeline,
                              progress=lambda d, n: bar.update(task, completed=d, total=n))
    if json_out:
        emit_json("world physics-curve", {"rows": rows})
        return
    t = Table(title="Learning curve on physics experience (mean soft / hard accuracy, built-in instructions)")
    for col in ("experiments", "descriptions", "with affordances", "without affordances", "gap (soft)"):
        t.add_column(col, justify="right")
    for size in size_list:
        for d in dict.fromkeys(r["descriptions"] for r in rows):
            cell = {}
            for top in ("with_affordances", "without_affordances"):
                sel = [r for r in rows if r["experiments"] == size and r["descriptions"] == d and r["topology"] == top]
                cell[top] = (sum(r["soft"] for r in sel) / len(sel), sum(r["hard"] for r in sel) / len(sel))
            w, wo = cell["with_affordances"], cell["without_affordances"]
            t.add_row(str(size), d, f"{w[0]:.3f} / {w[1]:.3f}", f"{wo[0]:.3f} / {wo[1]:.3f}", f"{w[0] - wo[0]:+.3f}")
    console.print(t)


@world_app.command("gym-score")
@handle_errors
def gym_score(
    model: Annotated[Path, typer.Option("--model", "-m", help="A model file (the physics demo's model.json).")],
    episodes: Annotated[int, typer.Option(min=1, help="Episodes per seed.")] = 20,
    seeds: Annotated[list[int] | None, typer.Option("--seed", min=0, help="A seed (repeatable: one run of "
                                                                         "--episodes episodes per seed).")] = None,
    objects: Annotated[int, typer.Option("--objects", min=1, max=5, help="Objects on each table.")] = 3,
    requests: Annotated[int, typer.Option("--requests", min=1, help="Instructions per episode.")] = 5,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Score a random agent and the learned model's agent on langboot/TabletopInstruction-v0."""
    require_extra("physics", *PHYSICS_MODULES, "gymnasium")
    from langboot.bn import WordAffordanceModel
    from langboot.experiments.gym_agents import INSTRUCTION_ENV_ID, gym_scores

    m = WordAffordanceModel.load(model)
    seed_list = list(seeds) if seeds else [0]
    total = 2 * len(seed_list) * episodes * requests
    with _bar() as bar:
        task = bar.add_task("requests", total=total)
        result = gym_scores(m, episodes=episodes, seeds=seed_list, n_objects=objects, n_requests=requests,
                            progress=lambda: bar.advance(task))
    if json_out:
        emit_json("world gym-score", result)
        return
    t = Table(title=f"{INSTRUCTION_ENV_ID}: {len(seed_list)} seed(s) x {episodes} episodes x {requests} requests, "
                    f"{objects} objects per table")
    for col in ("agent", "mean reward", "95% CI", "action and object fit the words", "refused (acted at random)"):
        t.add_column(col, justify="left" if col == "agent" else "right")
    for s in result.scores:
        t.add_row(s.agent, f"{s.mean:.3f}", f"± {s.ci95:.3f}", f"{100 * s.fits_share:.0f}%",
                  str(s.refused) if s.agent != "random" else "")
    diff, hw = result.difference()
    t.add_row("difference (paired)", f"{diff:+.3f}", f"± {hw:.3f}", "", "")
    console.print(t)
    console.print(f"[dim]seeds {', '.join(map(str, seed_list))}; model {model}[/]")
