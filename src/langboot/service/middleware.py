"""ASGI middleware of the service: the request body's size limit, checked before it is read."""

from __future__ import annotations

from fastapi import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from langboot.service.errors import ApiError, too_large
from langboot.service.limits import ServiceLimits

#: Content types of the endpoints that take a JSON body, and of those that take uploads.
JSON_TYPES = ("application/json",)
UPLOAD_TYPES = ("multipart/form-data",)


class BodyLimitMiddleware:
    """Refuse bodies of a type no endpoint takes (415) and bodies over the limit (413), before they are read.

    From ``Content-Length`` when the client sends one; otherwise while the body streams
    in, as soon as it passes the limit. Uploads (multipart) may be up to
    ``max_body_bytes``, everything else up to ``max_json_bytes``. A body of any other
    content type (a raw ``audio/wav``, say) is refused as such (415) whatever its size:
    no endpoint takes it, and a size limit would misname the problem.
    """

    def __init__(self, app: ASGIApp, limits: ServiceLimits) -> None:
        self.app = app
        self.limits = limits

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope["headers"])
        ctype = headers.get(b"content-type", b"").decode("latin-1").lower()
        kind = ctype.split(";")[0].strip()
        if kind and kind not in JSON_TYPES + UPLOAD_TYPES:
            await ApiError(415, "unsupported_media_type",
                           f"the API takes {' or '.join(JSON_TYPES + UPLOAD_TYPES)} bodies; got {kind!r}"
                           " (send audio as a multipart upload, field 'audio')")\
                .response()(scope, receive, send)
            return
        limit = self.limits.max_body_bytes if ctype.startswith(UPLOAD_TYPES) else self.limits.max_json_bytes
        declared = headers.get(b"content-length")
        if declared is not None:
            try:
                size = int(declared)
            except ValueError:
                await ApiError(400, "bad_content_length", "the Content-Length header is not a number")\
                    .response()(scope, receive, send)
                return
            if size > limit:
                await too_large(size, limit).response()(scope, receive, send)
                return
        received = 0

        async def limited() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    # An HTTPException passes through FastAPI's body parsing unchanged.
                    raise HTTPException(413, too_large(received, limit).message)
            return message

        await self.app(scope, limited, send)


__all__ = ["JSON_TYPES", "UPLOAD_TYPES", "BodyLimitMiddleware"]
