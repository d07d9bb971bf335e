"""Take docs/web.png: the page of `langboot serve` in headless Debian Chromium (Playwright).

Run from the repository root: ``.venv/bin/python docs/screenshot.py``. It starts
``langboot serve`` (the embedded demo world) on a free loopback port, puts three objects
on the table, sends a spoken instruction (a WAV from ``langboot speech say``, through the
page's file input: the same upload as a recording), opens the word explorer and the
side-by-side view, and saves the page.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
from playwright.sync_api import sync_playwright

FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]
OUT = Path(__file__).with_name("web.png")


def main() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen([str(Path(sys.executable).with_name("langboot")), "serve", "--port", str(port)],
                            stdout=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    tmp = tempfile.TemporaryDirectory()
    wav = Path(tmp.name) / "instruction.wav"
    subprocess.run([str(Path(sys.executable).with_name("langboot")), "speech", "say", "the robot taps the blue ball",
                    "-o", str(wav)], check=True, stdout=subprocess.DEVNULL)
    try:
        for _ in range(300):
            try:
                if httpx.get(f"{url}/api/health", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                time.sleep(0.3)
        with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
            ctx = p.chromium.launch_persistent_context(profile, executable_path="/usr/bin/chromium", headless=True,
                                                       args=FLAGS, viewport={"width": 1360, "height": 900})
            page = ctx.new_page()
            page.goto(url)
            page.wait_for_selector("body[data-ready=true]")
            page.get_by_role("button", name="Clear table").click()
            for color, size, shape in [("yellow", "small", "circle"), ("green2", "small", "box"),
                                       ("blue", "medium", "circle"), ("green1", "big", "box")]:
                page.get_by_label("Colour").select_option(color)
                page.get_by_label("Size").select_option(size)
                page.get_by_label("Shape").select_option(shape)
                page.get_by_role("button", name="Add object").click()
            page.get_by_label("or send a WAV file").set_input_files(str(wav))
            page.wait_for_selector("#instruct-result:not([hidden])", timeout=60000)
            if page.locator("#execute").is_visible():  # with the physics world
                page.get_by_role("button", name="Do it in the physics world").click()
                page.wait_for_selector("#physics-result:not([hidden])", timeout=120000)
                page.wait_for_function("() => document.getElementById('animation').naturalWidth > 0")
            page.get_by_label("Word", exact=True).select_option("rolls")
            page.get_by_role("button", name="Explore word").click()
            page.wait_for_selector("#word-detail:not([hidden])")
            page.get_by_role("button", name="Compare").click()
            page.wait_for_selector("#compare-result:not([hidden])")
            page.wait_for_timeout(300)
            page.screenshot(path=str(OUT), full_page=True)
            ctx.close()
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        tmp.cleanup()
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
