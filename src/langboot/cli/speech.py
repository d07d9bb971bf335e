"""CLI commands of the speech part (registered on import): ``speech build``, ``speech score``, ``listen``."""

import enum
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from langboot.cli import app
from langboot.cli._common import (
    DEFAULT_JOBS,
    DataOpt,
    ForceOpt,
    JobsOpt,
    JsonOpt,
    OutputOpt,
    State,
    emit_json,
    handle_errors,
    n_jobs,
    print_paper,
    recording,
)
from langboot.cli._common import console as _console
from langboot.cli._common import err_console as _err
from langboot.cli.sweep import DaskWorkersOpt, SchedulerOpt
from langboot.errors import LangbootError, require_extra

SPEECH_MODULES = ("pocketsphinx", "soundfile", "jiwer")

speech_app = typer.Typer(
    name="speech",
    help="Spoken descriptions: synthesize and recognize a corpus, score the recognizer.",
    no_args_is_help=True,
)
app.add_typer(speech_app, name="speech")

def _pct(x: float | int | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f}%"


@speech_app.command("build")
@handle_errors
def build(
    data: DataOpt,
    out: Annotated[Path, typer.Option("--output", "-o", help="Output folder (authors' layout + speech/).")],
    voices: Annotated[
        str, typer.Option(help="espeak-ng voices, comma separated; they take turns over each experiment.")
    ] = "en-us+m3,en-us+f3",
    wpm: Annotated[int, typer.Option(help="Speaking rate, words per minute.")] = 150,
    snr: Annotated[float, typer.Option(help="Pink noise SNR in dB.")] = 25.0,
    noise: Annotated[bool, typer.Option("--noise/--no-noise", help="Add pink noise at --snr.")] = True,
    seed: Annotated[int, typer.Option(help="Noise seed.")] = 0,
    jobs: JobsOpt = DEFAULT_JOBS,
    lattice: Annotated[
        bool, typer.Option("--lattice/--no-lattice", help="N-best lists and word confidences from lattices (slower).")
    ] = False,
    n_best: Annotated[
        int, typer.Option("--n-best", min=1, help="Distinct hypotheses per utterance (with --lattice).")
    ] = 10,
    lattice_wbeam: Annotated[
        float | None,
        typer.Option("--lattice-wbeam", help="pocketsphinx word-exit beam of the lattice pass (default 7e-29; "
                                             "1e-20 makes lattices ~3x faster)."),
    ] = None,
    limit: Annotated[int, typer.Option(min=0, help="Only the first N labeled rows (0: all).")] = 0,
    cache: Annotated[Path | None, typer.Option(help="Utterance cache folder (default OUT/cache).")] = None,
    mllr_iterations: Annotated[
        int,
        typer.Option(
            "--mllr-iterations",
            help="Unsupervised MLLR iterations, one transform per voice (needs Debian's sphinxtrain, "
            "sphinxbase-utils and pocketsphinx packages).",
        ),
    ] = 0,
    mllr_subset: Annotated[
        int,
        typer.Option(
            "--mllr-subset", min=0,
            help="Estimate each MLLR transform from N utterances per voice (the passes before the last "
            "recognize only those); 0 = all.",
        ),
    ] = 0,
    decoder: Annotated[
        list[str] | None,
        typer.Option(
            "--decoder",
            help="NAME=VALUE pocketsphinx search setting (beam, wbeam, pbeam, lpbeam, lponlybeam, maxhmmpf, "
            "maxwpf, topn); repeatable.",
        ),
    ] = None,
    adapt_decoder: Annotated[
        list[str] | None,
        typer.Option(
            "--adapt-decoder",
            help="NAME=VALUE search setting of the passes that only feed an MLLR transform (all but the "
            "last; default: those of --decoder); repeatable.",
        ),
    ] = None,
    scheduler: SchedulerOpt = None,
    dask_workers: DaskWorkersOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Speak and recognize every labeled description; write a recognized corpus."""
    require_extra("speech", *SPEECH_MODULES)
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from langboot.data import read_corpus
    from langboot.speech.corpus import BuildSettings, build_corpus, transcripts
    from langboot.speech.scoring import bag_scores, word_accuracy

    corpus = read_corpus(data)
    labeled = corpus.labeled
    if limit:
        labeled = labeled.subset(range(min(limit, len(labeled))))
    searches: dict[str, dict[str, float]] = {"--decoder": {}, "--adapt-decoder": {}}
    for option, items in (("--decoder", decoder), ("--adapt-decoder", adapt_decoder)):
        for item in items or []:
            name, sep, value = item.partition("=")
            try:
                searches[option][name.strip()] = float(value)
            except ValueError:
                sep = ""
            if not sep:
                raise ValueError(f"{option} takes NAME=VALUE with a number (e.g. beam=1e-40); got {item!r}")
    settings = BuildSettings(
        voices=tuple(v.strip() for v in voices.split(",") if v.strip()),
        wpm=wpm, snr_db=snr if noise else None, seed=seed, n_best=n_best, lattice=lattice,
        decoder=searches["--decoder"], lattice_wbeam=lattice_wbeam, adapt_decoder=searches["--adapt-decoder"],
    )
    from langboot.cli._outputs import check_cache, folder_in_place
    from langboot.cli.sweep import backend

    check_cache(cache, inputs=[data])  # the cache is written: never inside the data
    ctx, workers = backend(scheduler, dask_workers, n_jobs(jobs))
    with ctx, Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
        TimeRemainingColumn(), console=_err, transient=False, disable=State.quiet,
    ) as bar:
        task = bar.add_task("recognizing", total=len(labeled))
        with folder_in_place(out, "speech-build", inputs=[data], option="--output"):
            result = build_corpus(
                labeled, out, settings=settings, n_jobs=workers, cache_dir=cache, corpus=corpus,
                mllr_iterations=mllr_iterations, mllr_subset=mllr_subset or None,
                progress=lambda done, total: bar.update(task, completed=done, total=total),
                on_stage=lambda text: bar.update(task, description=text, completed=0),
            )
    refs, hyps = transcripts(result.utterances)
    acc = word_accuracy(refs, hyps)
    bags = bag_scores([frozenset(r) for r in refs], result.recognized.bags())
    if json_out:
        emit_json("speech build", {
            "output": str(out), "n_utterances": len(result.utterances), "n_computed": result.n_computed,
            "n_cached": result.n_cached, "seconds": result.seconds, "jobs": workers,
            "word_accuracy": acc.accuracy, "bags": bags,
            "passes": [{"index": p.index, "word_accuracy": p.word_accuracy} for p in result.passes]})
        return
    _console.print(
        f"{len(result.utterances)} utterances ({result.n_computed} computed, {result.n_cached} from cache) "
        f"in {result.seconds:.1f} s with {workers} process(es)",
        soft_wrap=True,
    )
    _console.print(
        f"word accuracy {_pct(acc.accuracy)}; bags: {_pct(bags.correct)} correct, "
        f"{_pct(bags.false_rejection)} FR, {_pct(bags.false_acceptance)} FA "
        f"(paper: 83.9% / 82.7%, 8.9% FR, 8.3% FA)",
        soft_wrap=True,
    )
    if len(result.passes) > 1:
        _console.print(
            "word accuracy by pass: "
            + ", ".join(f"{'no MLLR' if p.index == 0 else f'MLLR {p.index}'} {_pct(p.word_accuracy)}"
                        + (f" ({p.n_utterances} utterances)" if p.n_utterances != len(result.utterances) else "")
                        for p in result.passes),
            soft_wrap=True,
        )
    _console.print(f"recognized corpus written to {out}", soft_wrap=True)


@speech_app.command("score")
@handle_errors
def score(
    data: DataOpt,
    build_dir: Annotated[
        Path | None, typer.Option("--build", help="Output folder of `langboot speech build` to score.")
    ] = None,
    as_json: JsonOpt = False,
    output: OutputOpt = None,
) -> None:
    """Word accuracy and bag-of-words rates (docs/method.md#speech-scoring), next to the paper's."""
    from langboot.data import read_corpus
    from langboot.experiments.speech_scores import recognizer_comparison, score_recognizers

    corpus = read_corpus(data)
    rows, calib = score_recognizers(corpus, build_dir)
    paper = recognizer_comparison(rows, len(corpus.schema.word_names))
    if as_json:
        d: dict[str, object] = {k.strip(): v for k, v in rows.items()}
        if calib is not None:
            d["confidence_calibration"] = calib
        emit_json("speech score", d, output, paper=paper)
        return
    with recording(output):
        _print_scores(rows, calib, data, build_dir)
        if paper.figures:
            print_paper(paper, "Beside the paper (Sec. V-C)")


def _print_scores(rows, calib, data, build_dir) -> None:
    table = Table(
        title="Recognizer: word accuracy and bag-of-words rates",
        caption="bags: pooled over utterances, normalised by the union of unique words; "
        "vocab ok: over the 49 words",
    )
    for col in ("source", "n", "word acc", "bag ok", "FR", "FA", "vocab ok"):
        table.add_column(col, justify="left" if col == "source" else "right", no_wrap=True)
    for name, r in rows.items():
        acc = r["word_accuracy"]
        table.add_row(
            name, str(r["n"]), _pct(acc), _pct(r["bag_correct"]),
            _pct(r["false_rejection"]), _pct(r["false_acceptance"]), _pct(r["vocabulary_accuracy"]),
        )
    _console.print(table)
    notes = []
    if "authors" in rows:
        notes.append(f"authors = {data}, its recognized rows paired to the labels")
    if build_dir is not None:
        notes.append(f"langboot = {build_dir}")
    if notes:
        _console.print("; ".join(notes), soft_wrap=True)
    if calib is not None:
        _console.print(
            f"word confidences of {calib['n']} utterances: Brier score {calib['brier']:.4f}, "
            f"expected calibration error {calib['expected_calibration_error']:.4f}",
            soft_wrap=True,
        )


@app.command("listen")
@handle_errors
def listen(
    audio: Annotated[Path, typer.Argument(help="A WAV or FLAC file (any rate, any channels).")],
    n_best: Annotated[int, typer.Option("--n-best", min=1, help="Distinct hypotheses to show.")] = 5,
    lattice: Annotated[
        bool, typer.Option("--lattice/--no-lattice", help="N-best list and word confidences from the lattice.")
    ] = True,
    mllr: Annotated[Path | None, typer.Option(help="A speaker's MLLR transform for pocketsphinx.")] = None,
    min_confidence: Annotated[float, typer.Option(help="Show word confidences at least this large.")] = 0.01,
    json_out: JsonOpt = False,
    output: OutputOpt = None,
) -> None:
    """Recognize a spoken description or instruction: words, N-best list, confidences."""
    require_extra("speech", *SPEECH_MODULES)
    from langboot.speech.recognizer import recognize_file

    r = recognize_file(audio, n_best=n_best, lattice=lattice, mllr=mllr)
    if json_out:
        from langboot._json import to_jsonable

        emit_json("listen", {"text": r.text, "duration": r.duration, **to_jsonable(r)}, output)
        return
    with recording(output):
        _print_heard(r, lattice, min_confidence)


def _print_heard(r, lattice: bool, min_confidence: float) -> None:
    if r.note:
        _console.print(f"[yellow]{escape(r.note)}[/]", soft_wrap=True)
    _console.print(f"[bold]heard:[/] {r.text or '(nothing)'}   ({r.duration:.2f} s of audio)",
                   soft_wrap=True)
    if lattice:
        t = Table(title="N-best (distinct hypotheses, probabilities normalised over the list)")
        t.add_column("#", justify="right")
        t.add_column("p", justify="right")
        t.add_column("hypothesis")
        for i, (words, p) in enumerate(r.nbest, start=1):
            t.add_row(str(i), f"{p:.3f}", " ".join(words))
        _console.print(t)
    if r.confidences is not None:
        shown = sorted(((p, w) for w, p in r.confidences.items() if p >= min_confidence), reverse=True)
        _console.print("[bold]word confidences[/] (p that the word was said): " +
                       ", ".join(f"{w} {p:.2f}" for p, w in shown), soft_wrap=True)


@speech_app.command("evidence")
@handle_errors
def evidence(
    data: DataOpt,
    build_dir: Annotated[
        Path, typer.Option("--build", help="A `langboot speech build --lattice` folder (1-best bags + confidences).")
    ],
    jobs: JobsOpt = DEFAULT_JOBS,
    heard: Annotated[
        bool, typer.Option("--heard/--no-heard", help="Also speak and recognize the instructions "
                                                      "(--no-heard: the learning part only).")
    ] = True,
    as_json: JsonOpt = False,
    output: OutputOpt = None,
) -> None:
    """Word confidences as soft evidence vs 1-best bags, for learning and for inference."""
    require_extra("speech", *SPEECH_MODULES)

    from rich.progress import Progress

    from langboot.data import read_corpus
    from langboot.experiments.speech_evidence import hear_instructions, word_evidence_experiment
    from langboot.speech.corpus import confidence_matrix, read_build_settings, read_utterances

    corpus = read_corpus(data)
    build = read_corpus(build_dir)
    if corpus.instructions is None:
        raise LangbootError(f"{data}: no instructions (data/instructions_judgement.txt)")
    recognized = build.recognized
    utterances = read_utterances(build_dir)
    if len(utterances) != len(recognized):
        raise LangbootError(f"{build_dir}: {len(utterances)} utterances but {len(recognized)} recognized rows")
    conf = confidence_matrix(utterances, recognized.schema.word_names)
    settings = read_build_settings(build_dir)  # hardened reader
    heard_utts = None
    if heard:
        with Progress(console=_err, transient=True, disable=State.quiet) as bar:
            task = bar.add_task("hearing the instructions", total=len(settings.voices) * len(corpus.instructions))
            heard_utts = hear_instructions(
                corpus.instructions, settings, cache_dir=build_dir / "cache", n_jobs=n_jobs(jobs),
                progress=lambda done, total: bar.update(task, completed=done, total=total),
            )
    training = {"labeled": corpus.labeled, "recognized (langboot)": recognized}
    result = word_evidence_experiment(
        corpus.instructions, training, recognized, conf, heard_utts, n_voices=len(settings.voices)
    )
    if as_json:
        emit_json("speech evidence", result, output)
        return
    with recording(output):
        _print_evidence(result, settings)


def _print_evidence(result, settings) -> None:
    t = Table(title="Learning on the recognized descriptions (typed instructions)")
    for col in ("word evidence in training", "soft", "hard", "arcs"):
        t.add_column(col, justify="right" if col != "word evidence in training" else "left")
    for key, label in (("bags", "1-best bags (paper)"), ("confidences", "word confidences")):
        r = getattr(result.learning, key)
        t.add_row(label, f"{r.soft:.3f}", f"{r.hard:.3f}", str(result.learning.arcs[key]))
    _console.print(t)
    if result.inference is not None:
        t = Table(title=f"Heard instructions ({len(settings.voices)} voices; "
                        f"word accuracy {100 * result.heard_word_accuracy:.1f}%)")
        t.add_column("trained on")
        for col in ("typed soft", "typed hard", "1-best soft", "1-best hard", "confid. soft", "confid. hard"):
            t.add_column(col, justify="right")
        for name, r in result.inference.items():
            t.add_row(name, *[f"{getattr(getattr(r, k), m):.3f}" for k in ("typed", "one_best", "confidences")
                              for m in ("soft", "hard")])
        _console.print(t)


@speech_app.command("say")
@handle_errors
def say(
    text: Annotated[str, typer.Argument(help="What to say, e.g. 'the robot rises the yellow ball'.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="WAV file to write (16 kHz mono).")],
    voice: Annotated[str, typer.Option(help="espeak-ng voice, e.g. en-us+m3 or en-us+f3.")] = "en-us+m3",
    wpm: Annotated[int, typer.Option(help="Speaking rate, words per minute.")] = 150,
    snr: Annotated[float | None, typer.Option(help="Add pink noise at this SNR in dB.")] = None,
    seed: Annotated[int, typer.Option(min=0, help="Noise seed.")] = 0,
    force: ForceOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Speak a text with an espeak-ng voice into a WAV file (to listen to, or to `listen`/`instruct --audio`)."""
    require_extra("speech", *SPEECH_MODULES)
    from langboot.cli._outputs import output_file
    from langboot.speech import EspeakSynthesizer, write_wav

    output_file(output, "wav", force=force)
    if not text.strip():
        raise LangbootError("nothing to say: the text is empty")
    audio = EspeakSynthesizer(voice=voice, wpm=wpm, snr_db=snr, seed=seed).synthesize(text)
    write_wav(output, audio)
    if json_out:
        emit_json("speech say", {"output": str(output), "seconds": len(audio) / 16000, "voice": voice})
        return
    _console.print(f"{len(audio) / 16000:.2f} s of speech ({voice}) -> {output}")


class ContextScoreOpt(enum.StrEnum):
    """The ``--context-score`` of ``speech iterate`` (langboot.tasks.context)."""

    joint = "joint"
    ratio = "ratio"
    prior = "prior"


@speech_app.command("iterate")
@handle_errors
def iterate_cmd(
    build_dir: Annotated[
        Path, typer.Option("--build", help="A `langboot speech build --lattice` folder (N-best lists).")
    ],
    out: Annotated[Path, typer.Option("-o", "--output", help="Folder for the iterated corpus (authors' layout).")],
    rounds: Annotated[int, typer.Option(min=0, help="At most this many rescoring rounds.")] = 5,
    soft: Annotated[bool, typer.Option("--soft", help="Learn from the weights as expected counts.")] = False,
    lam: Annotated[
        float | None, typer.Option("--lambda", help="Context weight (default: chosen by held-out likelihood).")
    ] = None,
    folds: Annotated[int, typer.Option(help="Cross-fitting folds of experiments (1: in-sample).")] = 5,
    asr_floor: Annotated[float, typer.Option("--asr-floor", help="Weight kept by the recognizer's posterior.")] = 0.0,
    anneal: Annotated[int, typer.Option(min=0, help="Rounds over which lambda grows to its value.")] = 0,
    control: Annotated[
        bool, typer.Option("--control", help="Rescore with the affordances of a random other experiment.")
    ] = False,
    seed: Annotated[int, typer.Option(help="Seed of the fold split and the control.")] = 0,
    context_score: Annotated[
        ContextScoreOpt,
        typer.Option("--context-score", help="joint: p_ASR * p(W|X)^lambda; ratio: p_ASR * (p(W|X) / p(W))^lambda "
                                              "(the context without the word prior); prior: p_ASR * p(W)^lambda "
                                              "(the word prior without context)."),
    ] = ContextScoreOpt.joint,
    study: Annotated[
        bool, typer.Option("--study", help="Also run the whole study: soft and hard, controls, in-sample, "
                                           "ASR floor, 5 seeds (written to OUT/iterate/study.json).")
    ] = False,
    impossible_build: Annotated[
        Path | None, typer.Option("--impossible-build", help="With --study: a lattice build of the demo world, "
                                                             "iterated too, for the impossible requests.")
    ] = None,
    jobs: JobsOpt = DEFAULT_JOBS,
    as_json: JsonOpt = False,
) -> None:
    """Rescore the training descriptions' N-best lists with what the robot did and saw, relearn, repeat."""

    from langboot.cli._outputs import folder_in_place
    from langboot.experiments.iterate import (
        IterateSettings,
        iterate,
        iterate_study,
        load_spoken_corpus,
        write_iterated,
        write_study,
    )

    # Checked before the work (a bad path fails at once, not after minutes); marked complete when written.
    with folder_in_place(out, "iterated-corpus", inputs=[build_dir, impossible_build]):
        spoken = load_spoken_corpus(build_dir)
        settings = IterateSettings(rounds=rounds, soft=soft, lam=lam, folds=folds, asr_floor=asr_floor,
                                   anneal=anneal, control=control, seed=seed,
                                   context_score=context_score.value)
        with _err.status("iterating") as status:
            st = None
            if study:
                other = None if impossible_build is None else load_spoken_corpus(impossible_build)
                st = iterate_study(spoken, rounds=rounds, seeds=tuple(range(seed, seed + 5)), impossible_spoken=other,
                                   n_jobs=n_jobs(jobs), progress=lambda s: status.update(f"study: {s}"),
                                   context_score=context_score.value)
            # The study's main runs use the default settings: reuse them when they match.
            same = st is not None and settings == IterateSettings(rounds=rounds, soft=soft, seed=seed,
                                                                  context_score=context_score.value)
            result = st.runs["soft" if soft else "hard"] if same and st is not None else \
                iterate(spoken, settings, progress=lambda s: status.update(s))
            write_iterated(result, spoken, out)
            if st is not None:
                write_study(st, out)
    if as_json:
        from langboot._json import to_jsonable

        d = to_jsonable(result)
        if st is not None:
            d["study"] = to_jsonable(st)
        emit_json("speech iterate", d)
        return
    for table in rounds_tables(result, title=f"Iterated context rescoring ({'soft' if soft else 'hard'})"):
        _console.print(table)
    if result.lambda_scores:
        _console.print("lambda by held-out log-likelihood on training experiments: " + ", ".join(
            f"{k:g}: {v:.1f}" for k, v in result.lambda_scores.items()) + f" -> {result.lam:g}", soft_wrap=True)
    for g in result.refusal_gaps:
        why = ", ".join(f"{w} heard {d['false']}x where not said" for w, d in g.words.items() if d["false"])
        moved = [w for w, d in g.words.items() if set(d["parents"]) != set(d["reference_parents"])]
        _console.print(escape(f"not refused (the transcriptions' model refuses it): {g.text!r}: possible under "
                              f"{g.configurations} training configurations; {why or 'no false word'}"
                              + (f"; other parents: {', '.join(moved)}" if moved else "")), soft_wrap=True)
    if st is not None:
        _console.print(study_table(st))
    _console.print(f"iterated corpus written to {out} (use it with --data {out})", soft_wrap=True)


def _acc_cells(le) -> list[str]:
    if le is None:
        return ["n/a"] * 4
    return [f"{d[m]:.3f}" for d in (le.with_affordances, le.without_affordances) for m in ("soft", "hard")]


def _refused(rf) -> str:
    return "n/a" if rf is None else f"{rf.refused}/{rf.n}; {rf.possible_refused}/{rf.possible_n}"


def rounds_tables(result, title: str) -> tuple[Table, Table]:
    """Per round: the transcripts against the truth, then what was learned from them."""
    t = Table(title=f"{title}: transcripts", caption="bag err = false rejections + false acceptances (words); "
              "fixed/broken: bags against the 1-best's; locked: wrong bags kept with weight >= 0.9; "
              "N-best oracle: each list's most accurate candidate, chosen with the truth")
    for col in ("round", "lambda", "word acc", "bag ok", "FR", "FA", "exact", "bag err", "changed", "fixed",
                "broken", "locked"):
        t.add_column(col, justify="right")
    for r in result.rounds:
        q, lk = r.transcripts, r.lock_in
        t.add_row("1-best" if r.round == 0 else str(r.round), f"{r.lam:g}", _pct(q.word_accuracy),
                  _pct(q.bag_correct), _pct(q.false_rejection), _pct(q.false_acceptance), _pct(q.bag_exact),
                  str(q.bag_errors), str(lk.changed), str(lk.fixed), str(lk.broken), str(lk.locked))
    orc = result.oracle
    if orc is not None:
        q = orc.transcripts
        t.add_row("N-best oracle", "", _pct(q.word_accuracy), _pct(q.bag_correct), _pct(q.false_rejection),
                  _pct(q.false_acceptance), _pct(q.bag_exact), str(q.bag_errors), "", "", "", "")
    u = Table(title=f"{title}: learning", caption="accuracy on the judged instructions; refused: impossible or "
              "contradictory requests answered 'impossible'; then possible ones refused too; struct: word parent "
              "sets that differ from the transcriptions' network")
    for col in ("round", "soft", "hard", "soft w/o aff", "hard w/o aff", "refused", "struct", "arcs"):
        u.add_column(col, justify="right")
    for r in result.rounds:
        rf = r.refusals
        u.add_row("1-best" if r.round == 0 else str(r.round), *_acc_cells(r.learning),
                  _refused(rf), str(len(r.structure_differences)), str(r.n_arcs))
    if orc is not None:
        u.add_row("N-best oracle", *_acc_cells(orc.learning), _refused(orc.refusals),
                  str(len(orc.structure_differences)), str(orc.n_arcs))
    ref = result.reference
    u.add_row("transcriptions", *_acc_cells(ref.learning),
              _refused(ref.refusals), "0", str(ref.n_arcs))
    return t, u


def study_table(study) -> Table:
    """Last round of every run of the study, and the seed spread."""
    t = Table(title="Study: last round of each run (seed 0) and the spread over seeds")
    for col in ("run", "lambda", "rounds", "bag err", "vs 1-best", "word acc", "soft", "hard", "refused", "locked"):
        t.add_column(col, justify="right" if col != "run" else "left")
    for name, r in study.runs.items():
        first, last = r.first.transcripts, r.last.transcripts
        le = r.last.learning
        t.add_row(name, f"{r.lam:g}", str(r.last.round), str(last.bag_errors),
                  f"{100 * (last.bag_errors / first.bag_errors - 1):+.1f}%" if first.bag_errors else "n/a",
                  _pct(last.word_accuracy),
                  "n/a" if le is None else f"{le.with_affordances['soft']:.3f}",
                  "n/a" if le is None else f"{le.with_affordances['hard']:.3f}",
                  _refused(r.last.refusals), str(r.last.lock_in.locked))
    for name, s in study.seeds.items():
        cells = [f"{s.mean(k):.3f} ± {s.std(k):.3f}" if k in s.values else "n/a" for k in ("soft", "hard")]
        t.add_row(f"{name}, {len(s.seeds)} seeds", f"{s.mean('lam'):.2f}", f"{s.mean('rounds'):.1f}",
                  f"{s.mean('bag_errors'):.0f} ± {s.std('bag_errors'):.0f}", "",
                  _pct(s.mean("word_accuracy")), *cells, "", "")
    for name, r in study.impossible_corpus.items():
        t.add_row(f"demo world {name}: 1-best", "", "0", str(r.first.transcripts.bag_errors), "",
                  _pct(r.first.transcripts.word_accuracy), "", "", _refused(r.first.refusals),
                  "")
        t.add_row(f"demo world {name}: iterated", f"{r.lam:g}", str(r.last.round), str(r.last.transcripts.bag_errors),
                  "", _pct(r.last.transcripts.word_accuracy), "", "",
                  _refused(r.last.refusals), "")
        t.add_row(f"demo world {name}: transcriptions", "", "", "0", "", "", "", "",
                  _refused(r.reference.refusals), "")
    return t
