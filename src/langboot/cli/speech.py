"""CLI commands of the speech part (registered on import): ``speech build``, ``speech score``, ``listen``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from langboot.cli import app
from langboot.cli._common import (
    DEFAULT_JOBS,
    DataOpt,
    JobsOpt,
    JsonOpt,
    OutputOpt,
    State,
    emit_json,
    handle_errors,
    n_jobs,
    recording,
)
from langboot.cli._common import console as _console
from langboot.cli._common import err_console as _err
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
    settings = BuildSettings(
        voices=tuple(v.strip() for v in voices.split(",") if v.strip()),
        wpm=wpm, snr_db=snr if noise else None, seed=seed, n_best=n_best, lattice=lattice,
    )
    workers = n_jobs(jobs)
    with Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
        TimeRemainingColumn(), console=_err, transient=False, disable=State.quiet,
    ) as bar:
        task = bar.add_task("recognizing", total=len(labeled))
        result = build_corpus(
            labeled, out, settings=settings, n_jobs=workers, cache_dir=cache, corpus=corpus,
            mllr_iterations=mllr_iterations,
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
    """Word accuracy and bag-of-words rates (METHOD section 8), next to the paper's."""
    from langboot.data import read_corpus
    from langboot.experiments.speech_scores import score_recognizers

    rows, calib = score_recognizers(read_corpus(data), build_dir)
    if as_json:
        d: dict[str, object] = {k.strip(): v for k, v in rows.items()}
        if calib is not None:
            d["confidence_calibration"] = calib
        emit_json("speech score", d, output)
        return
    with recording(output):
        _print_scores(rows, calib, data, build_dir)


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
    n_best: Annotated[int, typer.Option("--n-best", help="Distinct hypotheses to show.")] = 5,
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
        emit_json("listen", {"text": r.text, "duration": r.duration, **r.to_dict()}, output)
        return
    with recording(output):
        _print_heard(r, lattice, min_confidence)


def _print_heard(r, lattice: bool, min_confidence: float) -> None:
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
    import json

    from rich.progress import Progress

    from langboot.data import read_corpus
    from langboot.experiments.speech_evidence import hear_instructions, word_evidence_experiment
    from langboot.speech.corpus import BuildSettings, confidence_matrix, read_utterances

    corpus = read_corpus(data)
    build = read_corpus(build_dir)
    if corpus.instructions is None:
        raise LangbootError(f"{data}: no instructions (data/instructions_judgement.txt)")
    recognized = build.recognized
    utterances = read_utterances(build_dir)
    if len(utterances) != len(recognized):
        raise LangbootError(f"{build_dir}: {len(utterances)} utterances but {len(recognized)} recognized rows")
    conf = confidence_matrix(utterances, recognized.schema.word_names)
    settings_file = json.loads((build_dir / "speech" / "settings.json").read_text(encoding="utf-8"))
    s = settings_file["settings"]
    settings = BuildSettings(
        voices=tuple(s["voices"]), wpm=int(s["wpm"]), snr_db=s["snr_db"], seed=int(s["seed"]),
        n_best=int(s["n_best"]), lattice=True, mllr=dict(s.get("mllr") or {}),
    )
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
    json_out: JsonOpt = False,
) -> None:
    """Speak a text with an espeak-ng voice into a WAV file (to listen to, or to `listen`/`instruct --audio`)."""
    require_extra("speech", *SPEECH_MODULES)
    from langboot.speech import EspeakSynthesizer, write_wav

    if not text.strip():
        raise LangbootError("nothing to say: the text is empty")
    audio = EspeakSynthesizer(voice=voice, wpm=wpm, snr_db=snr, seed=seed).synthesize(text)
    write_wav(output, audio)
    if json_out:
        emit_json("speech say", {"output": str(output), "seconds": len(audio) / 16000, "voice": voice})
        return
    _console.print(f"{len(audio) / 16000:.2f} s of speech ({voice}) -> {output}")
