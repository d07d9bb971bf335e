"""The recognizer: pocketsphinx with a plain word-loop grammar over the vocabulary.

As in the paper (docs/method.md#recognizer): HMM phone models (the en-us acoustic model that
the pocketsphinx wheel ships), a dictionary of the vocabulary only (pronunciations
taken from the shipped CMU dictionary, plus one for "baltazar" as espeak-ng says it),
and a JSGF grammar that is a plain loop of the vocabulary words, any number of times
in any order; the FSG search adds the silence and noise fillers between words.

Outputs (:class:`Recognition`): the 1-best word sequence; an N-best list of distinct
hypotheses with probabilities normalised over the list; and, from a forward pass over
the word lattice, the posterior probability that each vocabulary word occurs in the
utterance (:mod:`langboot.speech.lattice`).
"""

from __future__ import annotations

import functools
import importlib.metadata
import os
import tempfile
import threading
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from langboot.data.vocabulary import PAPER_VOCABULARY
from langboot.errors import ExternalToolError, LimitExceededError, UnknownValueError
from langboot.speech import lattice as _lattice
from langboot.speech.audio import (
    MIN_DURATION,
    SAMPLE_RATE,
    SILENCE_PEAK,
    AudioError,
    check_audio,
    load_audio,
    to_pcm16,
)

#: Decoders a recognizer keeps for streamed utterances (:meth:`PocketsphinxRecognizer.start_utterance`).
MAX_SPARE_DECODERS = 16

POCKETSPHINX_INSTALL = "pip install 'langboot[speech]'  (or: pip install pocketsphinx)"

#: Pronunciations added to those of the CMU dictionary. The shipped dictionary has
#: "baltazar" as B AA L T AA Z AA R; espeak-ng's en-us voices say /b'Olt@z,A@/, whence
#: a second variant.
EXTRA_PRONUNCIATIONS: dict[str, tuple[str, ...]] = {
    "baltazar": ("B AA L T AA Z AA R", "B AO L T AH Z AA R"),
}


def _pocketsphinx() -> Any:
    try:
        import pocketsphinx
    except ImportError:
        raise ExternalToolError(
            f"pocketsphinx is not installed; install it with `{POCKETSPHINX_INSTALL}`"
        ) from None
    return pocketsphinx


def pocketsphinx_version() -> str:
    """The installed pocketsphinx version (part of cache keys).

    Raises
    ------
    ExternalToolError
        If pocketsphinx is not installed (the message names the extra to install).
    """
    _pocketsphinx()
    return importlib.metadata.version("pocketsphinx")


def model_dir() -> Path:
    """The folder of the en-us model shipped in the pocketsphinx wheel."""
    return Path(_pocketsphinx().get_model_path()) / "en-us"


@functools.lru_cache(maxsize=4)
def _cmu_dictionary(path: str) -> dict[str, tuple[str, ...]]:
    from langboot._io import read_input_text

    prons: dict[str, list[str]] = {}
    for line in read_input_text(path, what="pronunciation dictionary").splitlines():
        parts = line.split()
        if len(parts) < 2:
            continue
        base = parts[0].split("(", 1)[0]
        prons.setdefault(base, []).append(" ".join(parts[1:]))
    return {w: tuple(p) for w, p in prons.items()}


def build_dictionary(
    vocabulary: Sequence[str] = PAPER_VOCABULARY,
    extra: Mapping[str, Sequence[str]] | None = None,
) -> str:
    """The pronunciation dictionary of ``vocabulary`` (pocketsphinx ``.dict`` text).

    Pronunciations come from the shipped CMU dictionary, then ``EXTRA_PRONUNCIATIONS``
    and ``extra``; duplicates are dropped, variants numbered ``word(2)``, ...

    Raises
    ------
    UnknownValueError
        If a word has no pronunciation anywhere.
    """
    cmu = _cmu_dictionary(str(model_dir() / "cmudict-en-us.dict"))
    extras = {**EXTRA_PRONUNCIATIONS, **(extra or {})}
    lines = []
    for word in vocabulary:
        prons = list(dict.fromkeys(list(cmu.get(word, ())) + list(extras.get(word, ()))))
        if not prons:
            raise UnknownValueError(
                "word", word, sorted(cmu),
                context="(no pronunciation in the CMU dictionary; pass one in `extra`)",
            )
        for i, p in enumerate(prons):
            lines.append(f"{word if i == 0 else f'{word}({i + 1})'} {p}")
    return "\n".join(lines) + "\n"


def loop_grammar(vocabulary: Sequence[str] = PAPER_VOCABULARY, name: str = "loop") -> str:
    """JSGF text of a plain loop of the vocabulary words (no sentence grammar)."""
    alternatives = " | ".join(vocabulary)
    return f"#JSGF V1.0;\ngrammar {name};\npublic <utterance> = ( {alternatives} )* ;\n"


def _nbest_json(nbest: Sequence[tuple[Sequence[str], float]]) -> list[dict[str, Any]]:
    return [{"words": list(w), "prob": p} for w, p in nbest]


@dataclass(frozen=True)
class Recognition:
    """What the recognizer heard in one utterance.

    Attributes
    ----------
    words : tuple of str
        The 1-best word sequence of the search (fillers removed).
    nbest : list of (tuple of str, float)
        Distinct hypotheses, best first, with probabilities normalised over the list
        (they sum to 1). ``[(words, 1.0)]`` when the lattice was not used (or the
        search heard nothing and made no lattice).
    confidences : dict of str to float, or None
        Posterior probability that each vocabulary word occurs in the utterance, or
        None when the lattice was not used (or the search made none).
    duration : float
        Length of the audio in seconds.
    note : str or None
        Why the lattice was not used although it was asked for (the recording is longer
        than the ``max_lattice_seconds`` limit), or None.
    """

    words: tuple[str, ...]
    nbest: list[tuple[tuple[str, ...], float]] = field(default_factory=list, metadata={"json_value": _nbest_json})
    confidences: dict[str, float] | None = None
    duration: float = 0.0
    note: str | None = field(default=None, metadata={"json_omit_none": True})

    @property
    def text(self) -> str:
        """The 1-best words joined by spaces."""
        return " ".join(self.words)

    @property
    def bag(self) -> frozenset[str]:
        """The 1-best words as a bag (the paper flattens the recognizer's output so)."""
        return frozenset(self.words)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Recognition:
        """The recognition of its JSON, ``to_jsonable(recognition)`` (cached results are read back so)."""
        return cls(
            words=tuple(d["words"]),
            nbest=[(tuple(h["words"]), float(h["prob"])) for h in d["nbest"]],
            confidences=None if d.get("confidences") is None else dict(d["confidences"]),
            duration=float(d.get("duration", 0.0)),
            note=d.get("note"),
        )


@runtime_checkable
class Recognizer(Protocol):
    """Anything that recognizes 16 kHz mono samples."""

    @property
    def settings(self) -> dict[str, Any]:
        """Everything that changes the output (part of cache keys)."""
        ...

    def recognize(self, samples: np.ndarray) -> Recognition:
        """Recognize ``samples`` (float, 16 kHz mono)."""
        ...


class PocketsphinxRecognizer:
    """pocketsphinx with a word-loop grammar over ``vocabulary``.

    Parameters
    ----------
    vocabulary : sequence of str
        The words of the loop (default: the paper's 49).
    n_best : int
        Number of distinct hypotheses in :attr:`Recognition.nbest` (from the lattice).
    lattice : bool
        Use the word lattice for the N-best list and the word confidences. Without it,
        only the 1-best is returned (``nbest = [(words, 1.0)]``, no confidences).
    acoustic_scale : float
        Scale of the acoustic log-likelihoods in lattice posteriors.
    confidence_floor : float
        Smallest word confidence (for words pruned from the lattice).
    mllr : path or None
        An MLLR transform file for pocketsphinx's ``mllr`` setting.
    extra_pronunciations : mapping, optional
        More pronunciations, word -> list of phone strings.
    config : mapping, optional
        Other pocketsphinx settings (e.g. ``{"beam": 1e-60}``).

    Notes
    -----
    One recognizer may be shared by threads: a pocketsphinx decoder is not thread-safe,
    so each thread decodes with a decoder of its own, built on its first recognition
    (about a second) and kept while the thread lives. A pickled recognizer (sent to a
    worker process) carries no decoder and builds its own there. Every utterance starts
    from the same decoder state, so the result does not depend on which thread or
    process decoded it.
    """

    def __init__(
        self,
        *,
        vocabulary: Sequence[str] = PAPER_VOCABULARY,
        n_best: int = 10,
        lattice: bool = True,
        acoustic_scale: float = _lattice.DEFAULT_ACOUSTIC_SCALE,
        confidence_floor: float = 1e-3,
        mllr: str | Path | None = None,
        extra_pronunciations: Mapping[str, Sequence[str]] | None = None,
        config: Mapping[str, Any] | None = None,
    ) -> None:
        if n_best < 1:
            raise ValueError(
                f"the parameter n_best of PocketsphinxRecognizer must be >= 1; got {n_best}"
            )
        if not acoustic_scale > 0:
            raise ValueError(
                "the parameter acoustic_scale of PocketsphinxRecognizer must be > 0; "
                f"got {acoustic_scale}"
            )
        if len(set(vocabulary)) != len(vocabulary) or not vocabulary:
            raise ValueError(
                "the parameter vocabulary of PocketsphinxRecognizer must be a non-empty "
                "sequence of distinct words"
            )
        self.vocabulary = tuple(vocabulary)
        self.n_best = n_best
        self.lattice = lattice
        self.acoustic_scale = acoustic_scale
        self.confidence_floor = confidence_floor
        self.mllr = None if mllr is None else Path(mllr)
        if self.mllr is not None and not self.mllr.is_file():
            raise FileNotFoundError(f"the MLLR transform {self.mllr} does not exist")
        self.extra_pronunciations = dict(extra_pronunciations or {})
        self.config = dict(config or {})
        self._dictionary = build_dictionary(self.vocabulary, self.extra_pronunciations)
        self._grammar = loop_grammar(self.vocabulary)
        # A pocketsphinx decoder is not thread-safe: each thread builds its own (on first use).
        self._local = threading.local()
        # Decoders of finished streamed utterances (start_utterance), by mode (live or not).
        self._spare: dict[bool, list[tuple[Any, Any]]] = {}
        self._spare_lock = threading.Lock()

    @property
    def settings(self) -> dict[str, Any]:
        """Everything that changes the output: engine and model versions, vocabulary, MLLR digest, options."""
        mllr_digest = None
        if self.mllr is not None:
            import hashlib

            from langboot._io import read_input_bytes

            mllr_digest = hashlib.sha256(read_input_bytes(self.mllr, what="MLLR transform")).hexdigest()
        return {
            "engine": "pocketsphinx",
            "pocketsphinx": pocketsphinx_version(),
            "vocabulary": list(self.vocabulary),
            "dictionary": self._dictionary,
            "grammar": self._grammar,
            "n_best": self.n_best,
            "lattice": self.lattice,
            "acoustic_scale": self.acoustic_scale,
            "confidence_floor": self.confidence_floor,
            "mllr": mllr_digest,
            "config": {k: repr(v) for k, v in sorted(self.config.items())},
        }

    def _new_decoder(self) -> tuple[Any, Any]:
        """A new pocketsphinx decoder of this recognizer's settings and its initial cepstral mean."""
        ps = _pocketsphinx()
        with tempfile.TemporaryDirectory(prefix="langboot-asr-") as tmp:
            dic = Path(tmp, "vocabulary.dict")
            gram = Path(tmp, "loop.gram")
            dic.write_text(self._dictionary, encoding="utf-8")
            gram.write_text(self._grammar, encoding="utf-8")
            kwargs: dict[str, Any] = {
                "hmm": str(model_dir() / "en-us"),
                "dict": str(dic),
                "jsgf": str(gram),
                "loglevel": "FATAL",
                "samprate": SAMPLE_RATE,
                # The forward (Viterbi) pass gives the 1-best; the lattice, when asked
                # for, is read separately. bestpath=True would build the lattice for
                # every utterance (about 0.7 s against 0.12 s for the forward pass).
                "bestpath": False,
            }
            if self.mllr is not None:
                kwargs["mllr"] = str(self.mllr)
            kwargs.update(self.config)
            try:
                decoder = ps.Decoder(**kwargs)
            except (RuntimeError, ValueError, KeyError) as exc:
                raise ExternalToolError(f"pocketsphinx could not start: {exc}") from None
        return decoder, decoder.get_cmn()

    def _get_decoder(self) -> tuple[Any, str]:
        """This thread's decoder and its initial cepstral mean (built on the thread's first call)."""
        decoder = getattr(self._local, "decoder", None)
        if decoder is None:
            self._local.decoder, self._local.initial_cmn = self._new_decoder()
            decoder = self._local.decoder
        return decoder, self._local.initial_cmn

    def start_utterance(self, *, live: bool = False) -> Utterance:
        """Start an utterance whose samples arrive while it is spoken.

        Parameters
        ----------
        live : bool
            False (the default): the samples are kept as they are fed
            (:meth:`Utterance.feed_pcm16`) and searched at :meth:`Utterance.finish`,
            exactly as :meth:`recognize` searches them (the same result). True: they
            are searched as they are fed, so that :meth:`Utterance.finish` has only
            the end of the search, the lattice and the N-best list left (about half
            the work at the end); but the cepstral mean is then estimated as the
            samples come (pocketsphinx's live mode) instead of over the whole
            recording, so the result can differ from :meth:`recognize`'s, for better
            or worse.

        Each open utterance holds a decoder of its own, taken from this recognizer's
        spare decoders of its mode (a new one, some 20 ms, when none is spare) and
        given back when it finishes, so several can be open at once in one thread or
        process.
        """
        with self._spare_lock:
            spares = self._spare.setdefault(live, [])
            spare = spares.pop() if spares else None
        decoder, initial_cmn = spare if spare is not None else self._new_decoder()
        return Utterance(self, decoder, initial_cmn, live=live)

    def _give_back(self, decoder: Any, initial_cmn: Any, live: bool) -> None:
        # A decoder that has searched in live mode stays in it (pocketsphinx switches its
        # cepstral mean to live for good): the two modes never share decoders.
        with self._spare_lock:
            spares = self._spare.setdefault(live, [])
            if len(spares) < MAX_SPARE_DECODERS:
                spares.append((decoder, initial_cmn))

    def _result(self, decoder: Any, duration: float) -> Recognition:
        """The recognition of the utterance ``decoder`` has just ended (1-best, then the lattice's N-best)."""
        from langboot import limits

        use_lattice = self.lattice and duration <= limits.get("max_lattice_seconds")
        note = None
        if self.lattice and not use_lattice:
            note = (f"no lattice (N-best list, word confidences): the audio is {duration:.1f} s long, over the "
                    f"limit max_lattice_seconds = {limits.get('max_lattice_seconds')} "
                    f"(raise it with {limits.env_name('max_lattice_seconds')}=N)")
        hyp = decoder.hyp()
        words = tuple(hyp.hypstr.split()) if hyp is not None and hyp.hypstr else ()
        if not use_lattice or hyp is None:
            return Recognition(words, [(words, 1.0)], None, duration, note)
        lat = self._read_lattice(decoder)
        if lat is None:
            return Recognition(words, [(words, 1.0)], None, duration)
        nb = _lattice.nbest(lat, self.vocabulary, self.n_best, acoustic_scale=self.acoustic_scale)
        conf = _lattice.word_posteriors(
            lat, self.vocabulary, acoustic_scale=self.acoustic_scale, floor=self.confidence_floor
        )
        return Recognition(words, nb or [(words, 1.0)], conf, duration)

    def __getstate__(self) -> dict[str, Any]:
        # The decoders are C objects of this process's threads: each process builds its own.
        state = self.__dict__.copy()
        del state["_local"], state["_spare"], state["_spare_lock"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._local = threading.local()
        self._spare, self._spare_lock = {}, threading.Lock()

    def recognize(self, samples: np.ndarray) -> Recognition:
        """Recognize 16 kHz mono samples (float in [-1, 1], shape (n,)).

        Recordings longer than the ``max_audio_seconds`` limit are refused
        (:class:`~langboot.errors.LimitExceededError`); for recordings longer than
        ``max_lattice_seconds`` the lattice is skipped (its cost grows about
        quadratically with the length) and :attr:`Recognition.note` says so.
        """
        from langboot import limits

        x = check_audio(samples)
        duration = x.size / SAMPLE_RATE
        limits.check("max_audio_seconds", round(duration, 2), "duration of the audio in seconds")
        d, initial_cmn = self._get_decoder()
        # Every utterance starts from the same state, so that its result does not depend
        # on the utterances decoded before it (noise statistics of the front end, and the
        # cepstral mean, are otherwise carried over): results are then reproducible in
        # any order and any process, which the corpus cache relies on.
        _reset(d, initial_cmn)
        d.process_raw(to_pcm16(x), no_search=False, full_utt=True)
        d.end_utt()
        return self._result(d, duration)

    @staticmethod
    def _read_lattice(decoder: Any) -> _lattice.Lattice | None:
        try:
            lat = decoder.get_lattice()
        except (RuntimeError, ValueError):
            return None
        if lat is None:
            return None
        fd, tmp = tempfile.mkstemp(prefix="langboot-lat-", suffix=".htk")
        os.close(fd)
        try:
            lat.write_htk(tmp)
            from langboot._io import read_input_bytes

            text = read_input_bytes(tmp, what="lattice").decode("utf-8", errors="replace")
        finally:
            os.unlink(tmp)
        return _lattice.parse_htk(text)

    def recognize_file(self, path: str | Path) -> Recognition:
        """Recognize a WAV/FLAC file (any rate, any channels)."""
        return self.recognize(load_audio(path))


def _reset(decoder: Any, initial_cmn: Any) -> None:
    """Start an utterance on ``decoder`` from its initial state (see :meth:`PocketsphinxRecognizer.recognize`)."""
    with warnings.catch_warnings():
        # pocketsphinx 5 calls start_stream "deprecated and unnecessary", but without
        # it the noise statistics of the previous utterance change the next result.
        warnings.simplefilter("ignore", DeprecationWarning)
        decoder.start_stream()
    decoder.set_cmn(initial_cmn)
    decoder.start_utt()


class Utterance:
    """An utterance fed while it is spoken (from :meth:`PocketsphinxRecognizer.start_utterance`).

    Feed 16 kHz mono 16-bit PCM as it arrives (:meth:`feed_pcm16`), then
    :meth:`finish` for the :class:`Recognition`, or :meth:`cancel`. The checks of
    :meth:`PocketsphinxRecognizer.recognize` apply: the length is checked against the
    ``max_audio_seconds`` limit as the samples arrive (so a stream that goes on is
    stopped at the limit, not at its end), and an empty, too short or silent utterance
    is an :class:`~langboot.speech.AudioError` at :meth:`finish`. Not thread-safe: one
    thread feeds one utterance.
    """

    def __init__(self, recognizer: PocketsphinxRecognizer, decoder: Any, initial_cmn: Any, *,
                 live: bool = False) -> None:
        self._recognizer = recognizer
        self._decoder: Any = decoder
        self._initial_cmn = initial_cmn
        self.live = live
        self.samples = 0
        self.peak = 0
        self._odd = b""  # half a sample left over from the last block
        self._kept: list[bytes] = []  # not live: the samples, searched at finish
        if live:
            _reset(decoder, initial_cmn)

    @property
    def duration(self) -> float:
        """Seconds of audio fed so far."""
        return self.samples / SAMPLE_RATE

    def _decoder_or_raise(self) -> Any:
        if self._decoder is None:
            raise ValueError("this utterance is finished (or cancelled): start another one")
        return self._decoder

    def feed_pcm16(self, data: bytes) -> None:
        """The next block of samples: little-endian signed 16-bit PCM, 16 kHz, mono.

        Raises
        ------
        langboot.errors.LimitExceededError
            When the utterance passes the ``max_audio_seconds`` limit (the utterance
            is then cancelled).
        ValueError
            If the utterance is finished.
        """
        from langboot import limits

        decoder = self._decoder_or_raise()
        data = self._odd + bytes(data)
        cut = len(data) - len(data) % 2
        data, self._odd = data[:cut], data[cut:]
        if not data:
            return
        block = np.frombuffer(data, dtype="<i2")
        try:
            limits.check("max_audio_seconds", round((self.samples + block.size) / SAMPLE_RATE, 2),
                         "duration of the audio in seconds")
        except LimitExceededError:
            self.cancel()
            raise
        self.samples += block.size
        self.peak = max(self.peak, int(np.max(np.abs(block.astype(np.int32)))))
        if self.live:
            decoder.process_raw(data, no_search=False, full_utt=False)
        else:
            self._kept.append(data)

    def finish(self) -> Recognition:
        """End the utterance: its recognition (1-best; N-best list and word confidences from the lattice).

        Raises
        ------
        AudioError
            For an utterance that is empty, shorter than 0.1 s, or silent.
        """
        decoder = self._decoder_or_raise()
        self._decoder = None
        try:
            if self.live:
                decoder.end_utt()
            if self.samples == 0:
                raise AudioError("the audio is empty (no samples)")
            if self.samples < MIN_DURATION * SAMPLE_RATE:
                raise AudioError(f"the audio is {self.duration:.3f} s long; at least {MIN_DURATION} s is needed")
            if self.peak / 32767.0 < SILENCE_PEAK:
                raise AudioError(f"the audio is silent (peak amplitude {self.peak / 32767.0:.2g}, below "
                                 f"{SILENCE_PEAK:g})")
            if not self.live:
                # As recognize() searches the same samples read from a 16 kHz WAV: all at
                # once (the cepstral mean of the whole recording), through the same
                # float conversion, so that the result is the upload's to the bit.
                samples = np.frombuffer(b"".join(self._kept), dtype="<i2") / 32768.0
                _reset(decoder, self._initial_cmn)
                decoder.process_raw(to_pcm16(samples), no_search=False, full_utt=True)
                decoder.end_utt()
            return self._recognizer._result(decoder, self.duration)
        finally:
            self._kept = []
            self._recognizer._give_back(decoder, self._initial_cmn, self.live)

    def cancel(self) -> None:
        """Stop and give the decoder back (nothing to do if already finished)."""
        decoder, self._decoder = self._decoder, None
        self._kept = []
        if decoder is not None:
            if self.live:
                decoder.end_utt()
            self._recognizer._give_back(decoder, self._initial_cmn, self.live)


@functools.lru_cache(maxsize=4)
def _default_recognizer(n_best: int, lattice: bool, mllr: str | None) -> PocketsphinxRecognizer:
    return PocketsphinxRecognizer(n_best=n_best, lattice=lattice, mllr=mllr)


def recognize_file(
    path: str | Path,
    *,
    n_best: int = 10,
    lattice: bool = True,
    mllr: str | Path | None = None,
    recognizer: Recognizer | None = None,
) -> Recognition:
    """Recognize a spoken description or instruction in a WAV/FLAC file.

    Parameters
    ----------
    path : path-like
        WAV or FLAC, any sample rate and channel count (converted to 16 kHz mono).
    n_best : int
        Number of distinct hypotheses in the N-best list.
    lattice : bool
        Compute the N-best list and word confidences from the lattice.
    mllr : path-like, optional
        A speaker's MLLR transform.
    recognizer : Recognizer, optional
        Use this recognizer instead of the default pocketsphinx one (then ``n_best``,
        ``lattice`` and ``mllr`` are not used).

    Raises
    ------
    AudioError
        For a missing, corrupt, empty or silent file.
    ExternalToolError
        If pocketsphinx is missing or fails.
    """
    samples = load_audio(path)
    if recognizer is None:
        recognizer = _default_recognizer(n_best, lattice, None if mllr is None else str(mllr))
    return recognizer.recognize(samples)
