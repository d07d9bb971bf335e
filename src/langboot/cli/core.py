"""Core commands: reproduce, learn, structure, instruct, rescore."""

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from langboot.cli import app
from langboot.cli._common import (
    DataOpt,
    ForceOpt,
    JsonOpt,
    ModelOpt,
    OutputOpt,
    PriorOpt,
    Score,
    ScoreOpt,
    console,
    emit_json,
    handle_errors,
    print_paper,
    progress_bar,
    recording,
)
from langboot.experiments import ConditionsResult

ObjectOpt = Annotated[
    list[str],
    typer.Option("--object", "-O", help="An object on the table, e.g. 'green2 small box' (repeatable)."),
]


def accuracy_table(
    result: ConditionsResult, title: str = "Prediction accuracy on the judged instructions", digits: int = 2
) -> Table:
    """The 4 x 2 table: rows with / without affordances, soft and hard columns per data set."""
    table = Table(title=title)
    table.add_column("", no_wrap=True)
    for s in result.descriptions:
        table.add_column(f"{s}\nsoft", justify="right")
        table.add_column(f"{s}\nhard", justify="right")
    for top in result.topologies:
        row = [top.label]
        for s in result.descriptions:
            c = result.get(s, top)
            row += [f"{c.soft:.{digits}f}", f"{c.hard:.{digits}f}"]
        table.add_row(*row)
    return table


@app.command()
@handle_errors
def reproduce(
    data: DataOpt,
    json_out: JsonOpt = False,
    output: OutputOpt = None,
    structure_score: ScoreOpt = Score.bic,
    word_prior: PriorOpt = "ml",
    extra: Annotated[
        list[str] | None,
        typer.Option(
            "--extra",
            help="[NAME=]FILE: another *_aff_bag.txt (e.g. your own recognized corpus) to add as a column.",
        ),
    ] = None,
    iterated: Annotated[
        Path | None,
        typer.Option("--iterated", help="An output folder of `langboot speech iterate`: adds the columns "
                                        "'ours, 1-best' and 'ours, iterated'."),
    ] = None,
) -> None:
    """Reproduce the paper's accuracy table on the authors' (or your own) data."""
    from langboot.data import read_bag_dataset, read_corpus
    from langboot.experiments import paper_conditions

    corpus = read_corpus(data)
    extras = {}
    extra_files: dict[str, str] = {}
    for spec in extra or []:
        name, sep, file = spec.partition("=")
        p = Path(file if sep else spec)
        key = name if sep else p.name.removesuffix("_aff_bag.txt")
        extras[key] = read_bag_dataset(p, corpus.schema)
        extra_files[key] = str(p)
    if iterated is not None:
        from langboot.experiments.iterate import reproduce_extras

        extras.update(reproduce_extras(iterated, corpus.schema))
    with progress_bar() as update:
        result = paper_conditions(corpus, extra=extras, structure_score=structure_score.value, word_prior=word_prior,
                                  progress=lambda d, t: update("learning the networks", d, t))
    result = dataclasses.replace(result, sources={**result.sources, **extra_files})
    from langboot.experiments.paper import beside_paper, compare_accuracy

    paper = beside_paper(compare_accuracy(result))
    if json_out:
        emit_json("reproduce", result, output, paper=paper)
        return
    with recording(output):
        console.print(accuracy_table(result))
        print_paper(paper, "Table VI beside the paper")
        console.print(
            f"[dim]{result.n_instructions} instructions; learned with K2/{result.structure_score.upper()}, "
            f"word CPTs {result.word_prior}; data: {corpus.root}[/]"
        )
        console.print("[dim]files: " + escape("; ".join(f"{k} {v}" for k, v in result.sources.items())) + "[/]",
                      soft_wrap=True)


@dataclass(frozen=True)
class LearnSummary:
    """What ``langboot learn`` did (its ``--json`` result)."""
    descriptions: str
    n_examples: int
    n_arcs: int
    with_affordances: bool
    output: str
    bif: str | None
    refusal_threshold: float | None


@app.command()
@handle_errors
def learn(
    data: DataOpt,
    output: Annotated[Path, typer.Option("--output", "-o", help="Model file to write (JSON).")],
    descriptions: Annotated[
        str, typer.Option(help="labeled, recognized, or the name of a *_aff_bag.txt file in data/.")
    ] = "labeled",
    affordances: Annotated[
        bool, typer.Option("--affordances/--no-affordances",
                           help="Let words attach to affordance nodes (--no-affordances: the paper's baseline).")
    ] = True,
    structure_score: ScoreOpt = Score.bic,
    word_prior: PriorOpt = "ml",
    bif: Annotated[Path | None, typer.Option(
        help="Also export the network as BIF for pgmpy/pyAgrum (its seen_* nodes: see the file).")] = None,
    false_refusal_rate: Annotated[float, typer.Option(
        "--false-refusal-rate", min=0.0, max=0.5,
        help="Share of the robot's own held-out descriptions the refusal threshold may refuse (docs/refusal.md).",
    )] = 0.02,
    force: ForceOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Learn structure and parameters, calibrate the refusal threshold, and save the model as JSON."""
    from langboot.bn import Prior, WordAffordanceModel
    from langboot.cli._outputs import output_file
    from langboot.data import read_corpus

    output_file(output, "model", inputs=[data], force=force)  # a bad path fails now, not after the work
    if bif is not None:
        output_file(bif, "bif", inputs=[data, output], force=force, option="--bif")
    corpus = read_corpus(data)
    dataset = corpus.get(descriptions)
    model = WordAffordanceModel(with_affordances=affordances, structure_score=structure_score.value,
                                word_prior=Prior.parse(word_prior)).fit(dataset)
    try:
        model.calibrate_refusal(dataset, false_refusal_rate=false_refusal_rate)
    except ValueError as exc:  # too little experience to hold any out: the paper's rule applies
        console.print(f"[yellow]no refusal threshold: {escape(str(exc))}; requests are refused only at "
                      "probability 0[/]", soft_wrap=True)
    model.save(output)
    if bif is not None:
        model.write_bif(bif)  # with its settings; unseen configurations as constraint nodes
    thr = -math.inf if model.refusal_ is None else model.refusal_.threshold
    summary = LearnSummary(descriptions, len(dataset), len(model.structure_.arcs), affordances, str(output),
                           None if bif is None else str(bif), thr if math.isfinite(thr) else None)
    if json_out:
        emit_json("learn", summary)
        return
    console.print(f"learned from {len(dataset)} examples ({descriptions}): {summary.n_arcs} arcs -> {output}")
    if model.refusal_ is not None:
        console.print(f"refusal threshold {thr:.2f} (refuses {false_refusal_rate:.1%} of the robot's own held-out "
                      f"descriptions, {model.refusal_.n_folds}-fold)")


@app.command()
@handle_errors
def structure(model: ModelOpt, json_out: JsonOpt = False, output: OutputOpt = None) -> None:
    """Show the learned structure: each word and its parents, the groups, the affordance arcs."""
    from langboot.bn import WordAffordanceModel
    from langboot.experiments.structure import summarize_structure

    s = summarize_structure(WordAffordanceModel.load(model))
    if json_out:
        emit_json("structure", s, output)
        return
    with recording(output):
        t = Table(title="Words and their parents")
        t.add_column("word")
        t.add_column("parents")
        for w, ps in s.words.items():
            t.add_row(w, ", ".join(ps) if ps else "[dim](none)[/]")
        console.print(t)
        g = Table(title="Words grouped by parent set")
        g.add_column("parents")
        g.add_column("words")
        for grp in s.groups:
            g.add_row("{" + ", ".join(grp.parents) + "}", " ".join(grp.words))
        console.print(g)
        console.print("[bold]Affordance arcs[/]")
        for p, c in s.affordance_arcs:
            console.print(f"  {p} -> {c}")
        if not s.affordance_arcs:
            console.print("  (none)")


def _objects(model, objects: list[str]):
    from langboot.tasks import TableObject

    if not objects:
        raise ValueError("put at least one object on the table, e.g. --object 'green2 small box'")
    return [TableObject.parse(o, model.schema_) for o in objects]


@app.command()
@handle_errors
def instruct(
    model: ModelOpt,
    objects: ObjectOpt,
    instruction: Annotated[str | None, typer.Argument(help="The instruction, e.g. 'rises yellow'.")] = None,
    audio: Annotated[
        Path | None, typer.Option("--audio", help="A spoken instruction (WAV/FLAC) instead of typed words.")
    ] = None,
    lattice: Annotated[
        bool, typer.Option("--lattice/--no-lattice", help="With --audio: rescore the lattice's N-best list (default; "
                                                          "only for audio up to max_lattice_seconds) or the 1-best.")
    ] = True,
    n_best: Annotated[int, typer.Option("--n-best", min=1, help="With --audio: hypotheses to rescore.")] = 10,
    k: Annotated[int, typer.Option("--k", "-k", min=1, help="How many (action, object) pairs to show.")] = 5,
    json_out: JsonOpt = False,
    output: OutputOpt = None,
) -> None:
    """Follow an instruction with the objects on the table (paper eq. 2)."""
    from langboot.bn import WordAffordanceModel
    from langboot.tasks import follow_instruction

    m = WordAffordanceModel.load(model)
    objs = _objects(m, objects)
    if audio is not None and instruction is not None:
        raise ValueError("give either a typed INSTRUCTION or --audio, not both")
    spoken = None
    if audio is not None:
        from langboot.experiments.spoken import interpret_audio

        spoken = interpret_audio(m, objs, audio, lattice=lattice, n_best=n_best)
        instruction = spoken.text
    if instruction is None or not instruction.strip():
        raise ValueError("the instruction is empty: say what to do, e.g. 'grasp the ball'")
    result = follow_instruction(m, objs, instruction)
    if json_out:
        from langboot._json import to_jsonable

        emit_json("instruct", {**(to_jsonable(spoken) if spoken else {}), **to_jsonable(result)}, output)
        return
    with recording(output):
        _print_instruction(result, spoken, instruction, k)


def _print_instruction(result, spoken, instruction: str, k: int) -> None:
    if spoken is not None:
        console.print("[bold]heard[/] (N-best, rescored with the objects on the table):")
        for h in spoken.rescored.hypotheses:
            console.print(f"  {h.asr_p:.3f} -> {h.score:.3g}  {h.text}")
        console.print(f"[bold]using[/] {instruction!r}")
        if spoken.note:
            console.print(f"[yellow]{escape(spoken.note)}[/]", soft_wrap=True)
    from langboot.cli._words import print_words

    print_words(result.mapped, result.ignored, result.suggestions)
    if result.refusal is not None:
        console.print(f"[bold red]refused:[/] {escape(result.refusal)}")
        return
    if result.impossible:
        if result.judgement is not None:
            console.print(f"[bold red]{result.verdict}:[/] {escape(result.judgement.reason)}", soft_wrap=True)
            return
        why = (
            "these words contradict what the robot has learned"
            if result.inconsistent
            else "no action on these objects fits the words"
        )
        console.print(f"[bold red]impossible in this context:[/] {why}")
        return
    if result.judgement is not None:
        console.print(f"[green]possible:[/] {escape(result.judgement.reason)}", soft_wrap=True)
    from langboot.data import tokenize

    said = [w for w in tokenize(instruction) if w not in result.ignored]  # in the order said
    t = Table(title=f"p(action, object | {' '.join(said)!r})")
    t.add_column("#", justify="right")
    t.add_column("action")
    t.add_column("object")
    t.add_column("p", justify="right")
    for i, c in enumerate(result.k_best(k), 1):
        t.add_row(str(i), c.action, str(c.object), f"{c.probability:.4f}")
    console.print(t)


@app.command()
@handle_errors
def rescore(
    model: ModelOpt,
    objects: ObjectOpt,
    hypotheses: Annotated[
        list[str],
        typer.Option("--hypothesis", "-H", help="'words:probability' from the recognizer (repeatable)."),
    ],
    json_out: JsonOpt = False,
    output: OutputOpt = None,
) -> None:
    """Rescore a recognizer's N-best list with the objects in context (paper eq. 3)."""
    from langboot.bn import WordAffordanceModel
    from langboot.tasks import rescore as run

    m = WordAffordanceModel.load(model)
    objs = _objects(m, objects)
    result = run(m, objs, hypotheses)
    if json_out:
        emit_json("rescore", result, output)
        return
    with recording(output):
        t = Table(title="N-best rescoring with context")
        t.add_column("hypothesis")
        t.add_column("p(W)", justify="right")
        for o in objs:
            t.add_column(str(o), justify="right")
        t.add_column("score", justify="right")
        best = result.best
        for h in result.hypotheses:
            mark = " *" if best is not None and h is best else ""
            t.add_row(h.hypothesis.text + mark, f"{h.hypothesis.probability:.3f}",
                      *[f"{p:.3g}" for p in h.per_object], f"{h.score:.3g}")
        console.print(t)
        for h in result.hypotheses:
            if h.out_of_vocabulary:
                console.print(f"[yellow]{h.hypothesis.text!r}: not in the vocabulary:[/] "
                              f"{' '.join(h.out_of_vocabulary)}")
        if best is None:
            console.print("[bold red]impossible in this context:[/] no hypothesis fits the objects on the table")
        else:
            console.print(f"best: [bold]{best.hypothesis.text}[/]")
