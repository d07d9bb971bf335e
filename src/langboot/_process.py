"""Processes: SIGTERM cleans up like Ctrl-C, and worker processes die with their parent.

- :func:`terminate_on_sigterm` makes SIGTERM (and SIGHUP) raise :class:`Terminated` in the
  main thread, so every ``with`` block unwinds exactly as for Ctrl-C: temporary outputs
  are removed (:mod:`langboot._io`), joblib/loky stops its workers, and the process
  exits with status 128 + the signal number. After the first signal the handler stays
  in place but does nothing more, so the clean-up itself is not interrupted.
- :func:`die_with_parent` (called first thing in every worker task) ends the worker
  within a quarter second of its parent's death: even a SIGKILL of the parent, which no
  handler sees, leaves no worker behind.
- :func:`watch_parent_from_start` does the same from a worker's start-up (loky's
  initializer), so a worker killed idle or half-started goes too.
- :func:`kill_children` kills the process's remaining child processes (on the way out).
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

_watched_pid: int | None = None
#: Environment variable naming the process whose workers should die with it.
PARENT_ENV = "LANGBOOT_PARENT_PID"


class Terminated(SystemExit):
    """Raised in the main thread when the process receives SIGTERM or SIGHUP.

    A :class:`SystemExit` (exit status 128 + signal), so it passes through ``except
    Exception`` and unwinds every ``with`` block and ``finally`` clause.
    """

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(128 + signum)


def die_with_parent(poll: float = 0.25) -> bool:
    """Make this (worker) process exit soon after its parent dies, however it died.

    A daemon thread checks the parent every ``poll`` seconds and ends the process when
    it has been re-parented (the parent exited, even by SIGKILL). Linux's
    ``PR_SET_PDEATHSIG`` would be immediate but fires when the parent *thread* that
    started the worker exits, which for a reusable loky pool is any feeder thread.
    Only a direct child of the process named by ``LANGBOOT_PARENT_PID`` (set by
    :func:`langboot._parallel.run_tasks` before it starts workers) is watched, so the
    main process, threads and remote (Dask) workers are left alone. Idempotent: call it
    first thing in every task. Returns whether this process is watched.
    """
    global _watched_pid
    pid = os.getpid()
    if _watched_pid == pid:
        return True
    parent = os.getppid()
    if parent <= 1 or os.environ.get(PARENT_ENV) != str(parent):
        return False
    _watched_pid = pid

    def watch() -> None:
        while True:
            time.sleep(poll)
            if os.getppid() != parent:
                os._exit(128 + signal.SIGTERM)

    threading.Thread(target=watch, name="langboot-parent-watch", daemon=True).start()
    return True


def watch_parent_from_start() -> None:
    """Worker initializer: watch the parent from start-up, and exit if it is already gone.

    Passed to loky by :func:`langboot._parallel.run_tasks`, so a worker spawned but still
    idle (or still starting) when its parent is SIGKILLed exits too, instead of holding
    the parent's pipes until loky's idle timeout. Loky workers are direct children of
    the process named by ``LANGBOOT_PARENT_PID``: one whose parent is another process
    was re-parented before it got here.
    """
    named = os.environ.get(PARENT_ENV)
    if named is not None and named not in (str(os.getpid()), str(os.getppid())):
        os._exit(128 + signal.SIGTERM)
    die_with_parent()


def child_pids(pid: int | None = None) -> list[int]:
    """Direct children of ``pid`` (default: this process), from ``/proc`` (Linux)."""
    pid = os.getpid() if pid is None else pid
    out: list[int] = []
    try:
        tasks = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return out
    for t in tasks:
        with contextlib.suppress(OSError):
            out.extend(int(x) for x in Path(f"/proc/{pid}/task/{t}/children").read_text().split())
    return sorted(set(out))


def descendant_pids(pid: int | None = None) -> list[int]:
    """All descendants of ``pid`` (default: this process)."""
    seen: list[int] = []
    todo = child_pids(pid)
    while todo:
        c = todo.pop()
        if c in seen:
            continue
        seen.append(c)
        todo.extend(child_pids(c))
    return seen


def kill_children(sig: int = signal.SIGKILL) -> list[int]:
    """Send ``sig`` to every descendant process; returns their ids."""
    pids = descendant_pids()
    for p in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(p, sig)
    for p in pids:  # reap our own children, so none stays a zombie
        with contextlib.suppress(ChildProcessError, OSError):
            os.waitpid(p, os.WNOHANG)
    return pids


@contextlib.contextmanager
def terminate_on_sigterm(signals: tuple[int, ...] = (signal.SIGTERM, signal.SIGHUP)) -> Iterator[None]:
    """While the block runs, SIGTERM/SIGHUP raise :class:`Terminated` (like Ctrl-C).

    On the way out after a signal (or Ctrl-C), remaining child processes are killed.
    Does nothing outside the main thread (signal handlers can only be set there).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired: list[int] = []

    def handler(signum: int, frame: object) -> None:
        if fired:
            return  # already unwinding: let the clean-up finish
        fired.append(signum)
        raise Terminated(signum)

    previous = {s: signal.signal(s, handler) for s in signals}
    try:
        yield
    except BaseException as exc:
        if fired or isinstance(exc, KeyboardInterrupt):
            kill_children()
        if fired and not isinstance(exc, Terminated):
            # The signal landed in code whose own clean-up then failed (loky, for one,
            # cannot shut down an executor caught half-started): the process still ends
            # as the signal asked, with 128 + its number, not with that second error.
            raise Terminated(fired[0]) from exc
        raise
    else:
        if fired:  # the signal's exception was turned into an exit code on the way out
            kill_children()
            raise Terminated(fired[0])
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
