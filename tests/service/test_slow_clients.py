"""Slow and half-open clients cannot shut others out of the server.

Real sockets on 127.0.0.1: a server process with the protocol ``langboot serve`` uses,
under an open-file limit of 256, and 231 clients that send half a request and wait.
"""

from __future__ import annotations

import os
import resource
import socket
import subprocess
import sys
import textwrap
import time

import pytest
from typer.testing import CliRunner

from tests.helpers import free_port

SERVER = textwrap.dedent("""
    import resource, sys
    resource.setrlimit(resource.RLIMIT_NOFILE, (256, 256))
    import uvicorn
    from langboot.cli.serve import connection_cap
    from langboot.service.connections import protocol_class

    async def app(scope, receive, send):
        if scope["type"] != "http":
            return
        await send({"type": "http.response.start", "status": 200, "headers": [(b"content-length", b"2")]})
        await send({"type": "http.response.body", "body": b"ok"})

    print(connection_cap(200), flush=True)
    uvicorn.run(app, host="127.0.0.1", port=int(sys.argv[1]), log_level="error", timeout_keep_alive=5,
                http=protocol_class(request_timeout=float(sys.argv[2]), max_connections=connection_cap(200)))
""")


def get(port: int, timeout: float = 5.0) -> bytes:
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        s.sendall(b"GET / HTTP/1.1\r\nhost: x\r\nconnection: close\r\n\r\n")
        out = b""
        while chunk := s.recv(4096):
            out += chunk
        return out


@pytest.mark.slow
def test_231_slow_clients_do_not_shut_out_a_new_one(web_extra):
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft < 600:
        resource.setrlimit(resource.RLIMIT_NOFILE, (min(1024, hard), hard))
    port, timeout = free_port(), 3.0
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-c", SERVER, str(port), str(timeout)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env)
    slow: list[socket.socket] = []
    try:
        assert proc.stdout is not None
        assert int(proc.stdout.readline()) == 256 - 64  # the cap stays below the open-file limit
        for _ in range(100):
            try:
                assert get(port).endswith(b"ok")
                break
            except OSError:
                time.sleep(0.1)
        for _ in range(231):
            s = socket.create_connection(("127.0.0.1", port), timeout=5)
            s.sendall(b"GET / HTTP/1.1\r\nhost: x\r\n")  # half a request, never finished
            slow.append(s)
        start = time.monotonic()
        answer = get(port)  # makes room: the connection waiting longest is closed
        assert answer.startswith(b"HTTP/1.1 200") and answer.endswith(b"ok")
        assert time.monotonic() - start < 2
        # every slow client is closed by its deadline (408 for those still open then)
        time.sleep(timeout + 1.0)
        codes = set()
        for s in slow:
            s.settimeout(2)
            try:
                data = s.recv(4096)
            except (ConnectionResetError, TimeoutError) as exc:
                data = type(exc).__name__.encode()
            codes.add(data.split(b"\r\n")[0] if data else b"closed")
        assert codes <= {b"HTTP/1.1 408 Request Timeout", b"closed", b"ConnectionResetError"}, codes
        assert b"HTTP/1.1 408 Request Timeout" in codes
        assert get(port).endswith(b"ok")
    finally:
        for s in slow:
            s.close()
        proc.terminate()
        proc.wait(timeout=20)


def test_serve_offers_the_settings():
    from langboot.cli import app
    from langboot.cli.serve import connection_cap

    out = CliRunner().invoke(app, ["serve", "--help"], env={"COLUMNS": "200"}).output
    assert "--request-timeout" in out and "--max-connections" in out
    soft, _ = resource.getrlimit(resource.RLIMIT_NOFILE)
    assert connection_cap(10) == min(10, soft - 64) or soft == resource.RLIM_INFINITY
    assert connection_cap(10**9) <= max(1, soft - 64) or soft == resource.RLIM_INFINITY
