"""Spoken instructions streamed while they are spoken: ``.../speech/stream`` (a WebSocket; tag ``instructions``).

The page sends the samples while the person speaks; the recognizer's worker searches
them as they come (:meth:`~langboot.service.recognition.RecognitionPool.open_stream`),
so that "Stop" leaves only the end of the search, the lattice, the N-best list and the
rescoring with the table (eq. 3). The protocol, one connection per utterance:

1. the client sends one text message, JSON: ``{"objects": [...], "sample_rate": 16000}``
   (the objects on the table, as for ``POST .../speech``; the samples must be 16 kHz);
2. the server answers ``{"type": "ready"}``;
3. the client sends the samples as binary messages: little-endian signed 16-bit PCM,
   mono, 16 kHz, each at most ``max_stream_block_bytes``, in all at most
   ``max_audio_seconds``;
4. the client sends ``{"type": "stop"}``; the server answers with
   ``{"type": "status", "status": "queued", "ahead": k}`` while other recordings are
   decoded before this one, ``{"type": "status", "status": "decoding"}``, then
   ``{"type": "result", "result": SpeechResponse, "timings": {...}}`` (the same answer as
   ``POST .../speech``; the seconds the server spent, by stage) and closes the
   connection (1000).

An error is one message ``{"type": "error", "error": {"status", "code", "message",
"field"}}`` (the JSON of every other error of the API), then the connection closes with
the code ``4000 + status`` (e.g. 4422). A client that closes the connection before
"stop" cancels the utterance.
"""

from __future__ import annotations

import asyncio
import json
import time
from typing import Any

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from langboot.errors import ExternalToolError
from langboot.service.errors import ApiError
from langboot.service.routes.instructions import speech_response
from langboot.service.state import Service

router = APIRouter(prefix="/api/models/{model}", tags=["instructions"])

#: The only sample rate of a stream (the recognizer's).
STREAM_RATE = 16000
#: Seconds a stream may stay open beyond ``max_audio_seconds`` before it is closed (408).
STREAM_GRACE_SECONDS = 10.0


async def _error(websocket: WebSocket, exc: ApiError) -> None:
    body = {"status": exc.status, "code": exc.code, "message": exc.message, "field": exc.field}
    try:
        await websocket.send_json({"type": "error", "error": body})
        await websocket.close(code=4000 + exc.status, reason=exc.code)
    except (WebSocketDisconnect, RuntimeError):
        pass  # the client is gone


def _start(service: Service, model: str, text: str) -> tuple[Any, list]:
    """The served model and the table of the first message; ApiError for what is wrong in it."""
    served = service.model(model)
    if len(text) > service.limits.max_json_bytes:
        raise ApiError(413, "request_too_large", f"the first message is {len(text)} characters; the limit is "
                       f"{service.limits.max_json_bytes}")
    from langboot.service.routes.instructions import objects_field

    start = objects_field(text)
    if not isinstance(start, dict):
        raise ApiError(422, "invalid_field", 'the first message must be a JSON object: {"objects": [...], '
                       f'"sample_rate": {STREAM_RATE}}}')
    rate = start.get("sample_rate")
    if rate != STREAM_RATE or isinstance(rate, bool):
        raise ApiError(422, "bad_audio", f"sample_rate: a stream is {STREAM_RATE} Hz 16-bit mono PCM; got "
                       f"{rate!r} (send other rates as a WAV file to POST .../speech)", "sample_rate")
    listed = start.get("objects")
    if not isinstance(listed, list) or not all(isinstance(o, str | dict) for o in listed):
        raise ApiError(422, "invalid_field", "objects: must be a JSON list of object names or mappings", "objects")
    return served, service.objects(served, listed)


@router.websocket("/speech/stream")
async def speech_stream(websocket: WebSocket, model: str) -> None:
    """Recognize a spoken instruction while it is spoken, then rescore and follow it as ``POST .../speech``."""
    from langboot.speech.audio import AudioError

    service: Service = websocket.app.state.service
    limits = service.limits
    await websocket.accept()
    stream = None
    try:
        try:
            first = await websocket.receive()
            if first["type"] == "websocket.disconnect":
                raise WebSocketDisconnect(first.get("code", 1000))
            if first.get("text") is None:
                raise ApiError(400, "bad_message", 'the first message must be text, JSON: {"objects": [...], '
                               f'"sample_rate": {STREAM_RATE}}}')
            served, table = _start(service, model, first["text"])
            if service.recognition is None:
                raise ApiError(503, "speech_unavailable", "this service has no speech recognizer")
            if service.pending_audio >= limits.max_pending_audio:
                raise ApiError(503, "busy", f"{service.pending_audio} recordings are being recognized (the limit "
                               f"is {limits.max_pending_audio}); try again in a few seconds")
            stream = await service.recognition.open_stream(served.model.vocabulary)
            service.pending_audio += 1
            await websocket.send_json({"type": "ready"})
            max_samples = int(limits.max_audio_seconds * STREAM_RATE)
            # A recording lasts at most max_audio_seconds: a client that neither sends
            # nor stops does not hold a decoder for longer than that and a grace period.
            deadline = time.monotonic() + limits.max_audio_seconds + STREAM_GRACE_SECONDS
            while True:
                try:
                    message = await asyncio.wait_for(websocket.receive(), max(0.0, deadline - time.monotonic()))
                except TimeoutError:
                    raise ApiError(408, "stream_timeout", f"the recording did not stop within "
                                   f"{limits.max_audio_seconds + STREAM_GRACE_SECONDS:g} s") from None
                if message["type"] == "websocket.disconnect":
                    raise WebSocketDisconnect(message.get("code", 1000))
                data = message.get("bytes")
                if data is not None:
                    if len(data) > limits.max_stream_block_bytes:
                        raise ApiError(413, "request_too_large", f"a block of {len(data)} bytes; the limit is "
                                       f"{limits.max_stream_block_bytes} bytes")
                    if stream.samples + len(data) // 2 > max_samples:
                        raise ApiError(422, "audio_too_long", f"audio: more than {limits.max_audio_seconds:g} s "
                                       "of audio", "audio")
                    stream.feed(data)
                    continue
                text = message.get("text") or ""
                try:
                    kind = json.loads(text).get("type") if text.startswith("{") else None
                except json.JSONDecodeError:
                    kind = None
                if kind != "stop":
                    raise ApiError(400, "bad_message", 'after the first message, only binary samples and '
                                   f'{{"type": "stop"}} are understood; got {text[:80]!r}')
                break
            stop = time.perf_counter()
            sent: list[asyncio.Task] = []

            def on_queue(ahead: int) -> None:
                # Called by the pool while this recording waits: tell the page, in order.
                msg = {"type": "status", "status": "queued", "ahead": ahead} if ahead else \
                    {"type": "status", "status": "decoding"}
                previous = sent[-1] if sent else None

                async def send() -> None:
                    if previous is not None:
                        await previous
                    try:
                        await websocket.send_json(msg)
                    except (WebSocketDisconnect, RuntimeError):
                        pass  # the client is gone; the recognition ends anyway

                sent.append(asyncio.ensure_future(send()))

            try:
                rec = await stream.finish(on_queue=on_queue)
            except AudioError as exc:
                raise ApiError(422, "bad_audio", f"audio: {exc}", "audio") from None
            finally:
                timings: dict[str, float] = dict(stream.timings)
                stream = None
                service.pending_audio -= 1
                if sent:
                    await sent[-1]
            t0 = time.perf_counter()
            answer = speech_response(served, table, rec).model_dump(mode="json")
            timings.update(stop_to_decoded=t0 - stop, rescore=time.perf_counter() - t0)
            await websocket.send_json({"type": "result", "result": answer, "timings": timings})
            await websocket.close(code=1000)
        except AudioError as exc:  # a block refused by the recognizer's worker (e.g. its length limit)
            await _error(websocket, ApiError(422, "bad_audio", f"audio: {exc}", "audio"))
        except ApiError as exc:
            await _error(websocket, exc)
        except ExternalToolError as exc:
            await _error(websocket, ApiError(503, "tool_unavailable", str(exc)))
    except WebSocketDisconnect:
        pass
    finally:
        if stream is not None:
            service.pending_audio -= 1
            await stream.cancel()


__all__ = ["STREAM_GRACE_SECONDS", "STREAM_RATE", "router"]
