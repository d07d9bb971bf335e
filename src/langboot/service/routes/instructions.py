"""Instructions, typed (eq. 2) and spoken (recognition, then rescoring in context, eq. 3) (tag ``instructions``).

Typed instructions and rescoring run on the event loop's thread: the limits bound each
to a few milliseconds, less than a hand-off to a thread would cost. Recognition runs in
the recognizer's worker processes.
"""

from __future__ import annotations

import asyncio
import json
import math
import time
from typing import Annotated, Any

import pydantic_core
from fastapi import APIRouter, File, Form, Response, UploadFile, WebSocket, WebSocketDisconnect

from langboot._io import parse_json
from langboot.errors import DataFormatError, ExternalToolError, LimitExceededError
from langboot.service import schemas as S
from langboot.service.deps import (
    LimitsDep,
    ModelName,
    RecognitionDep,
    ServiceDep,
    json_body,
    read_recording,
    upload_body,
)
from langboot.service.errors import ERRORS, ApiError
from langboot.service.registry import ServedModel
from langboot.service.state import Service
from langboot.tasks import TableObject, follow_instruction, rescore
from langboot.tasks.instruct import InstructionResult

router = APIRouter(prefix="/api/models/{model}", tags=["instructions"], responses=ERRORS)


def reason(result: InstructionResult) -> str | None:
    """Why an instruction is impossible, in words (None when it is not)."""
    if not result.impossible:
        return None
    if result.refusal is not None:
        return result.refusal
    if result.judgement is not None:
        return f"{result.verdict}: {result.judgement.reason}"
    if result.inconsistent:
        return "the words contradict each other under the model (their probability is 0)"
    return "impossible in this context: no action on any object on the table fits the words"


def _number(x: float) -> float | None:
    """A float as :func:`~langboot._json.to_jsonable` writes it (non-finite: None)."""
    return float(x) if math.isfinite(x) else None


def instruct_response(model: str, text: str, objects: list[TableObject], result: InstructionResult) -> dict[str, Any]:
    """The fields of :class:`~langboot.service.schemas.InstructResponse` for ``result``, as JSON values.

    The same values as ``to_jsonable(result)`` (the one JSON of an instruction's answer,
    as the CLI's --json prints it; a test holds the two equal), written directly: the
    generic conversion of every field of every choice cost a fifth of the request.
    """
    names = [str(o) for o in objects]
    choices = [{"rank": k + 1, "action": c.action,
                "object": names[c.object_index] if c.object is objects[c.object_index] else str(c.object),
                "object_index": c.object_index, "p": _number(c.probability)}
               for k, c in enumerate(result.choices)]
    best = result.best
    return {
        "model": model, "instruction": text, "words": list(result.words),
        "out_of_vocabulary": list(result.out_of_vocabulary),
        "mapped": {str(k): list(v) for k, v in result.mapped.items()}, "ignored": list(result.ignored),
        "suggestions": {str(k): list(v) for k, v in result.suggestions.items()}, "refusal": result.refusal,
        "verdict": result.verdict, "impossible": result.impossible,
        "reason": reason(result), "evidence_probability": _number(result.evidence_probability),
        "objects": [{"name": n, "features": dict(o.features)} for n, o in zip(names, objects, strict=True)],
        "choices": choices, "best": None if best is None else choices[result.choices.index(best)],
    }


def follow(served: ServedModel, objects: list[TableObject], text: str) -> dict[str, Any]:
    """Follow ``text`` with ``objects`` on the table (eq. 2): the response as JSON values.

    The fields of :class:`~langboot.service.schemas.InstructResponse` (the tests check
    every answer against it); plain values, not pydantic models, because building
    and validating some 40 models per answer cost as much as the inference.

    Raises
    ------
    ApiError
        422 for an invalid instruction.
    """
    try:
        result = follow_instruction(served.model, objects, text)
    except ValueError as exc:
        raise ApiError(422, "invalid_instruction", f"instruction: {exc}", "instruction") from None
    return instruct_response(served.name, text, objects, result)


@router.post("/instruct", response_model=S.InstructResponse, dependencies=[json_body])
async def instruct(model: ModelName, body: S.InstructRequest, service: ServiceDep) -> Response:
    """Rank every (action, object) pair on the table for a typed instruction (eq. 2)."""
    # Run on the event loop, not in a thread: the limits bound this work to a few
    # milliseconds, and a thread hand-off would cost about as much as the work itself.
    served = service.model(model)
    text = service.instruction(body.instruction)
    objects = service.objects(served, body.objects)
    # Plain JSON values serialized once (pydantic's serializer), no model built.
    return Response(pydantic_core.to_json(follow(served, objects, text)), media_type="application/json")


@router.post("/speech", response_model=S.SpeechResponse, dependencies=[upload_body])
async def speech(
    model: ModelName,
    audio: Annotated[UploadFile, File(description="A WAV or FLAC recording (any rate, any channels).")],
    objects: Annotated[str, Form(description='The objects on the table, as a JSON list, e.g. '
                                             '["yellow small circle", "green2 small box"].')],
    service: ServiceDep,
    limits: LimitsDep,
    recognition: RecognitionDep,
) -> S.SpeechResponse:
    """Recognize a spoken instruction, rescore the N-best list with the table (eq. 3), follow the winner."""
    served = service.model(model)
    listed = objects_field(objects)
    if not isinstance(listed, list) or not all(isinstance(o, str | dict) for o in listed):
        raise ApiError(422, "invalid_field", "objects: must be a JSON list of object names or mappings",
                       "objects")
    table = service.objects(served, listed)
    data, _ = await read_recording(audio, limits)
    from langboot.speech.audio import AudioError

    if service.pending_audio >= limits.max_pending_audio:
        raise ApiError(503, "busy", f"{service.pending_audio} recordings are waiting for the recognizer (the "
                       f"limit is {limits.max_pending_audio}); try again in a few seconds")
    service.pending_audio += 1  # one event loop: no lock needed
    try:
        rec = await recognition.recognize(data, served.model.vocabulary)
    except AudioError as exc:
        raise ApiError(422, "bad_audio", f"audio: {exc}", "audio") from None
    finally:
        service.pending_audio -= 1
    # Rescoring is bounded by the limits (N-best x objects) like a typed instruction: on the loop too.
    return speech_response(served, table, rec)


def objects_field(text: str) -> Any:
    """The ``objects`` form field parsed as JSON, nested no deeper than ``max_json_depth``.

    Raises
    ------
    ApiError
        400 for text that is not JSON, 422 for JSON nested too deeply (which the JSON
        decoder would meet with a ``RecursionError``).
    """
    from langboot import limits as decoding_limits
    from langboot._io import json_depth

    maximum = int(decoding_limits.get("max_json_depth"))
    too_deep = False
    try:
        listed = json.loads(text)
    except RecursionError:
        listed, too_deep = None, True
    except json.JSONDecodeError as exc:
        raise ApiError(400, "malformed_json", f"objects: not valid JSON ({exc})", "objects") from None
    except ValueError as exc:  # e.g. an integer of thousands of digits
        raise ApiError(422, "invalid_field", f"objects: {str(exc)[:200]}", "objects") from None
    if too_deep or json_depth(listed) > maximum:
        raise ApiError(422, "invalid_field", f"objects: nested deeper than {maximum} levels (the limit "
                       "max_json_depth); a list of names or mappings is 2 or 3 deep", "objects")
    return listed


def speech_response(served: ServedModel, table: list[TableObject], rec: dict) -> S.SpeechResponse:
    """The answer to a recording: what was heard, the N-best list rescored with the table, the winner followed."""
    nbest = [(" ".join(h["words"]), float(h["prob"])) for h in rec["nbest"] if h["words"]]
    recognition = S.RecognitionOut(words=rec["words"], duration=rec["duration"],
                                   nbest=[{"words": w, "p": p} for w, p in nbest])
    if not nbest:
        return S.SpeechResponse(model=served.name, recognition=recognition, rescored=[], winner=None,
                                best_by_score=None, changed_by_context=False, instruction=None)
    result = rescore(served.model, table, nbest)
    total = sum(h.score for h in result.hypotheses)
    rescored = [
        S.HypothesisOut(rank=k + 1, words=h.hypothesis.text, asr_p=h.hypothesis.probability,
                        out_of_vocabulary=list(h.out_of_vocabulary), per_object=list(h.per_object), score=h.score,
                        p_context=h.score / total if total > 0 else 0.0, verdict=h.verdict)
        for k, h in enumerate(result.hypotheses)
    ]
    best = result.best
    winner = best.hypothesis.text if best is not None else None
    instruction = None
    if winner is not None:
        instruction = S.InstructResponse.model_validate(follow(served, table, winner))
    by_score = result.best_by_score
    return S.SpeechResponse(model=served.name, recognition=recognition, rescored=rescored, winner=winner,
                            best_by_score=None if by_score is None else by_score.hypothesis.text,
                            changed_by_context=winner is not None and winner != nbest[0][0], instruction=instruction)


# -- spoken instructions streamed while they are spoken: .../speech/stream (a WebSocket) --
# Spoken instructions streamed while they are spoken: ``.../speech/stream`` (a WebSocket; tag ``instructions``).
#
# The page sends the samples while the person speaks; the recognizer's worker searches
# them as they come (:meth:`~langboot.service.recognition.RecognitionPool.open_stream`),
# so that "Stop" leaves only the end of the search, the lattice, the N-best list and the
# rescoring with the table (eq. 3). The protocol, one connection per utterance:
#
# 1. the client sends one text message, JSON: ``{"objects": [...], "sample_rate": 16000}``
#    (the objects on the table, as for ``POST .../speech``; the samples must be 16 kHz);
# 2. the server answers ``{"type": "ready"}``;
# 3. the client sends the samples as binary messages: little-endian signed 16-bit PCM,
#    mono, 16 kHz, each at most ``max_stream_block_bytes``, in all at most
#    ``max_audio_seconds``;
# 4. the client sends ``{"type": "stop"}``; the server answers with
#    ``{"type": "status", "status": "queued", "ahead": k}`` while other recordings are
#    decoded before this one, ``{"type": "status", "status": "decoding"}``, then
#    ``{"type": "result", "result": SpeechResponse, "timings": {...}}`` (the same answer as
#    ``POST .../speech``; the seconds the server spent, by stage) and closes the
#    connection (1000).
#
# An error is one message ``{"type": "error", "error": {"status", "code", "message",
# "field"}}`` (the JSON of every other error of the API), then the connection closes with
# the code ``4000 + status`` (e.g. 4422). A client that closes the connection before
# "stop" cancels the utterance.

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
                    kind = parse_json(text, "the stream's message").get("type") if text.startswith("{") else None
                except (DataFormatError, LimitExceededError):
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


__all__ = [
    "STREAM_GRACE_SECONDS", "STREAM_RATE", "follow", "instruct_response", "objects_field", "reason", "router",
    "speech_response",
]
