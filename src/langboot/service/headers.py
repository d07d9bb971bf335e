"""The outermost layer of the service: security headers on every response, and the access log.

:class:`SecureApp` is the application :func:`~langboot.service.app.create_app` builds:
FastAPI with one more layer around its whole middleware stack, outside even
Starlette's error middleware, so that a 500 gets the headers as a 200 does, and every
request gets one line in the access log (when it is on) whatever happens to it.
"""

from __future__ import annotations

import logging
import time

from fastapi import FastAPI
from starlette.types import ASGIApp, Message, Receive, Scope, Send

#: The page loads nothing but its own files: no inline script, no other origin, never in a frame.
#: ``data:`` images are the table's pictures and the executed action's animation; ``blob:``
#: is for recordings played back.
CONTENT_SECURITY_POLICY = "; ".join([
    "default-src 'self'",
    "script-src 'self'",
    "style-src 'self'",
    "img-src 'self' data: blob:",
    "media-src 'self' data: blob:",
    "connect-src 'self'",
    "worker-src 'self' blob:",
    "object-src 'none'",
    "base-uri 'none'",
    "form-action 'self'",
    "frame-ancestors 'none'",
])

#: The headers added to every response (a response that sets one itself keeps its own).
SECURITY_HEADERS: tuple[tuple[bytes, bytes], ...] = (
    (b"content-security-policy", CONTENT_SECURITY_POLICY.encode("ascii")),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"x-frame-options", b"DENY"),
    (b"cross-origin-opener-policy", b"same-origin"),
)

#: The access log's logger: one INFO line per request (``langboot serve --access-log``).
ACCESS_LOGGER = "langboot.service.access"


class SecurityHeaders:
    """ASGI layer: add :data:`SECURITY_HEADERS` to every HTTP response, and log each request.

    Parameters
    ----------
    app : ASGI app
        The wrapped application.
    access_log : bool
        Log one line per request to :data:`ACCESS_LOGGER`: client address, method, path
        (without the query string), status, bytes sent and milliseconds. Never a body,
        a header or the query.
    """

    def __init__(self, app: ASGIApp, *, access_log: bool = False) -> None:
        self.app = app
        self.logger = logging.getLogger(ACCESS_LOGGER) if access_log else None

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        status = 0
        sent = 0
        start = time.perf_counter()

        async def secured(message: Message) -> None:
            nonlocal status, sent
            if message["type"] == "http.response.start":
                status = message["status"]
                have = {name.lower() for name, _ in message.get("headers", [])}
                extra = [(k, v) for k, v in SECURITY_HEADERS if k not in have]
                message = {**message, "headers": [*message.get("headers", []), *extra]}
            elif message["type"] == "http.response.body":
                sent += len(message.get("body", b""))
            await send(message)

        try:
            await self.app(scope, receive, secured)
        finally:
            if self.logger is not None:
                client = scope.get("client") or ("-", 0)
                self.logger.info('%s "%s %s" %d %d %.1fms', client[0], scope.get("method", "-"),
                                 scope.get("path", "-"), status or 500, sent, 1000 * (time.perf_counter() - start))


class SecureApp(FastAPI):
    """FastAPI with :class:`SecurityHeaders` around its whole middleware stack.

    Parameters
    ----------
    access_log : bool
        Log one line per request (see :class:`SecurityHeaders`).
    **kwargs
        Passed to :class:`fastapi.FastAPI`.
    """

    def __init__(self, *, access_log: bool = False, **kwargs) -> None:
        self.access_log = access_log
        super().__init__(**kwargs)

    def build_middleware_stack(self) -> ASGIApp:
        """FastAPI's stack (error middleware, user middleware, routes) inside :class:`SecurityHeaders`."""
        return SecurityHeaders(super().build_middleware_stack(), access_log=self.access_log)


__all__ = ["ACCESS_LOGGER", "CONTENT_SECURITY_POLICY", "SECURITY_HEADERS", "SecureApp", "SecurityHeaders"]
