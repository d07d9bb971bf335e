"""Killing langboot at any point loses nothing and leaves nothing behind.

The CLI (``report -j 2``) is killed with SIGTERM and SIGKILL at several points of its
work: once its hidden build folder exists, and once it has worker processes. Each time
the earlier report must be intact, no worker may survive, and after SIGTERM nothing may
be left behind (after SIGKILL, which no process can see, the hidden build folder goes
with the next run). The folder swap itself is killed just before and just after the
exchange, in a separate process.
"""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from langboot._io import MARKER, remove_stale
from langboot._process import descendant_pids

pytestmark = pytest.mark.slow

CLI = [sys.executable, "-c", "from langboot.cli import main; main()"]


def digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    from langboot.data import Corpus, Schema, write_corpus
    from langboot.language.describer import describe_experiments
    from langboot.world import make_instructions, simulate

    root = tmp_path_factory.mktemp("kill") / "bn"
    schema = Schema.paper()
    sim = simulate(40, seed=np.random.default_rng(0))
    desc = describe_experiments(sim.records, 3, seed=np.random.default_rng(1))
    write_corpus(Corpus(root, schema, {"sent-lab": desc.dataset(schema)}, sim.experiments(schema),
                        make_instructions()), root)
    return root


def start(data: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen(CLI + ["-q", "report", "--data", str(data), "-o", str(out), "-j", "2",
                                   "--repetitions", "60"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def wait_for(cond, proc: subprocess.Popen, timeout: float = 120.0) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.02)
    return False


def test_sigterm_and_sigkill_keep_the_old_report_and_leave_no_worker(data, tmp_path):
    out = tmp_path / "report"
    first = subprocess.run(CLI + ["-q", "report", "--data", str(data), "-o", str(out), "-j", "1",
                                  "--repetitions", "1"], capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr
    before = digest(out)
    assert MARKER in before

    def building() -> bool:
        return any(p.name.startswith(".report.langboot-tmp-") for p in tmp_path.iterdir())

    for sig in (signal.SIGTERM, signal.SIGKILL):
        for point in ("building", "workers"):
            proc = start(data, out)
            seen: set[int] = set()

            def has_workers(proc=proc, seen=seen) -> bool:
                kids = descendant_pids(proc.pid)
                seen.update(kids)
                return any("python" in Path(f"/proc/{k}/cmdline").read_bytes().decode(errors="replace")
                           for k in kids if alive(k))

            reached = wait_for(building if point == "building" else has_workers, proc)
            assert reached, f"the report finished before the {point} point: {proc.communicate()}"
            seen.update(descendant_pids(proc.pid))
            proc.send_signal(sig)
            _, err = proc.communicate(timeout=120)
            expected = 128 + signal.SIGTERM if sig == signal.SIGTERM else -signal.SIGKILL
            assert proc.returncode == expected, f"{sig.name} at {point}: {err.decode(errors='replace')}"
            deadline = time.monotonic() + 10
            while any(alive(k) for k in seen) and time.monotonic() < deadline:
                time.sleep(0.05)
            assert not [k for k in seen if alive(k)], f"workers survived {sig.name} at {point}"
            assert digest(out) == before, f"the old report changed after {sig.name} at {point}"
            if sig == signal.SIGKILL:
                remove_stale(out)  # what the next run does first
            assert sorted(p.name for p in tmp_path.iterdir()) == ["report"], f"{sig.name} at {point} left files"


SWAP = textwrap.dedent("""
    import os, signal, sys
    import langboot._io as io
    when = sys.argv[2]
    real = io.exchange
    def exchange(a, b):
        if when == "before":
            os.kill(os.getpid(), signal.SIGKILL)
        done = real(a, b)
        if when == "after":
            os.kill(os.getpid(), signal.SIGKILL)
        return done
    io.exchange = exchange
    with io.atomic_directory(sys.argv[1], kind="report") as tmp:
        (tmp / "index.html").write_text("new")
""")


@pytest.mark.parametrize(("when", "expected"), [("before", "old"), ("after", "new")])
def test_a_kill_at_the_folder_swap_leaves_one_whole_report(tmp_path, when, expected):
    from langboot._io import atomic_directory

    out = tmp_path / "r"
    with atomic_directory(out, kind="report") as tmp:
        (tmp / "index.html").write_text("old")
    r = subprocess.run([sys.executable, "-c", SWAP, str(out), when], capture_output=True, text=True, timeout=120)
    assert r.returncode == -signal.SIGKILL, r.stderr
    assert (out / "index.html").read_text() == expected
    assert (out / MARKER).is_file()
    remove_stale(out)
    assert os.listdir(tmp_path) == ["r"]


@pytest.mark.parametrize("delay", [0.0, 0.3])
def test_sigkill_while_workers_start_leaves_no_worker(data, tmp_path, delay):
    """Workers spawned but still idle (or still starting) when the CLI is SIGKILLed exit
    too: they watch the parent from start-up (a loky initializer), not from their first
    task. Before that fix, idle workers survived for minutes holding the CLI's pipes."""
    out = tmp_path / "report"
    proc = start(data, out)
    assert wait_for(lambda: len(descendant_pids(proc.pid)) >= 2, proc, timeout=60)
    time.sleep(delay)
    seen = set(descendant_pids(proc.pid))
    proc.kill()
    proc.communicate(timeout=30)  # hangs if a survivor keeps the pipes open
    deadline = time.monotonic() + 10
    while any(alive(k) for k in seen) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [k for k in seen if alive(k)], f"processes survived a SIGKILL {delay} s after the workers appeared"
