"""Speech recognition for the service: pocketsphinx in worker processes.

A pocketsphinx decoder is neither thread-safe nor quick (about a second of CPU per
utterance with the lattice), and it would hold the interpreter while typed instructions
wait. So the audio is decoded and recognized in a small pool of worker processes, each
with its own :class:`~langboot.speech.PocketsphinxRecognizer` per vocabulary (built on
first use, kept for the next request); the web process only checks limits, rescores and
renders.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
import re
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from langboot import limits
from langboot._json import to_jsonable
from langboot.errors import ExternalToolError
from langboot.limits import Limits

SPEECH_INSTALL = "pip install 'langboot[speech]'"

_RECOGNIZERS: dict[tuple[str, ...], Any] = {}


def audio_info(data: bytes) -> tuple[float, int]:
    """(duration in seconds, sample rate) from the header of WAV/FLAC bytes, without decoding.

    Raises
    ------
    langboot.speech.AudioError
        If the bytes are not a readable WAV/FLAC file.
    """
    import soundfile as sf

    from langboot.speech.audio import AudioBuffer, AudioError

    if not data:
        raise AudioError("the audio data is empty (0 bytes)", path="upload")
    try:
        info = sf.info(AudioBuffer(data))
    except (sf.LibsndfileError, RuntimeError, TypeError) as exc:
        # libsndfile names the BytesIO object ("Error opening <_io.BytesIO ...>: "): keep only the reason.
        reason = re.sub(r"^Error opening .*?: ", "", str(exc)).strip() or "unknown format"
        raise AudioError(f"not readable WAV/FLAC data ({reason})", path="upload") from None
    if info.samplerate <= 0:
        raise AudioError("the audio header has no sample rate", path="upload")
    return info.frames / info.samplerate, int(info.samplerate)


def _init_worker(nice: int) -> None:
    if nice and hasattr(os, "nice"):
        os.nice(nice)


def _recognizer(vocabulary: tuple[str, ...], n_best: int) -> Any:
    from langboot.speech import PocketsphinxRecognizer

    key = (*vocabulary, f"n_best={n_best}")
    if key not in _RECOGNIZERS:
        _RECOGNIZERS[key] = PocketsphinxRecognizer(vocabulary=vocabulary, n_best=n_best)
    return _RECOGNIZERS[key]


def _recognize(data: bytes, vocabulary: tuple[str, ...], n_best: int, snapshot: Limits) -> tuple[str, Any]:
    """Worker: decode and recognize under the web process's limits; errors come back as
    ("audio" | "tool", message)."""
    from langboot.errors import LangbootError, LimitExceededError
    from langboot.speech.audio import AudioError, decode_audio_bytes

    try:
        with limits.override(snapshot):
            samples = decode_audio_bytes(data, source="upload")
            return "ok", to_jsonable(_recognizer(vocabulary, n_best).recognize(samples))
    except (AudioError, LimitExceededError) as exc:  # the recording's fault (422), not the recognizer's (503)
        return "audio", str(exc)
    except (LangbootError, ValueError) as exc:
        return "tool", str(exc)


def _warm(vocabulary: tuple[str, ...], n_best: int, snapshot: Limits) -> None:
    """Worker: build the recognizer and start its decoder on half a second of noise."""
    import numpy as np

    with limits.override(snapshot):
        _recognizer(vocabulary, n_best).recognize(0.05 * np.random.default_rng(0).standard_normal(8000))


class RecognitionPool:
    """Recognize WAV/FLAC bytes in ``n_workers`` processes (created on first use).

    Parameters
    ----------
    n_workers : int
        Worker processes (each holds its own decoder).
    n_best : int
        Hypotheses in the N-best list.
    nice : int
        Niceness added to the workers (19, the lowest priority, by default): a
        recognition (a third of a second of CPU or more) then yields the processor to
        typed instructions (about a millisecond each) whenever one is waiting, and
        takes all the processor time they leave. At nice 5 a busy worker still took a
        quarter of the core it shared with the web process, and every typed instruction
        queued behind it waited that much longer. Recordings are never starved
        outright (a niced process still gets its small share), and the queue of
        waiting recordings is bounded by ``ServiceLimits.max_pending_audio``.
    """

    def __init__(self, *, n_workers: int = 1, n_best: int = 10, nice: int = 19) -> None:
        if isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1:
            raise ValueError(
                f"the parameter n_workers of RecognitionPool must be a positive integer; got {n_workers!r}"
            )
        self.n_workers = n_workers
        self.n_best = n_best
        self.nice = nice
        self._executor: ProcessPoolExecutor | None = None

    @staticmethod
    def check_available() -> None:
        """Raise :class:`ExternalToolError` naming the extra when pocketsphinx cannot be imported."""
        try:
            import pocketsphinx  # noqa: F401
            import soundfile  # noqa: F401
        except ImportError as exc:
            raise ExternalToolError(f"speech recognition is not available ({exc}); install: {SPEECH_INSTALL}") from None

    def _pool(self) -> ProcessPoolExecutor:
        if self._executor is None:
            # spawn: the web process has threads; a forked child could inherit a held lock.
            self._executor = ProcessPoolExecutor(self.n_workers, mp_context=multiprocessing.get_context("spawn"),
                                                 initializer=_init_worker, initargs=(self.nice,))
        return self._executor

    def warm(self, vocabularies: Sequence[tuple[str, ...]]) -> None:
        """Start the workers and their decoders now (blocks until they are ready)."""
        self.check_available()
        snapshot = limits.current()
        futures = [self._pool().submit(_warm, v, self.n_best, snapshot)
                   for v in vocabularies for _ in range(self.n_workers)]
        for f in futures:
            f.result()

    async def recognize(self, data: bytes, vocabulary: tuple[str, ...]) -> dict:
        """Recognition of ``data`` as ``to_jsonable`` of a :class:`langboot.speech.Recognition`.

        Raises
        ------
        langboot.speech.AudioError
            Unreadable, empty, too short or silent audio.
        ExternalToolError
            The recognizer failed.
        """
        from langboot.speech.audio import AudioError

        self.check_available()
        pool = self._pool()
        try:
            # The worker recognizes under this request's limits (langboot.limits.current()).
            future = pool.submit(_recognize, data, tuple(vocabulary), self.n_best, limits.current())
            status, payload = await asyncio.wrap_future(future)
        except BrokenProcessPool:
            # A worker died (e.g. killed): this request fails, the next ones get a new pool.
            if self._executor is pool:
                self._executor = None
                pool.shutdown(wait=False, cancel_futures=True)
            raise ExternalToolError("the recognizer's worker process died; try again") from None
        if status == "audio":
            raise AudioError(payload)
        if status != "ok":
            raise ExternalToolError(f"the recognizer failed: {payload}")
        return payload

    def close(self) -> None:
        """Stop the recognizer workers (waiting for running requests)."""
        if self._executor is not None:
            self._executor.shutdown(wait=True, cancel_futures=True)
            self._executor = None
