"""Speech recognition for the service: pocketsphinx in worker processes.

A pocketsphinx decoder is neither thread-safe nor quick (a few hundred milliseconds of
CPU per utterance with the lattice), and it would hold the interpreter while typed
instructions wait. So the audio is decoded and recognized in worker processes, each
with its own :class:`~langboot.speech.PocketsphinxRecognizer` per vocabulary (built at
start-up by :meth:`RecognitionPool.warm`, kept for every request); the web process
only checks limits, rescores and renders.

Two ways in: a whole recording (:meth:`RecognitionPool.recognize`, the upload), and a
*stream* (:meth:`RecognitionPool.open_stream`): the samples are searched in the worker
while they are being recorded, so that when the speaker stops only the end of the
search, the lattice and the N-best list are left. A stream lives in one worker (its
decoder's state is there), so each worker is a process of its own with its own queue
of tasks, done in order; a new stream or recording goes to the worker with the least
work.
"""

from __future__ import annotations

import asyncio
import itertools
import multiprocessing
import os
import re
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from langboot import limits
from langboot._json import to_jsonable
from langboot.errors import ExternalToolError
from langboot.limits import Limits

SPEECH_INSTALL = "pip install 'langboot[speech]'"

_RECOGNIZERS: dict[tuple[str, ...], Any] = {}
_STREAMS: dict[int, Any] = {}  # in a worker: the open utterances, by stream id
#: Decoders each worker starts per vocabulary at start-up, for streams (more are made when needed).
WARM_STREAM_DECODERS = 2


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


def _timed_recognize(data: bytes, vocabulary: tuple[str, ...], n_best: int, snapshot: Limits) -> tuple[str, Any, float]:
    """Worker: :func:`_recognize`, and the seconds it took in the worker."""
    t0 = time.perf_counter()
    status, payload = _recognize(data, vocabulary, n_best, snapshot)
    return status, payload, time.perf_counter() - t0


def _stream_open(sid: int, vocabulary: tuple[str, ...], n_best: int, live: bool, snapshot: Limits) -> tuple[str, Any]:
    """Worker: start stream ``sid`` (a decoder of its own)."""
    from langboot.errors import LangbootError

    try:
        with limits.override(snapshot):
            _STREAMS[sid] = _recognizer(vocabulary, n_best).start_utterance(live=live)
    except (LangbootError, ValueError) as exc:
        return "tool", str(exc)
    return "ok", None


def _stream_feed(sid: int, data: bytes, snapshot: Limits) -> tuple[str, Any]:
    """Worker: search the next samples of stream ``sid`` (16-bit PCM, 16 kHz)."""
    from langboot.errors import LimitExceededError

    utterance = _STREAMS.get(sid)
    if utterance is None:
        return "tool", f"stream {sid} is not open in this worker"
    try:
        with limits.override(snapshot):
            utterance.feed_pcm16(data)
    except LimitExceededError as exc:
        _STREAMS.pop(sid, None)
        return "audio", str(exc)
    return "ok", utterance.duration


def _stream_finish(sid: int, snapshot: Limits) -> tuple[str, Any, float]:
    """Worker: end stream ``sid``; its recognition, and the seconds the end took in the worker."""
    from langboot.errors import LangbootError
    from langboot.speech.audio import AudioError

    t0 = time.perf_counter()
    utterance = _STREAMS.pop(sid, None)
    if utterance is None:
        return "tool", f"stream {sid} is not open in this worker", 0.0
    try:
        with limits.override(snapshot):
            out = "ok", to_jsonable(utterance.finish())
    except AudioError as exc:
        out = "audio", str(exc)
    except (LangbootError, ValueError) as exc:
        out = "tool", str(exc)
    return (*out, time.perf_counter() - t0)


def _stream_cancel(sid: int) -> None:
    """Worker: drop stream ``sid`` (its decoder goes back to the spares)."""
    utterance = _STREAMS.pop(sid, None)
    if utterance is not None:
        utterance.cancel()


def _warm(vocabulary: tuple[str, ...], n_best: int, live: bool, snapshot: Limits) -> None:
    """Worker: build the recognizer, run its decoder on noise, and start decoders for streams.

    The noise goes through both ways in (a whole recording, and a stream to its end
    with the lattice), so that a first request pays no first-use cost.
    """
    import numpy as np

    from langboot.speech.audio import AudioError, to_pcm16

    noise = 0.05 * np.random.default_rng(0).standard_normal(8000)
    with limits.override(snapshot):
        recognizer = _recognizer(vocabulary, n_best)
        recognizer.recognize(noise)
        utterances = [recognizer.start_utterance(live=live) for _ in range(WARM_STREAM_DECODERS)]
        for u in utterances:
            u.feed_pcm16(to_pcm16(noise))
            try:
                u.finish()
            except AudioError:  # noise may be heard as nothing: the decoder is back in the spares anyway
                pass


class _Worker:
    """One worker process (an executor of one process, so that its tasks run in order)."""

    def __init__(self, pool: RecognitionPool) -> None:
        self.pool = pool
        self.executor: ProcessPoolExecutor | None = None
        self.streams = 0  # open streams
        self.heavy: list[asyncio.Future] = []  # recognitions and stream ends submitted, not done yet

    def executor_or_new(self) -> ProcessPoolExecutor:
        if self.executor is None:
            # spawn: the web process has threads; a forked child could inherit a held lock.
            self.executor = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                                                initializer=_init_worker, initargs=(self.pool.nice,))
        return self.executor

    @property
    def load(self) -> int:
        return self.streams + len(self.heavy)

    async def call(self, fn: Callable[..., Any], *args: Any, heavy: bool = False,
                   on_queue: Callable[[int], None] | None = None) -> Any:
        """Run ``fn(*args)`` in this worker after the tasks before it.

        For heavy tasks, ``on_queue(k)`` is called with the number of heavy tasks still
        ahead of this one, each time it changes (0: this one is running).

        Raises
        ------
        ExternalToolError
            If the worker process died (the next task starts a new one).
        """
        executor = self.executor_or_new()
        try:
            future = asyncio.wrap_future(executor.submit(fn, *args))
        except BrokenProcessPool:
            self._lost(executor)
            raise ExternalToolError("the recognizer's worker process died; try again") from None
        ahead = list(self.heavy) if heavy else []
        if heavy:
            self.heavy.append(future)
        try:
            while True:
                ahead = [f for f in ahead if not f.done()]
                if on_queue is not None:
                    on_queue(len(ahead))
                if not ahead:
                    break
                await asyncio.wait([future, *ahead], return_when=asyncio.FIRST_COMPLETED)
                if future.done():
                    break
            return await future
        except BrokenProcessPool:
            # A worker died (e.g. killed): this request fails, the next ones get a new process.
            self._lost(executor)
            raise ExternalToolError("the recognizer's worker process died; try again") from None
        finally:
            if heavy:
                self.heavy.remove(future)

    def _lost(self, executor: ProcessPoolExecutor) -> None:
        if self.executor is executor:
            self.executor = None
            executor.shutdown(wait=False, cancel_futures=True)

    def pids(self) -> list[int]:
        return [] if self.executor is None else list(self.executor._processes)

    def close(self) -> None:
        if self.executor is not None:
            self.executor.shutdown(wait=True, cancel_futures=True)
            self.executor = None


class RecognitionStream:
    """A recording recognized while it is made (:meth:`RecognitionPool.open_stream`).

    :meth:`feed` the 16 kHz 16-bit PCM blocks as they arrive (they are searched in the
    worker in order; blocks that arrive while the worker is busy are sent together),
    then :meth:`finish` for the recognition, or :meth:`cancel`.

    Attributes
    ----------
    samples : int
        Samples received so far.
    timings : dict of str to float
        After :meth:`finish`: ``flush`` (seconds waiting for the blocks still being
        searched), ``queue`` (waiting behind other recordings' ends), ``finish`` (the
        end of the search, the lattice and the N-best list, in the worker) and
        ``total``.
    """

    def __init__(self, worker: _Worker, sid: int, vocabulary: tuple[str, ...], snapshot: Limits) -> None:
        self._worker = worker
        self._sid = sid
        self._vocabulary = vocabulary
        self._snapshot = snapshot
        self._buffer = bytearray()
        self._pump: asyncio.Task | None = None
        self._error: BaseException | None = None
        self._closed = False
        self.samples = 0
        self.timings: dict[str, float] = {}

    async def _open(self) -> None:
        pool = self._worker.pool
        status, payload = await self._worker.call(_stream_open, self._sid, self._vocabulary, pool.n_best,
                                                  pool.stream_search == "live", self._snapshot)
        if status != "ok":
            raise ExternalToolError(f"the recognizer failed: {payload}")

    def _raise_error(self) -> None:
        if self._error is not None:
            raise self._error

    async def _drain(self) -> None:
        from langboot.speech.audio import AudioError

        while self._buffer and self._error is None:
            data, self._buffer = bytes(self._buffer), bytearray()
            try:
                status, payload = await self._worker.call(_stream_feed, self._sid, data, self._snapshot)
            except ExternalToolError as exc:
                self._error = exc
                return
            if status == "audio":
                self._error = AudioError(payload)
            elif status != "ok":
                self._error = ExternalToolError(f"the recognizer failed: {payload}")

    def feed(self, data: bytes) -> None:
        """Queue a block of samples (little-endian 16-bit PCM, 16 kHz, mono) for the search.

        Raises
        ------
        langboot.speech.AudioError
            If an earlier block was refused (e.g. past the length limit).
        ExternalToolError
            If the recognizer failed.
        ValueError
            If the stream is finished or cancelled.
        """
        if self._closed:
            raise ValueError("this recognition stream is finished (or cancelled)")
        self._raise_error()
        self.samples += len(data) // 2
        self._buffer += data
        if self._pump is None or self._pump.done():
            self._pump = asyncio.ensure_future(self._drain())

    async def finish(self, on_queue: Callable[[int], None] | None = None) -> dict:
        """The recognition (``to_jsonable`` of a :class:`langboot.speech.Recognition`).

        ``on_queue(k)`` is told how many other recordings' ends are ahead of this one
        in its worker, each time that changes (0: this one is being decoded).

        Raises
        ------
        langboot.speech.AudioError
            Empty, too short, silent or too long audio.
        ExternalToolError
            The recognizer failed.
        """
        from langboot.speech.audio import AudioError

        if self._closed:
            raise ValueError("this recognition stream is finished (or cancelled)")
        self._closed = True
        t0 = time.perf_counter()
        try:
            if self._pump is not None:
                await self._pump
            self._raise_error()
            t1 = time.perf_counter()
            queued: list[float] = []

            def queue(k: int) -> None:
                if k == 0 and not queued:
                    queued.append(time.perf_counter())
                if on_queue is not None:
                    on_queue(k)

            status, payload, worker_seconds = await self._worker.call(_stream_finish, self._sid, self._snapshot,
                                                                      heavy=True, on_queue=queue)
        finally:
            self._worker.streams -= 1
        t2 = time.perf_counter()
        self.timings = {"flush": t1 - t0, "queue": (queued[0] if queued else t2) - t1, "finish": worker_seconds,
                        "total": t2 - t0}
        if status == "audio":
            raise AudioError(payload)
        if status != "ok":
            raise ExternalToolError(f"the recognizer failed: {payload}")
        return payload

    async def cancel(self) -> None:
        """Drop the stream (nothing to do when it is finished)."""
        if self._closed:
            return
        self._closed = True
        self._worker.streams -= 1
        if self._pump is not None:
            await self._pump
        try:
            await self._worker.call(_stream_cancel, self._sid)
        except ExternalToolError:
            pass  # the worker is gone, and the stream with it


class RecognitionPool:
    """Recognize WAV/FLAC bytes, or streams of samples, in ``n_workers`` processes.

    The processes start on first use, or at start-up with :meth:`warm`.

    Parameters
    ----------
    n_workers : int
        Worker processes (each holds its own decoders).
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
    stream_search : {"batch", "live"}
        When a stream's samples are searched (:meth:`PocketsphinxRecognizer.start_utterance
        <langboot.speech.PocketsphinxRecognizer.start_utterance>`): "batch" (the
        default) at the end, all at once, exactly as an upload of the same samples;
        "live" as they arrive, which leaves about half the work for the end, but
        estimates the cepstral mean as the samples come, so the words heard can differ
        from an upload's.
    """

    def __init__(self, *, n_workers: int = 1, n_best: int = 10, nice: int = 19,
                 stream_search: str = "batch") -> None:
        if isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1:
            raise ValueError(
                f"the parameter n_workers of RecognitionPool must be a positive integer; got {n_workers!r}"
            )
        if stream_search not in ("batch", "live"):
            raise ValueError(
                f"the parameter stream_search of RecognitionPool must be 'batch' or 'live'; got {stream_search!r}"
            )
        self.stream_search = stream_search
        self.n_workers = n_workers
        self.n_best = n_best
        self.nice = nice
        self._workers = [_Worker(self) for _ in range(n_workers)]
        self._ids = itertools.count(1)

    @staticmethod
    def check_available() -> None:
        """Raise :class:`ExternalToolError` naming the extra when pocketsphinx cannot be imported."""
        try:
            import pocketsphinx  # noqa: F401
            import soundfile  # noqa: F401
        except ImportError as exc:
            raise ExternalToolError(f"speech recognition is not available ({exc}); install: {SPEECH_INSTALL}") from None

    def warm(self, vocabularies: Sequence[tuple[str, ...]]) -> None:
        """Start the workers and their decoders now (blocks until they are ready)."""
        self.check_available()
        snapshot = limits.current()
        futures = [w.executor_or_new().submit(_warm, v, self.n_best, self.stream_search == "live", snapshot)
                   for v in vocabularies for w in self._workers]
        for f in futures:
            f.result()

    def _least_busy(self) -> _Worker:
        return min(self._workers, key=lambda w: w.load)

    def queue_length(self) -> int:
        """Recordings and stream ends waiting for, or being decoded by, the workers."""
        return sum(len(w.heavy) for w in self._workers)

    def worker_pids(self) -> list[int]:
        """Process ids of the running worker processes."""
        return [pid for w in self._workers for pid in w.pids()]

    async def recognize(self, data: bytes, vocabulary: tuple[str, ...],
                        on_queue: Callable[[int], None] | None = None) -> dict:
        """Recognition of ``data`` as ``to_jsonable`` of a :class:`langboot.speech.Recognition`.

        ``on_queue`` as for :meth:`RecognitionStream.finish`.

        Raises
        ------
        langboot.speech.AudioError
            Unreadable, empty, too short or silent audio.
        ExternalToolError
            The recognizer failed.
        """
        from langboot.speech.audio import AudioError

        self.check_available()
        # The worker recognizes under this request's limits (langboot.limits.current()).
        status, payload, _ = await self._least_busy().call(
            _timed_recognize, data, tuple(vocabulary), self.n_best, limits.current(), heavy=True, on_queue=on_queue)
        if status == "audio":
            raise AudioError(payload)
        if status != "ok":
            raise ExternalToolError(f"the recognizer failed: {payload}")
        return payload

    async def open_stream(self, vocabulary: tuple[str, ...]) -> RecognitionStream:
        """A new :class:`RecognitionStream` on the worker with the least work.

        Raises
        ------
        ExternalToolError
            If pocketsphinx is missing or its worker failed.
        """
        self.check_available()
        worker = self._least_busy()
        stream = RecognitionStream(worker, next(self._ids), tuple(vocabulary), limits.current())
        worker.streams += 1
        try:
            await stream._open()
        except BaseException:
            worker.streams -= 1
            raise
        return stream

    def close(self) -> None:
        """Stop the recognizer workers (waiting for running requests)."""
        for w in self._workers:
            w.close()


__all__ = ["RecognitionPool", "RecognitionStream", "audio_info"]
