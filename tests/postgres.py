"""A throwaway PostgreSQL server for the tests (Debian's ``postgresql`` package).

:func:`start` runs ``initdb`` and ``pg_ctl start`` in a temporary folder, listening on a
unix socket there only (no TCP port), as the ``postgres`` user when the tests run as
root (PostgreSQL refuses to run as root). :func:`fresh_database` makes an empty database
for one test.
"""

from __future__ import annotations

import glob
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.helpers import IN_CI, free_port


def _bindir() -> Path | None:
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=lambda p: int(Path(p).parts[4]))
    return Path(found[-1]).parent if found else None


@dataclass
class Server:
    """A running server: its socket folder, port and data folder."""

    bindir: Path
    root: Path
    port: int

    @property
    def url(self) -> str:
        """SQLAlchemy URL of the ``postgres`` database (psycopg 3, over the unix socket)."""
        return self.url_of("postgres")

    def url_of(self, database: str) -> str:
        return f"postgresql+psycopg://postgres@/{database}?host={self.root}&port={self.port}"

    def stop(self) -> None:
        _run(self.bindir / "pg_ctl", "-D", str(self.root / "data"), "-m", "immediate", "-w", "stop", check=False)
        shutil.rmtree(self.root, ignore_errors=True)


def _as_postgres(*args: str) -> list[str]:
    return ["runuser", "-u", "postgres", "--", *args] if os.geteuid() == 0 else list(args)


def _run(*args: object, check: bool = True) -> subprocess.CompletedProcess:
    r = subprocess.run(_as_postgres(*map(str, args)), capture_output=True, text=True, timeout=60)
    if check and r.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, args))} failed ({r.returncode}): {r.stderr.strip()[-800:]}")
    return r


def unavailable(why: str) -> None:
    """Skip, or fail under CI=true: CI must run the PostgreSQL tests."""
    if IN_CI:
        pytest.fail(f"CI needs PostgreSQL (apt-get install postgresql): {why}")
    pytest.skip(why)


def start() -> Server:
    """Start a server in a new temporary folder (skips, or fails in CI, without PostgreSQL)."""
    bindir = _bindir()
    if bindir is None:
        unavailable("PostgreSQL is not installed (/usr/lib/postgresql/*/bin/initdb; apt-get install postgresql)")
    assert bindir is not None
    try:
        import psycopg  # noqa: F401
    except ImportError:
        unavailable("psycopg is not installed: pip install 'langboot[postgres]'")
    if os.geteuid() == 0 and shutil.which("runuser") is None:
        unavailable("running as root without runuser: PostgreSQL refuses to run as root")
    root = Path(tempfile.mkdtemp(prefix="langboot-pg-"))
    if os.geteuid() == 0:
        shutil.chown(root, "postgres", "postgres")
    port = free_port()  # it only names the socket file (.s.PGSQL.PORT)
    server = Server(bindir, root, port)
    try:
        _run(bindir / "initdb", "-D", root / "data", "-A", "trust", "-U", "postgres", "-E", "UTF8",
             "--locale=C", "--no-sync")
        opts = f"-k {root} -p {port} -c listen_addresses='' -c max_connections=50"
        _run(bindir / "pg_ctl", "-D", root / "data", "-l", root / "log", "-o", opts, "-w", "-t", "30", "start")
    except (RuntimeError, subprocess.TimeoutExpired) as exc:
        log = (root / "log").read_text(errors="replace")[-800:] if (root / "log").exists() else ""
        server.stop()
        unavailable(f"could not start PostgreSQL: {exc} {log}")
    return server


_counter = 0


def fresh_database(server_url: str) -> str:
    """A new, empty database on the server of ``server_url``; returns its URL."""
    global _counter
    import psycopg
    from sqlalchemy.engine import make_url

    u = make_url(server_url)
    _counter += 1
    name = f"t{os.getpid()}_{_counter}"
    q = u.query
    with psycopg.connect(dbname=u.database, user=u.username, host=q["host"], port=q["port"], autocommit=True) as c:
        c.execute(f'CREATE DATABASE "{name}"')
    return u.set(database=name).render_as_string(hide_password=False)
