"""Real ``langboot serve`` processes and Debian's Chromium for the service's end-to-end tests."""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

import httpx
import pytest

from tests.helpers import IN_CI, free_port
from tests.service.conftest import require

LANGBOOT = str(Path(sys.executable).with_name("langboot"))
CHROMIUM = "/usr/bin/chromium"
# Flags that work in this sandbox (no GPU, no network but loopback, no first-run UI).
FLAGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--autoplay-policy=no-user-gesture-required",
]


def start_serve(args: Sequence[str], log: Path, *, probe: str = "/api/health",
                timeout: float = 90.0) -> tuple[subprocess.Popen, str]:
    """Start ``langboot serve ARGS --port P`` on a free port, its output appended to ``log``,
    and wait until ``GET probe`` answers 200; returns the process and its URL. The test
    fails (with the log) when the server exits or does not answer within ``timeout`` s."""
    port = free_port()
    with open(log, "ab") as out:
        proc = subprocess.Popen([LANGBOOT, "serve", *args, "--port", str(port)], stdout=out,
                                stderr=subprocess.STDOUT, env={**os.environ, "COLUMNS": "200"})
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + timeout
    while True:
        if proc.poll() is not None:
            pytest.fail(f"langboot serve exited with {proc.returncode}:\n{log.read_text()}")
        try:
            if httpx.get(f"{url}{probe}", timeout=2).status_code == 200:
                return proc, url
        except httpx.TransportError:
            pass
        if time.monotonic() > deadline:
            proc.kill()
            proc.wait(timeout=30)
            pytest.fail(f"langboot serve did not start in {timeout:.0f} s:\n{log.read_text()}")
        time.sleep(0.2)


def stop_serve(proc: subprocess.Popen, timeout: float = 30.0) -> None:
    """Stop a server of :func:`start_serve` (SIGTERM: its graceful shutdown) and wait for it."""
    proc.terminate()
    proc.wait(timeout=timeout)


@contextlib.contextmanager
def serving(args: Sequence[str], log: Path, *, probe: str = "/api/health", timeout: float = 90.0) -> Iterator[str]:
    """:func:`start_serve` for the length of a ``with`` block; yields the URL."""
    proc, url = start_serve(args, log, probe=probe, timeout=timeout)
    try:
        yield url
    finally:
        stop_serve(proc)


def say(text: str, path: Path) -> float:
    """Write ``text`` spoken by espeak-ng (``langboot speech say``) to the WAV ``path``; its duration (s)."""
    require(shutil.which("espeak-ng") is not None, "espeak-ng", "apt-get install espeak-ng")
    subprocess.run([LANGBOOT, "speech", "say", text, "-o", str(path)], check=True, capture_output=True)
    import soundfile as sf

    return sf.info(str(path)).duration


def chromium() -> str:
    """Debian's Chromium (skips the test without it; fails it in CI)."""
    path = CHROMIUM if Path(CHROMIUM).exists() else shutil.which("chromium")
    if path is None:
        msg = "Debian's chromium is needed for the browser tests: apt-get install chromium"
        if IN_CI:
            pytest.fail(msg)
        pytest.skip(msg)
    return path


@contextlib.contextmanager
def chromium_with_microphone(profile: Path, wav: Path, viewport: dict[str, int]) -> Iterator:
    """A headless Chromium (Playwright persistent context, a fresh profile in ``profile``)
    whose fake microphone plays ``wav``."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if IN_CI:
            pytest.fail("CI needs playwright (pip install playwright)")
        pytest.skip("playwright is not installed")
    flags = FLAGS + ["--use-fake-device-for-media-stream", "--use-fake-ui-for-media-stream",
                     f"--use-file-for-fake-audio-capture={wav}"]
    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(str(profile), executable_path=chromium(), headless=True,
                                                       args=flags, viewport=viewport)
        try:
            yield context
        finally:
            context.close()


# The page's fixtures, shared by the browser test modules (import them into the module).

#: What the fake microphone says in the instruct page's tests.
SENTENCE = "the robot picks the small ball"


@pytest.fixture(scope="module")
def server(web_extra, tmp_path_factory):
    """``langboot serve`` on a free loopback port (the embedded demo world)."""
    with serving([], tmp_path_factory.mktemp("serve") / "serve.log") as url:
        yield url


@pytest.fixture(scope="module")
def spoken_instruction(tmp_path_factory) -> tuple[Path, float]:
    """The WAV the fake microphone plays, written by ``langboot speech say``."""
    path = tmp_path_factory.mktemp("mic") / "instruction.wav"
    return path, say(SENTENCE, path)


@pytest.fixture(scope="module")
def browser(tmp_path_factory, spoken_instruction):
    wav, _ = spoken_instruction
    # A fresh profile (user data dir) for every run.
    with chromium_with_microphone(tmp_path_factory.mktemp("profile"), wav, {"width": 1400, "height": 1000}) as context:
        yield context


def set_table(page, objects: list[tuple[str, str, str]]) -> None:
    """Put ``objects`` (colour, size, shape) on the instruct page's table, replacing what was there."""
    page.get_by_role("button", name="Clear table").click()
    for color, size, shape in objects:
        page.get_by_label("Colour").select_option(color)
        page.get_by_label("Size").select_option(size)
        page.get_by_label("Shape").select_option(shape)
        page.get_by_role("button", name="Add object").click()
    page.wait_for_function(f"() => document.querySelectorAll('#objects li').length === {len(objects)}")
