"""``langboot explore``: the robot chooses its experiments where its model is least sure
(registered on import; the loop is :mod:`langboot.experiments.explore`)."""

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from langboot._json import to_jsonable
from langboot.cli import app
from langboot.cli._common import ForceOpt, JsonOpt, SeedOpt, console, emit_json, handle_errors
from langboot.errors import require_extra

STRATEGY_HELP = ("info: expected information gain about the effect CPTs; entropy: uncertainty of the predicted "
                 "outcome; random: uniformly random action and object.")


def _ints(text: str, option: str) -> list[int]:
    try:
        out = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise typer.BadParameter(f"{option} must be comma-separated integers; got {text!r}") from None
    if not out or min(out) < 0:
        raise typer.BadParameter(f"{option} must list non-negative integers; got {text!r}")
    return out


@app.command("explore")
@handle_errors
def explore_cmd(
    experiments: Annotated[int, typer.Option(min=1, help="Experiments in all (the initial random ones included).")]
    = 150,
    seed: SeedOpt = 0,
    strategy: Annotated[str, typer.Option(help=STRATEGY_HELP)] = "info",
    initial: Annotated[int, typer.Option(min=0, help="Random experiments before the strategy takes over "
                                                     "(the same for every strategy with one seed).")] = 6,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write the explored experience in the "
                                                                       "authors' layout (true categories).")] = None,
    descriptions_per_experiment: Annotated[
        int, typer.Option("--descriptions-per-experiment", min=1, help="Descriptions of each experiment written.")
    ] = 5,
    every: Annotated[int, typer.Option(min=1, help="Measure the learning curve every N experiences.")] = 10,
    curve: Annotated[bool, typer.Option("--curve", help="Compare strategies on the same seeds instead "
                                                        "(--strategies, --seeds).")] = False,
    strategies: Annotated[str, typer.Option(help="--curve: the strategies, comma-separated.")] = "info,random",
    seeds: Annotated[str, typer.Option(help="--curve: the seeds, comma-separated.")] = "0,1,2",
    structure_score: Annotated[str, typer.Option(
        "--score", help="Structure score of the robot's network: bdeu (default, matches the BDeu posteriors), "
                        "bic (the paper's) or k2.")] = "bdeu",
    random_also: Annotated[str, typer.Option(help="--curve: also judge the random runs under these structure "
                                                  "scores, comma-separated (e.g. bic).")] = "",
    json_out: JsonOpt = False,
    force: ForceOpt = False,
) -> None:
    """Explore the physics world: act where the model is least sure, and measure how fast its
    effect predictions approach the measured effect statistics."""
    from langboot.cli.physics import PHYSICS_MODULES, _bar
    from langboot.experiments.explore import ExploreSettings, curve_points, explore_curve, explore_physics, run_curve
    from langboot.tasks.explore import STRATEGIES

    require_extra("physics", *PHYSICS_MODULES)
    strategy_list = [s.strip() for s in strategies.split(",") if s.strip()]
    for s in [strategy, *strategy_list]:
        if s not in STRATEGIES:
            raise typer.BadParameter(f"a strategy must be one of {', '.join(STRATEGIES)}; got {s!r}")
    t0 = time.perf_counter()
    if curve:
        if output is not None:
            raise typer.BadParameter("--curve writes no experience: drop --output (or --curve)")
        seed_list = _ints(seeds, "--seeds")
        with _bar() as bar:
            task = bar.add_task("experiments", total=len(seed_list) * len(strategy_list) * experiments)
            result = explore_curve(seeds=seed_list, strategies=strategy_list, n_experiments=experiments, every=every,
                                   n_initial=initial, structure_score=structure_score,
                                   random_also=[x.strip() for x in random_also.split(",") if x.strip()],
                                   progress=lambda d, n: bar.update(task, completed=d, total=n))
        if json_out:
            emit_json("explore", {**result, "seconds": time.perf_counter() - t0})
            return
        console.print(curve_table(result["summary"], f"Effect predictions against the measured statistics (seeds "
                                  f"{', '.join(map(str, seed_list))}; mean over seeds)"))
        console.print(_legend())
        console.print(f"[dim]done in {time.perf_counter() - t0:.1f} s[/]")
        return
    settings = ExploreSettings(n_experiments=experiments, seed=seed, strategy=strategy, n_initial=initial,
                               structure_score=structure_score)
    import contextlib

    from langboot.cli._outputs import folder_in_place

    written = None
    # The output folder is checked before the experiments, not after them.
    with folder_in_place(output, "corpus", force=force) if output is not None else contextlib.nullcontext():
        with _bar() as bar:
            task = bar.add_task(f"exploring ({strategy})", total=experiments)
            run = explore_physics(settings, progress=lambda d, n: bar.update(task, completed=d, total=n))
        rows = run_curve(run, curve_points(experiments, every, initial))
        if output is not None:
            import json

            from langboot._io import write_text_atomic
            from langboot.cli.physics import write_physics_corpus

            n_desc, n_instr = write_physics_corpus(run.physics_experiments(), output,
                                                   descriptions_per_experiment=descriptions_per_experiment, seed=seed)
            write_text_atomic(output / "physics" / "explore.json", json.dumps({**to_jsonable(run), "curve": rows}))
            written = {"folder": str(output), "descriptions": n_desc, "instructions": n_instr}
    if json_out:
        emit_json("explore", {**to_jsonable(run), "curve": rows, "written": written,
                              "seconds": time.perf_counter() - t0})
        return
    t = Table(title=f"What the robot chose ({strategy}, seed {seed})")
    for col in ("#", "chosen by", "trial", "score (nats)", "tied", "what happened"):
        t.add_column(col, justify="right" if col in ("#", "score (nats)", "tied") else "left")
    for i, (tr, by, sc, nt, ev, r) in enumerate(zip(run.trials, run.chosen_by, run.scores, run.n_tied, run.events,
                                                    run.records, strict=True)):
        t.add_row(str(i + 1), by, str(tr), "" if sc is None else f"{sc:.3f}", str(nt) if nt else "",
                  f"{r['Effect']} ({ev})")
    console.print(t)
    console.print(curve_table([{**r, "falls_p": r["falls_p_grasp_box_medium"]} for r in rows],
                              "Effect predictions against the measured statistics"))
    console.print(_legend())
    if written is not None:
        console.print(f"wrote {len(run)} explored experiments, {written['descriptions']} descriptions and "
                      f"{written['instructions']} instructions to {output} (choices: physics/explore.json)")
    console.print(f"[dim]done in {time.perf_counter() - t0:.1f} s[/]")


def curve_table(summary: list[dict], title: str) -> Table:
    """The learning curve: mean total variation, falls seen and P(falls | grasp, box, medium),
    one group of columns per strategy and structure score."""
    t = Table(title=title)
    t.add_column("experiences", justify="right")
    groups = list(dict.fromkeys((r["strategy"], r["structure_score"]) for r in summary))
    for s, sc in groups:
        for col in ("TV", "falls seen", "P(falls)"):
            t.add_column(f"{s} ({sc}): {col}", justify="right")
    for n in dict.fromkeys(r["n"] for r in summary):
        cells = [str(n)]
        for s, sc in groups:
            r = next(r for r in summary if r["strategy"] == s and r["structure_score"] == sc and r["n"] == n)
            cells += [f"{r['mean_tv']:.3f}", f"{r['falls_seen']:.1f}", f"{r['falls_p']:.3f}"]
        t.add_row(*cells)
    return t


def _legend() -> str:
    from langboot.experiments.explore import measured_concepts

    measured = measured_concepts()[("grasp", "box", "medium")].get("falls", 0.0)
    return ("[dim]TV: mean total variation over the 18 action/shape/size cells between the model's "
            "P(effect | action, shape, size) and the measured statistics (0 = equal; the measured table, 30 "
            "episodes a cell, is itself an estimate). falls seen: drops among the experiences so far. "
            f"P(falls): the model's prediction for grasp/box/medium (measured: {measured:.3f}).[/]")
