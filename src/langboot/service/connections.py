"""The HTTP connections of ``langboot serve``: a deadline for each request, a cap on open connections.

uvicorn times out a connection only while it is idle *between* requests
(``timeout_keep_alive``); a client that opens a connection and sends half a request
line, or trickles its headers, holds its file descriptor for ever. A few hundred such
clients exhaust the process's descriptors and shut everyone else out. This protocol
adds two rules:

- **A deadline for each request**: from its first byte (or from the connection's
  opening), a request must arrive whole (headers and body) within ``request_timeout``
  seconds; a slower one gets ``408 Request Timeout`` and the connection is closed.
- **A cap on open connections**: when a new connection would exceed
  ``max_connections``, the connection that has waited longest for a request it has not
  received yet is closed to make room (a slow client yields to a new one); if every
  open connection is being served, the new one is closed instead.

Use :func:`protocol_class` as uvicorn's ``http`` setting.
"""

from __future__ import annotations

import asyncio
import time
from typing import Any

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol

#: The answer to a request that did not arrive in time.
_TIMEOUT_RESPONSE = (b"HTTP/1.1 408 Request Timeout\r\ncontent-type: text/plain; charset=utf-8\r\n"
                     b"connection: close\r\ncontent-length: 33\r\n\r\nthe request did not arrive in time")


class DeadlineH11Protocol(H11Protocol):
    """uvicorn's h11 protocol with a request deadline and a connection cap (module docstring)."""

    request_timeout: float = 10.0
    max_connections: int = 200

    def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
        """Start the request deadline; over the cap, close the connection waiting longest."""
        self._deadline: asyncio.TimerHandle | None = None
        self._waiting_since = time.monotonic()
        super().connection_made(transport)
        self._arm()
        if len(self.connections) > self.max_connections:
            waiting = [c for c in self.connections if isinstance(c, DeadlineH11Protocol) and c._awaiting_request()]
            victim = min(waiting, key=lambda c: c._waiting_since) if waiting else self
            victim._close()

    def _awaiting_request(self) -> bool:
        """Whether this connection is still receiving a request (nothing being answered)."""
        return self.conn.their_state in (h11.IDLE, h11.SEND_BODY) and self.conn.our_state is h11.IDLE

    def _arm(self) -> None:
        if self._deadline is None and not self.transport.is_closing():
            self._waiting_since = time.monotonic()
            self._deadline = self.loop.call_later(self.request_timeout, self._too_slow)

    def _disarm(self) -> None:
        if self._deadline is not None:
            self._deadline.cancel()
            self._deadline = None

    def data_received(self, data: bytes) -> None:
        """Parse ``data``; the deadline holds while a request is still arriving."""
        super().data_received(data)
        # Armed while a request is still arriving; the keep-alive timer covers idleness.
        if self.conn.their_state in (h11.IDLE, h11.SEND_BODY) and self.conn.our_state is h11.IDLE:
            self._arm()
        else:
            self._disarm()

    def on_response_complete(self) -> None:
        """Stop the deadline (the keep-alive timeout takes over)."""
        self._disarm()
        super().on_response_complete()

    def connection_lost(self, exc: Exception | None) -> None:
        """Stop the deadline."""
        self._disarm()
        super().connection_lost(exc)

    def _too_slow(self) -> None:
        self._deadline = None
        if self.transport.is_closing() or not self._awaiting_request():
            return
        if self.conn.their_state is h11.SEND_BODY or self.cycle is not None:
            self._close()  # the app is reading the body: it sees a disconnect
            return
        self.transport.write(_TIMEOUT_RESPONSE)
        self._close()

    def _close(self) -> None:
        self._disarm()
        if self.cycle is not None and not self.cycle.response_complete:
            self.cycle.disconnected = True
            self.cycle.message_event.set()
        self.transport.close()


def protocol_class(*, request_timeout: float, max_connections: int) -> type[DeadlineH11Protocol]:
    """A :class:`DeadlineH11Protocol` subclass with these settings (uvicorn's ``http=``)."""
    if not request_timeout > 0:
        raise ValueError(f"request_timeout must be a positive number of seconds; got {request_timeout!r}")
    if max_connections < 1:
        raise ValueError(f"max_connections must be at least 1; got {max_connections!r}")
    settings: dict[str, Any] = {"request_timeout": float(request_timeout), "max_connections": int(max_connections)}
    return type("DeadlineH11Protocol", (DeadlineH11Protocol,), settings)


__all__ = ["DeadlineH11Protocol", "protocol_class"]
