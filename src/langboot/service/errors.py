"""Errors of the service: one JSON shape for every failure, and the handlers that give it.

Every error, whether raised by a route (:class:`ApiError`), by FastAPI's request
validation, by Starlette's routing (unknown path, wrong method) or by a bug, is
answered as ``{"error": {"status", "code", "message", "field"}}``; a 503 adds
``Retry-After``. :data:`EXCEPTION_HANDLERS` is handed to :class:`fastapi.FastAPI`.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Callable, Coroutine
from typing import Any

from fastapi import Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from starlette.exceptions import HTTPException as StarletteHTTPException

from langboot.errors import ExternalToolError
from langboot.service import schemas as S

#: The error responses of the API routes, for the OpenAPI schema (``responses=ERRORS``).
ERRORS: dict[int | str, dict[str, Any]] = {
    400: {"model": S.ErrorResponse, "description": "Malformed request (e.g. JSON that does not parse)."},
    404: {"model": S.ErrorResponse, "description": "Unknown model or word."},
    413: {"model": S.ErrorResponse, "description": "Request body over the size limit."},
    415: {"model": S.ErrorResponse, "description": "Wrong content type."},
    422: {"model": S.ErrorResponse, "description": "Invalid field, unknown value, or over a limit."},
    503: {"model": S.ErrorResponse, "description": "Too many recordings waiting, or the recognizer is missing."},
}
#: The responses of an endpoint that answers with an SVG drawing: the drawing, or an error.
SVG_RESPONSES: dict[int | str, dict[str, Any]] = {**ERRORS, 200: {"content": {"image/svg+xml": {}}}}


@functools.cache
def _server_paths() -> re.Pattern[str]:
    """Absolute paths that start in one of this machine's top-level folders (``/home/...``, ``/tmp/...``)."""
    try:
        tops = sorted(e.name for e in os.scandir("/") if e.is_dir())
    except OSError:
        tops = []
    tops = [t for t in tops if t not in ("api", "static", "docs", "docs-assets")] or ["_none_"]
    alternatives = "|".join(re.escape(t) for t in tops)
    return re.compile(rf"(?<![\w.:/])/(?:{alternatives})(?:/[^\s'\"<>:,;()]*)*")


def hide_paths(text: str) -> str:
    """``text`` with every absolute path of this machine replaced by its last part.

    A message may quote an exception that names a file (``/srv/models/m.json``); the
    client learns the file's name (``m.json``), never where the server keeps it. The
    API's own paths (``/api/...``) are not folders of the machine and stay.

    Examples
    --------
    >>> hide_paths("no such file: /tmp/langboot/data/world.bif (read at start-up)")
    'no such file: world.bif (read at start-up)'
    >>> hide_paths("POST /api/models/demo/act")
    'POST /api/models/demo/act'
    """
    return _server_paths().sub(lambda m: m.group(0).rstrip("/").rsplit("/", 1)[-1] or "/", text)


class ApiError(Exception):
    """An error answered as ``{"error": {status, code, message, field}}``."""

    def __init__(self, status: int, code: str, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.status, self.code, self.message, self.field = status, code, message, field

    def response(self) -> JSONResponse:
        """The error as a JSON response (``{"error": {...}}``; 503 adds ``Retry-After``)."""
        body = {"error": {"status": self.status, "code": self.code, "message": hide_paths(self.message),
                          "field": self.field}}
        headers = {"Retry-After": "5"} if self.status == 503 else None
        return JSONResponse(body, status_code=self.status, headers=headers)


def too_large(size: int, limit: int) -> ApiError:
    """The 413 of a request body of ``size`` bytes over ``limit``."""
    return ApiError(413, "request_too_large", f"the request body is {size} bytes; the limit is {limit} bytes")


def validation_error(exc: RequestValidationError) -> ApiError:
    """FastAPI's validation error as an :class:`ApiError`: 400 for JSON that does not
    parse, else 422 naming the first invalid field."""
    errors = exc.errors()
    first = errors[0] if errors else {}
    loc = [str(x) for x in first.get("loc", ()) if x != "body"]
    if first.get("type") == "json_invalid":
        return ApiError(400, "malformed_json", f"the request body is not valid JSON: {first.get('msg', '')}")
    msg = first.get("msg", "invalid request")
    return ApiError(422, "invalid_field", f"{'.'.join(loc) or 'body'}: {msg}", ".".join(loc) or None)


async def api_error(request: Request, exc: ApiError) -> Response:
    """An :class:`ApiError` raised by a route or a dependency."""
    return exc.response()


async def invalid_request(request: Request, exc: RequestValidationError) -> Response:
    """A request that FastAPI's validation refused (400 or 422)."""
    return validation_error(exc).response()


#: Codes of the HTTP errors raised by Starlette's routing and by the body limit.
HTTP_CODES = {404: "not_found", 405: "method_not_allowed", 413: "request_too_large"}


async def http_error(request: Request, exc: StarletteHTTPException) -> Response:
    """An HTTP error of Starlette's (unknown path, wrong method, body cut at the limit)."""
    return ApiError(exc.status_code, HTTP_CODES.get(exc.status_code, "http_error"), str(exc.detail)).response()


async def tool_unavailable(request: Request, exc: Exception) -> Response:
    """An external tool (pocketsphinx, Graphviz, ...) missing or failing: 503."""
    return ApiError(503, "tool_unavailable", str(exc)).response()


async def unexpected(request: Request, exc: Exception) -> Response:
    """Any other exception: 500, naming the exception."""
    return ApiError(500, "internal_error", f"the service failed: {type(exc).__name__}: {exc}").response()


#: The handlers of :func:`langboot.service.app.create_app`, by exception class.
EXCEPTION_HANDLERS: dict[int | type[Exception], Callable[[Request, Any], Coroutine[Any, Any, Response]]] = {
    ApiError: api_error,
    RequestValidationError: invalid_request,
    StarletteHTTPException: http_error,
    Exception: unexpected,
    ExternalToolError: tool_unavailable,
}

__all__ = ["ERRORS", "EXCEPTION_HANDLERS", "SVG_RESPONSES", "ApiError", "hide_paths", "too_large", "validation_error"]
