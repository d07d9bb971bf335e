"""Building a recognized corpus: speak every labeled description, recognize it, bag it.

:func:`build_corpus` takes a labeled dataset (the authors' 1270 descriptions or the
project's own), rebuilds each description's sentence (docs/method.md#descriptions, see
:mod:`langboot.data.sentences`), has it said by one of the speakers (see
:func:`assign_voices`: the speakers take turns over the descriptions of each
experiment, so that both describe every experiment),
recognizes it and flattens the 1-best to a bag of words. Work runs in parallel through
:class:`joblib.Parallel` (:mod:`langboot._parallel`); every utterance's result is
cached under a content hash of (text, speaker and noise settings, recognizer settings,
package versions), written atomically as soon as its task returns, so a rerun is
instant and an interrupted run resumes.

Output folder (the authors' layout, so that ``--data OUT`` works everywhere)::

    OUT/config/networkDefinition.txt, OUT/config/affdata.txt
    OUT/data/<labeled name>_aff_bag.txt        the labeled bags (copied)
    OUT/data/sent-all_langboot_aff_bag.txt      the recognized bags
    OUT/data/instructions_judgement.txt         (copied when the input has it)
    OUT/speech/utterances.jsonl                 per row: text, voice, 1-best, N-best, confidences
    OUT/speech/settings.json                    what produced it
    OUT/cache/                                  one JSON file per utterance (content hash)
    OUT/cache/mllr/                             MLLR transforms (content hash), when adapting
    OUT/cache/audio/                            each spoken utterance, 16-bit FLAC (content hash)

Each sentence is synthesized once per speaker: the passes of an MLLR build and the
transform estimation read it back from ``cache/audio`` (16-bit samples: exactly what the
recognizer consumes, so every recognition is the same as with fresh synthesis; the WAV
files written for the MLLR tools can differ in the last bit, see :class:`AudioCache`).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from joblib import delayed

import langboot
from langboot._io import write_bytes_atomic, write_text_atomic
from langboot._json import to_jsonable
from langboot._parallel import check_n_jobs, effective_workers, run_tasks
from langboot.data.dataset import Dataset
from langboot.data.io import Corpus, write_corpus
from langboot.data.sentences import sentence_from_bag
from langboot.speech.recognizer import PocketsphinxRecognizer, Recognition, Recognizer
from langboot.speech.synthesis import (
    DEFAULT_VOICES,
    DEFAULT_WPM,
    EspeakSynthesizer,
    Synthesizer,
    espeak_version,
)

CACHE_FORMAT = 2  # 2: decoder state reset before every utterance
RECOGNIZED_NAME = "sent-all_langboot"
DEFAULT_SNR_DB = 25.0

ProgressCallback = Callable[[int, int], None]


@dataclass(frozen=True)
class BuildSettings:
    """Speakers and recognizer of a corpus build.

    Parameters
    ----------
    voices : tuple of str
        espeak-ng voices (see :func:`assign_voices`).
    wpm : int
        Speaking rate.
    snr_db : float or None
        Pink noise SNR in dB (None: clean speech).
    seed : int
        Noise seed.
    n_best : int
        N-best list length.
    lattice : bool
        Compute N-best lists and word confidences from lattices (about 6x slower).
    mllr : dict of str to str, optional
        voice -> MLLR transform file.
    decoder : dict of str to float, optional
        pocketsphinx search settings (``beam``, ``wbeam``, ``pbeam``, ``maxhmmpf``, ...)
        over its defaults; the accuracy/time trade-off is measured in
        ``benchmarks/bench_decoder.py``.
    lattice_wbeam : float, optional
        pocketsphinx's word-exit beam (``-wbeam``) of the lattice passes only (None: its
        default, 7e-29). pocketsphinx builds a grammar search's lattice from every word
        exit kept, in time that grows faster than their number: 1e-20 makes a lattice
        pass about 3x faster (6.1 s -> 1.9 s per utterance on a loaded machine, with
        the same 1-best on the sentence we timed). It applies to the search itself, so
        the 1-best of a lattice pass can differ from the plain pass's.
    adapt_decoder : dict of str to float, optional
        Search settings of the passes that only feed an MLLR transform (all passes but
        the last; empty: ``decoder``). Narrow beams there cost little: the transform is
        estimated from those hypotheses, and the last pass, which gives the result,
        keeps ``decoder`` (measured in benchmarks/README.md, "Speech build").
    """

    voices: tuple[str, ...] = DEFAULT_VOICES
    wpm: int = DEFAULT_WPM
    snr_db: float | None = DEFAULT_SNR_DB
    seed: int = 0
    n_best: int = 10
    lattice: bool = False
    mllr: dict[str, str] = field(default_factory=dict)
    decoder: dict[str, float] = field(default_factory=dict)
    lattice_wbeam: float | None = None
    adapt_decoder: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.voices:
            raise ValueError("the parameter voices of BuildSettings must name at least one voice")
        for param, search in (("decoder", self.decoder), ("adapt_decoder", self.adapt_decoder)):
            for name, value in search.items():
                if name not in DECODER_SETTINGS:
                    raise ValueError(
                        f"the parameter {param} of BuildSettings takes {', '.join(DECODER_SETTINGS)}; got {name!r}"
                    )
                if not (isinstance(value, int | float) and value > 0):
                    raise ValueError(f"{param} setting {name} must be a positive number; got {value!r}")
        if self.lattice_wbeam is not None and not 0 < self.lattice_wbeam < 1:
            raise ValueError(
                f"the parameter lattice_wbeam of BuildSettings must be in (0, 1); got {self.lattice_wbeam!r} instead"
            )

    def synthesizer(self, voice: str) -> EspeakSynthesizer:
        """The espeak-ng synthesizer of ``voice`` with these settings."""
        return EspeakSynthesizer(voice=voice, wpm=self.wpm, snr_db=self.snr_db, seed=self.seed)

    def recognizer(self, voice: str) -> PocketsphinxRecognizer:
        """The pocketsphinx recognizer for ``voice`` (its MLLR transform, when there is one)."""
        config = {k: (int(v) if k in _INT_SETTINGS else float(v)) for k, v in self.decoder.items()}
        if self.lattice and self.lattice_wbeam is not None:
            config["wbeam"] = self.lattice_wbeam  # the lattice passes' own word-exit beam wins
        return PocketsphinxRecognizer(
            n_best=self.n_best, lattice=self.lattice, mllr=self.mllr.get(voice), config=config or None,
        )


#: pocketsphinx search settings a build may change (beams are probabilities; the
#: ``max*`` limits counts of active HMMs / words per frame).
DECODER_SETTINGS = ("beam", "wbeam", "pbeam", "lpbeam", "lponlybeam", "maxhmmpf", "maxwpf", "topn")
_INT_SETTINGS = ("maxhmmpf", "maxwpf", "topn")


def mllr_subset_rows(voices: Sequence[str], per_voice: int | None) -> list[int]:
    """The rows whose hypotheses estimate the MLLR transforms: ``per_voice`` per voice.

    Evenly spaced over each voice's rows (so over the experiments and descriptions);
    all rows when ``per_voice`` is None or at least the voice's count.
    """
    if per_voice is None:
        return list(range(len(voices)))
    if per_voice < 1:
        raise ValueError(f"the parameter mllr_subset must be >= 1; got {per_voice}")
    rows: list[int] = []
    for v in dict.fromkeys(voices):
        mine = [i for i, x in enumerate(voices) if x == v]
        if per_voice >= len(mine):
            rows += mine
        else:
            pick = np.unique(np.round(np.linspace(0, len(mine) - 1, per_voice)).astype(int))
            rows += [mine[j] for j in pick]
    return sorted(rows)


def _spoken(text: str, synthesizer: Synthesizer) -> dict[str, Any]:
    """What decides an utterance's audio (part of both cache keys)."""
    return {
        "langboot": langboot.__version__,
        "text": text,
        "synthesizer": synthesizer.name,
        "espeak": espeak_version() if isinstance(synthesizer, EspeakSynthesizer) else None,
    }


def _content_hash(payload: dict[str, Any]) -> str:
    blob = json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(blob).hexdigest()


def cache_key(text: str, synthesizer: Synthesizer, recognizer: Recognizer) -> str:
    """Content hash of everything that decides an utterance's recognition."""
    return _content_hash({**_spoken(text, synthesizer), "format": CACHE_FORMAT, "recognizer": recognizer.settings})


class Cache:
    """One JSON file per key under ``root/ab/abcdef....json`` (written atomically)."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def _path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.json"

    def get(self, key: str) -> dict[str, Any] | None:
        """The cached value of ``key``, or ``None`` (absent or unreadable)."""
        from langboot._io import read_input_json
        from langboot.errors import DataFormatError, LimitExceededError

        path = self._path(key)
        if not os.path.lexists(path):
            return None
        try:
            value = read_input_json(path, what="cache entry")
        except (DataFormatError, LimitExceededError):
            return None  # a damaged entry is recomputed (and overwritten; a FIFO or device is refused then)
        return value if isinstance(value, dict) else None

    def put(self, key: str, value: dict[str, Any]) -> None:
        """Store ``value`` under ``key`` (atomically)."""
        write_text_atomic(self._path(key), json.dumps(value, sort_keys=True))


AUDIO_FORMAT = 1


def audio_key(text: str, synthesizer: Synthesizer) -> str:
    """Content hash of everything that decides an utterance's audio."""
    return _content_hash({**_spoken(text, synthesizer), "format": AUDIO_FORMAT})


class AudioCache:
    """Spoken utterances as 16-bit FLAC under ``root/ab/abcdef....flac`` (written atomically).

    Synthesis (espeak-ng, then pink noise by FFT) costs about half as much as decoding,
    and an MLLR build needs every sentence once per pass and once more for the
    transform: with this cache each is synthesized once. The samples are stored as the
    16-bit integers the recognizer converts them to anyway (``round(32767 x)``), so a
    cached utterance decodes exactly as a fresh one. The WAV files for the MLLR tools
    (written by libsndfile, which scales by 32768) can differ from fresh synthesis in the
    last bit, so a transform, and then a few hypotheses of the passes after it, can
    differ slightly (on the paper's corpus: 7 of 1270 final hypotheses, word accuracy
    85.69% against 85.67%).
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def _path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.flac"

    def speak(self, synthesizer: Synthesizer, text: str) -> np.ndarray:
        """The samples of ``text`` said by ``synthesizer`` (float64, 16 kHz), from the cache
        when they are there, else synthesized and stored. Always 16-bit values / 32767."""
        import io

        import soundfile as sf

        from langboot._io import read_input_bytes
        from langboot.errors import DataFormatError, LimitExceededError
        from langboot.speech.audio import SAMPLE_RATE

        path = self._path(audio_key(text, synthesizer))
        try:
            raw = read_input_bytes(path, what="cached audio") if os.path.lexists(path) else b""
            q, rate = sf.read(io.BytesIO(raw), dtype="int16", always_2d=False)
            if rate == SAMPLE_RATE and q.ndim == 1 and q.size:
                return q / 32767.0
        except (OSError, RuntimeError, sf.LibsndfileError, DataFormatError, LimitExceededError):
            pass  # absent or damaged: synthesized again (and overwritten)
        x = synthesizer.synthesize(text)
        q = np.round(np.clip(x, -1.0, 1.0) * 32767.0).astype(np.int16)
        buf = io.BytesIO()
        sf.write(buf, q, SAMPLE_RATE, format="FLAC", subtype="PCM_16")
        write_bytes_atomic(path, buf.getvalue())
        return q / 32767.0


# -- tasks --------------------------------------------------------------------------


def speak_and_recognize(
    synthesizer: Synthesizer, recognizer: Recognizer, text: str, audio: AudioCache | None = None
) -> Recognition:
    """Synthesize ``text`` (or read it from ``audio``) and recognize it."""
    samples = synthesizer.synthesize(text) if audio is None else audio.speak(synthesizer, text)
    return recognizer.recognize(samples)


def _recognize_chunk(
    jobs: Sequence[tuple[int, str, str]], settings: BuildSettings, audio_root: str | None = None
) -> list[tuple[int, dict[str, Any]]]:
    """One task: say and recognize ``(index, text, voice)`` jobs.

    The synthesizer and recognizer of each voice are made once per task (loading the
    acoustic model is the expensive part), and live only as long as the task.
    """
    parts: dict[str, tuple[Synthesizer, Recognizer]] = {}
    audio = None if audio_root is None else AudioCache(audio_root)
    out = []
    for index, text, voice in jobs:
        if voice not in parts:
            parts[voice] = (settings.synthesizer(voice), settings.recognizer(voice))
        out.append((index, to_jsonable(speak_and_recognize(*parts[voice], text, audio))))
    return out


#: At most this many utterances per task: an interrupt loses little work.
MAX_CHUNK = 8


# -- the builder ---------------------------------------------------------------------


def assign_voices(n_rows: int, voices: Sequence[str], n_experiments: int | None = None) -> list[str]:
    """The speaker of each row.

    The authors' labeled file is description-major: row ``i`` is description
    ``i // n_experiments`` of experiment ``i % n_experiments`` (docs/method.md#pairing). Row
    ``i`` is said by ``voices[(i % n_experiments + i // n_experiments) % len(voices)]``:
    the speakers take turns over the descriptions of each experiment (with two voices
    and five descriptions, every experiment is described by both, 3 + 2) and split the
    rows evenly. Without ``n_experiments`` (or when it does not divide ``n_rows``) the
    speakers simply alternate by row.
    """
    if not voices:
        raise ValueError("the parameter voices of assign_voices must name at least one voice")
    period = n_experiments if n_experiments and n_rows % n_experiments == 0 else n_rows or 1
    return [voices[(i % period + i // period) % len(voices)] for i in range(n_rows)]


@dataclass(frozen=True)
class Utterance:
    """One spoken and recognized description."""

    index: int
    voice: str
    text: str
    recognition: Recognition = field(metadata={"json_inline": True})
    key: str

    @property
    def reference(self) -> tuple[str, ...]:
        """The reference words (the spoken sentence)."""
        return tuple(self.text.split())


@dataclass(frozen=True)
class PassSummary:
    """One recognition pass of a build (pass 0: no adaptation; pass k: k-th MLLR)."""

    index: int = field(metadata={"json": "pass"})
    seconds: float
    n_computed: int = field(metadata={"json": "computed"})
    n_cached: int = field(metadata={"json": "cached"})
    word_accuracy: float
    mllr: dict[str, str]
    # recognized in this pass (a subset before the last, see mllr_subset)
    n_utterances: int = field(default=0, metadata={"json": "utterances"})


@dataclass(frozen=True)
class BuildResult:
    """What :func:`build_corpus` made (from its last pass)."""

    recognized: Dataset
    utterances: list[Utterance]
    seconds: float
    n_computed: int
    n_cached: int
    passes: list[PassSummary] = field(default_factory=list)
    settings: BuildSettings | None = None


def _recognition_pass(
    texts: Sequence[str],
    voices: Sequence[str],
    settings: BuildSettings,
    cache: Cache | None,
    n_jobs: int | None,
    progress: ProgressCallback | None,
) -> tuple[list[Utterance], int, int]:
    """Say and recognize every text (cached results first); returns (utterances, computed, cached)."""
    parts = {v: (settings.synthesizer(v), settings.recognizer(v)) for v in dict.fromkeys(voices)}
    keys = [cache_key(t, *parts[v]) for t, v in zip(texts, voices, strict=True)]
    results: dict[int, dict[str, Any]] = {}
    if cache is not None:
        for i, k in enumerate(keys):
            hit = cache.get(k)
            if hit is not None:
                results[i] = hit
    n_cached = len(results)
    todo = [i for i in range(len(texts)) if i not in results]
    total = len(texts)
    done = n_cached
    if progress:
        progress(done, total)

    def store(i: int, rec: dict[str, Any]) -> None:
        nonlocal done
        results[i] = rec
        if cache is not None:
            cache.put(keys[i], rec)
        done += 1
        if progress:
            progress(done, total)

    if todo:
        # About four tasks per worker (so the workers finish together), each of at most
        # MAX_CHUNK utterances; results are cached as each task returns.
        size = min(MAX_CHUNK, max(1, -(-len(todo) // (4 * effective_workers(n_jobs)))))
        chunks = [todo[j:j + size] for j in range(0, len(todo), size)]
        audio_root = None if cache is None else str(cache.root / "audio")
        tasks = (delayed(_recognize_chunk)([(i, texts[i], voices[i]) for i in c], settings, audio_root)
                 for c in chunks)
        for part in run_tasks(tasks, n_jobs):
            for i, rec in part:
                store(i, rec)
    utterances = [
        Utterance(i, voices[i], texts[i], Recognition.from_dict(results[i]), keys[i]) for i in range(total)
    ]
    return utterances, len(todo), n_cached


def recognize_texts(
    texts: Sequence[str],
    voices: Sequence[str],
    settings: BuildSettings,
    *,
    cache_dir: str | Path | None = None,
    n_jobs: int | None = -1,
    progress: ProgressCallback | None = None,
) -> list[Utterance]:
    """Speak each text with its voice and recognize it (one pass, cached in ``cache_dir``).

    ``n_jobs``: joblib's convention (:mod:`langboot._parallel`), -1 = all cores.
    """
    n_jobs = check_n_jobs(n_jobs, "recognize_texts")
    cache = Cache(cache_dir) if cache_dir is not None else None
    utterances, _, _ = _recognition_pass(list(texts), list(voices), settings, cache, n_jobs, progress)
    return utterances


def _adapt_voice(
    voice: str, mine: Sequence[Utterance], settings: BuildSettings, cache_dir: Path, model: Path
) -> tuple[str, str]:
    """One task: the MLLR transform of one voice (a module-level function, so that any
    joblib backend can ship it)."""
    import tempfile

    from langboot.speech import adaptation
    from langboot.speech.recognizer import pocketsphinx_version

    rec = settings.recognizer(voice)
    key = adaptation.adaptation_key(
        voice, [(u.text, u.recognition.words) for u in mine],
        {"synthesizer": settings.synthesizer(voice).name, "espeak": espeak_version(),
         "pocketsphinx": pocketsphinx_version(), "recognizer": json.dumps(rec.settings, sort_keys=True),
         "format": CACHE_FORMAT},
    )
    out = cache_dir / "mllr" / key[:2] / f"{key}.mllr"
    if not out.exists():
        syn = settings.synthesizer(voice)
        spoken = AudioCache(cache_dir / "audio")
        audio = [spoken.speak(syn, u.text) for u in mine]
        with tempfile.TemporaryDirectory(prefix="langboot-mllr-") as tmp:
            adaptation.estimate_mllr(audio, [u.recognition.words for u in mine],
                                     rec._dictionary, model, Path(tmp), out)
    return voice, str(out)


def _adapt(
    utterances: Sequence[Utterance],
    settings: BuildSettings,
    cache_dir: Path,
    n_jobs: int | None,
) -> dict[str, str]:
    """One MLLR transform per voice from the utterances' hypotheses (cached by content)."""
    from langboot.speech import adaptation
    from langboot.speech.recognizer import model_dir

    model = adaptation.prepare_model(model_dir() / "en-us", cache_dir / "mllr" / "model")
    voices = list(dict.fromkeys(u.voice for u in utterances))
    tasks = (delayed(_adapt_voice)(v, [u for u in utterances if u.voice == v], settings, cache_dir, model)
             for v in voices)
    # bw and espeak-ng are subprocesses: threads run them in parallel (unless the caller
    # chose a backend with joblib.parallel_config).
    return dict(run_tasks(tasks, n_jobs, prefer="threads"))


def build_corpus(
    labeled: Dataset,
    out: str | Path | None = None,
    *,
    settings: BuildSettings | None = None,
    n_jobs: int | None = -1,
    cache_dir: str | Path | None = None,
    corpus: Corpus | None = None,
    mllr_iterations: int = 0,
    mllr_subset: int | None = None,
    progress: ProgressCallback | None = None,
    on_stage: Callable[[str], None] | None = None,
) -> BuildResult:
    """Speak and recognize every description of ``labeled``.

    Parameters
    ----------
    labeled : Dataset
        Labeled bags of words (each must follow the description pattern).
    out : path-like, optional
        Output folder (see the module docstring); nothing is written when None.
    settings : BuildSettings, optional
    n_jobs : int or None
        Workers, joblib's convention (:mod:`langboot._parallel`): ``-1`` = all cores,
        ``1`` = this process only, ``None`` = the caller's :func:`joblib.parallel_config`
        (which may also choose the backend). The result does not depend on it.
    cache_dir : path-like, optional
        Utterance (and transform) cache (default ``OUT/cache``).
    corpus : Corpus, optional
        The corpus ``labeled`` came from: its experiments and instructions are copied to
        ``out`` and its labeled file name is kept.
    mllr_iterations : int
        Unsupervised MLLR iterations (:mod:`langboot.speech.adaptation`): after each
        pass, one transform per voice is estimated from that pass's hypotheses, and the
        next pass re-decodes with it. The result is the last pass's; only the last pass
        uses lattices when ``settings.lattice`` is set.
    mllr_subset : int, optional
        Estimate each transform from this many utterances per voice
        (:func:`mllr_subset_rows`); the passes before the last then recognize only
        those, and the last pass recognizes everything. None: all utterances.
    progress : callable(done, total), optional
        Called after each utterance (the count restarts with each pass).
    on_stage : callable(str), optional
        Called with a description when a pass or an adaptation step starts.

    Returns
    -------
    BuildResult
    """
    from langboot.speech.scoring import word_accuracy

    settings = settings or BuildSettings()
    n_jobs = check_n_jobs(n_jobs, "build_corpus")
    if mllr_iterations < 0:
        raise ValueError(f"the parameter mllr_iterations of build_corpus must be >= 0; got {mllr_iterations}")
    out = None if out is None else Path(out)
    if cache_dir is None and out is not None:
        cache_dir = out / "cache"
    if mllr_iterations and cache_dir is None:
        raise ValueError("MLLR adaptation needs a place for its transforms: give out or cache_dir")
    cache = None if cache_dir is None else Cache(cache_dir)

    t0 = time.perf_counter()
    texts = [sentence_from_bag(b) for b in labeled.bags()]
    n_exp = None if corpus is None or corpus.experiments is None else len(corpus.experiments.ids)
    voices = assign_voices(len(texts), settings.voices, n_exp)
    passes: list[PassSummary] = []
    utterances: list[Utterance] = []
    computed = cached = 0
    subset = mllr_subset_rows(voices, mllr_subset)
    def adapting(settings: BuildSettings) -> BuildSettings:
        # The passes that only feed the next transform: 1-best, their own search settings.
        return replace(settings, lattice=False, decoder=settings.adapt_decoder or settings.decoder)

    for k in range(mllr_iterations + 1):
        if k > 0:
            if on_stage:
                on_stage(f"MLLR {k}/{mllr_iterations}: estimating one transform per voice")
            assert cache_dir is not None
            settings = replace(settings, mllr=_adapt(utterances, adapting(settings), Path(cache_dir), n_jobs))
        if on_stage:
            on_stage("recognizing" if k == 0 else f"recognizing with MLLR {k}/{mllr_iterations}")
        # Adaptation needs only the 1-best: lattices (N-best, confidences) for the last pass.
        last = k == mllr_iterations
        pass_settings = settings if last else adapting(settings)
        # Passes that only feed the next transform recognize only its subset.
        rows = range(len(texts)) if last else subset
        tp = time.perf_counter()
        utterances, n_comp, n_hit = _recognition_pass(
            [texts[i] for i in rows], [voices[i] for i in rows], pass_settings, cache, n_jobs, progress
        )
        computed, cached = computed + n_comp, cached + n_hit
        acc = word_accuracy([u.reference for u in utterances], [u.recognition.words for u in utterances])
        passes.append(PassSummary(k, time.perf_counter() - tp, n_comp, n_hit, acc.accuracy, dict(settings.mllr),
                                  len(utterances)))

    schema = labeled.schema
    aff_names = schema.affordance_names
    aff_idx = list(schema.indices(aff_names))
    values = [schema[n].values for n in aff_names]
    affordances = [
        {n: values[j][x] for j, (n, x) in enumerate(zip(aff_names, row, strict=True))}
        for row in labeled.data[:, aff_idx].tolist()
    ]
    recognized = Dataset.from_experiences(schema, affordances, [u.recognition.words for u in utterances])
    result = BuildResult(recognized, utterances, time.perf_counter() - t0, computed, cached, passes, settings)
    if out is not None:
        write_build(result, out, labeled=labeled, settings=settings, corpus=corpus)
    return result


def write_build(
    result: BuildResult,
    out: str | Path,
    *,
    labeled: Dataset,
    settings: BuildSettings,
    corpus: Corpus | None = None,
) -> None:
    """Write a build's outputs to ``out`` (each file atomically)."""
    out = Path(out)
    labeled_name = (corpus.labeled_name if corpus is not None else None) or "sent-1-5_lab"
    write_corpus(
        Corpus(
            root=out,
            schema=labeled.schema,
            descriptions={labeled_name: labeled, RECOGNIZED_NAME: result.recognized},
            experiments=None if corpus is None else corpus.experiments,
            instructions=None if corpus is None else corpus.instructions,
        ),
        out,
    )
    lines = "".join(json.dumps(to_jsonable(u), sort_keys=True) + "\n" for u in result.utterances)
    write_text_atomic(out / "speech" / "utterances.jsonl", lines)
    meta = {
        "langboot": langboot.__version__,
        "settings": to_jsonable(settings),
        "source": None if corpus is None else str(corpus.root),
        "labeled": labeled_name,
        "recognized": RECOGNIZED_NAME,
        "n_utterances": len(result.utterances),
        "seconds": result.seconds,
        "computed": result.n_computed,
        "cached": result.n_cached,
        "passes": to_jsonable(result.passes),
        "cpu_count": os.cpu_count(),
    }
    write_text_atomic(out / "speech" / "settings.json", json.dumps(meta, indent=2, sort_keys=True) + "\n")


def read_utterances(path: str | Path) -> list[Utterance]:
    """Read ``speech/utterances.jsonl`` (a build folder or the file itself)."""
    from langboot.errors import DataFormatError

    path = Path(path)
    if path.is_dir():
        path = path / "speech" / "utterances.jsonl"
    if not os.path.lexists(path):
        raise DataFormatError("no utterances file (run `langboot speech build` first)", path=path)
    from langboot._io import read_input_jsonl

    out = []
    for n, d in read_input_jsonl(path, what="utterances file"):  # hardened: FIFO, size, depth
        try:
            out.append(Utterance(int(d["index"]), d["voice"], d["text"], Recognition.from_dict(d), d["key"]))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise DataFormatError(f"bad utterance record ({exc})", path=path, line=n) from None
    return out


def read_build_settings(build_dir: str | Path) -> BuildSettings:
    """The settings a ``langboot speech build`` folder was built with (``speech/settings.json``).

    Raises
    ------
    DataFormatError
        For a missing, non-regular, non-JSON or malformed file (naming it and the field).
    """
    from langboot._io import read_input_json
    from langboot.errors import DataFormatError

    path = Path(build_dir) / "speech" / "settings.json"
    doc = read_input_json(path, what="build settings")
    try:
        s = doc["settings"]
        return BuildSettings(
            voices=tuple(str(v) for v in s["voices"]), wpm=int(s["wpm"]),
            snr_db=None if s["snr_db"] is None else float(s["snr_db"]), seed=int(s["seed"]),
            n_best=int(s["n_best"]), lattice=True, mllr=dict(s.get("mllr") or {}),
        )
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise DataFormatError(f"not the settings of a speech build ({type(exc).__name__}: {exc})",
                              path=path) from None


def transcripts(utterances: Sequence[Utterance]) -> tuple[list[tuple[str, ...]], list[tuple[str, ...]]]:
    """(references, 1-best hypotheses) of a build, for :func:`~langboot.speech.scoring.word_accuracy`."""
    return [u.reference for u in utterances], [u.recognition.words for u in utterances]


def confidence_matrix(utterances: Sequence[Utterance], words: Sequence[str]) -> np.ndarray:
    """Word confidences of a build as soft evidence, one row per utterance.

    Parameters
    ----------
    utterances : sequence of Utterance
        From a build made with lattices (``--lattice``).
    words : sequence of str
        Column order (e.g. ``schema.word_names``).

    Returns
    -------
    ndarray of shape (n_utterances, len(words)), float
        p(word said) per utterance; a word outside the recognizer's vocabulary gets 0.

    Raises
    ------
    ValueError
        If an utterance has no confidences (a build without lattices).
    """
    out = np.zeros((len(utterances), len(words)))
    for i, u in enumerate(utterances):
        conf = u.recognition.confidences
        if conf is None:
            raise ValueError(
                f"utterance {u.index} has no word confidences: build with lattices (--lattice)"
            )
        out[i] = [conf.get(w, 0.0) for w in words]
    return out
