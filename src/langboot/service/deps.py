"""The routes' dependencies: the app's state (``request.app.state``) and request checks.

A route asks for what it needs by type, e.g. ``service: ServiceDep`` or
``limits: LimitsDep``; FastAPI reads it from the app the request came to, so a route
holds no state of its own and the same router serves any number of apps.

Every dependency here is ``async``: FastAPI runs a plain-``def`` dependency in its
thread pool, a hand-off per request (and a contest for the interpreter with the event
loop) for work of microseconds.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Annotated

from fastapi import Depends, Path, Request

from langboot.service.errors import ApiError
from langboot.service.limits import ServiceLimits
from langboot.service.middleware import JSON_TYPES, UPLOAD_TYPES
from langboot.service.physics import PhysicsActor
from langboot.service.recognition import RecognitionPool
from langboot.service.registry import ModelRegistry
from langboot.service.scene import SceneRenderer
from langboot.service.state import Service


async def get_service(request: Request) -> Service:
    """The :class:`~langboot.service.state.Service` of the app serving ``request``."""
    service: Service = request.app.state.service
    return service


ServiceDep = Annotated[Service, Depends(get_service)]


async def get_registry(service: ServiceDep) -> ModelRegistry:
    """The served models."""
    return service.registry


async def get_limits(service: ServiceDep) -> ServiceLimits:
    """The limits every request is checked against."""
    return service.limits


async def get_recognition(service: ServiceDep) -> RecognitionPool:
    """The recognizer pool.

    Raises
    ------
    ApiError
        503 when the app was built without one.
    """
    if service.recognition is None:
        raise ApiError(503, "speech_unavailable", "this service has no speech recognizer")
    return service.recognition


async def get_renderer(service: ServiceDep) -> SceneRenderer:
    """What draws the table.

    Raises
    ------
    ApiError
        503 when the app was built without one.
    """
    if service.renderer is None:
        raise ApiError(503, "renderer_unavailable", "this service has no scene renderer")
    return service.renderer


async def get_actor(service: ServiceDep) -> PhysicsActor | None:
    """The physics world's actor, or None when the service has no physics world."""
    return service.actor


RegistryDep = Annotated[ModelRegistry, Depends(get_registry)]
LimitsDep = Annotated[ServiceLimits, Depends(get_limits)]
RecognitionDep = Annotated[RecognitionPool, Depends(get_recognition)]
RendererDep = Annotated[SceneRenderer, Depends(get_renderer)]
ActorDep = Annotated[PhysicsActor | None, Depends(get_actor)]

#: The path parameter naming a served model.
ModelName = Annotated[str, Path(description="A served model's name (GET /api/models).", max_length=70)]


def content_type(allowed: tuple[str, ...]) -> Callable[[Request], Awaitable[None]]:
    """A dependency refusing (415) a request whose content type is not one of ``allowed``."""
    async def check(request: Request) -> None:
        got = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if got not in allowed:
            raise ApiError(415, "unsupported_media_type",
                           f"this endpoint takes {' or '.join(allowed)}; got {got or 'no content type'!r}")
    return check


#: ``dependencies=[json_body]``: the endpoint takes JSON only.
json_body = Depends(content_type(JSON_TYPES))
#: ``dependencies=[upload_body]``: the endpoint takes multipart uploads only.
upload_body = Depends(content_type(UPLOAD_TYPES))

__all__ = [
    "ActorDep", "LimitsDep", "ModelName", "RecognitionDep", "RegistryDep", "RendererDep", "ServiceDep",
    "content_type", "get_actor", "get_limits", "get_recognition", "get_registry", "get_renderer", "get_service",
    "json_body", "upload_body",
]


async def read_recording(audio, limits: ServiceLimits) -> tuple[bytes, float]:
    """An uploaded recording's bytes and duration (s), checked before any recognition: a
    file that is not audio (422 ``bad_audio``) or longer than ``max_audio_seconds`` (422
    ``audio_too_long``)."""
    from langboot.service.recognition import audio_info
    from langboot.speech.audio import AudioError

    data = await audio.read()
    try:
        duration, _ = audio_info(data)
    except AudioError as exc:
        raise ApiError(422, "bad_audio", f"audio: {exc}", "audio") from None
    if duration > limits.max_audio_seconds:
        raise ApiError(422, "audio_too_long",
                       f"audio: {duration:.1f} s of audio; the limit is {limits.max_audio_seconds:g} s", "audio")
    return data, duration
