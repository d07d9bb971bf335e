"""Take the page's screenshots (docs/web.png, docs/images/page-*.png) in headless Debian Chromium (Playwright).

Run from the repository root: ``.venv/bin/python docs/screenshot.py``. It starts
``langboot serve`` (the embedded demo world; the physics world's camera when MuJoCo is
installed) on a free loopback port and takes:

- ``docs/web.png``: the whole page after a spoken instruction (sent as a WAV from
  ``langboot speech say`` through the page's file input: the same upload as a recording),
  the word explorer and the side-by-side view;
- ``docs/images/page-typed.png``: a typed instruction, its verdict and the explanation
  of its probabilities;
- ``docs/images/page-impossible.png``: an impossible request (no "Do it" button);
- ``docs/images/page-stale.png``: the table changed after an answer (marked out of date);
- ``docs/images/page-voice.png``: a spoken instruction explained (what was heard, the
  candidates, the one the table chose and why): the speech endpoint's real answer for
  an espeak-ng recording, shown by ``window.langboot.showSpokenResult``;
- ``docs/images/page-phone.png``: the page 390 px wide (a phone), one column;
- ``docs/images/api-docs.png``: ``/docs``, Swagger UI 5 served locally.
"""

from __future__ import annotations

import json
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
DOCS = Path(__file__).parent
IMAGES = DOCS / "images"
LANGBOOT = str(Path(sys.executable).with_name("langboot"))
TABLE = [("yellow", "small", "circle"), ("green2", "small", "box"), ("blue", "medium", "circle"),
         ("green1", "big", "box")]
ONE_BALL = [("yellow", "small", "circle"), ("green2", "small", "box"), ("blue", "big", "box")]


def set_table(page, objects) -> None:
    page.get_by_role("button", name="Clear table").click()
    for color, size, shape in objects:
        page.get_by_label("Colour").select_option(color)
        page.get_by_label("Size").select_option(size)
        page.get_by_label("Shape").select_option(shape)
        page.get_by_role("button", name="Add object").click()
    page.wait_for_function(f"() => document.querySelectorAll('#objects li').length === {len(objects)}")
    page.wait_for_selector("#examples button")


def follow(page, text: str) -> None:
    page.get_by_label("Instruction").fill(text)
    page.get_by_role("button", name="Follow").click()
    page.wait_for_function("""text => { const r = window.langboot.state.result;
        return r !== null && r.instruction === text && !window.langboot.state.stale; }""", arg=text)
    page.mouse.move(0, 0)  # no button left highlighted under the pointer
    page.wait_for_timeout(400)  # the table's picture with the chosen object marked


def say(text: str, path: Path) -> Path:
    subprocess.run([LANGBOOT, "speech", "say", text, "-o", str(path)], check=True, stdout=subprocess.DEVNULL)
    return path


def main() -> None:
    IMAGES.mkdir(exist_ok=True)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen([LANGBOOT, "serve", "--port", str(port)], stdout=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    tmp = tempfile.TemporaryDirectory()
    spoken = say("the robot taps the blue ball", Path(tmp.name) / "instruction.wav")
    # A sentence whose recognized N-best list the table reorders (the first candidate is not the one chosen).
    reordered = say("the robot pushes the small ball and it rolls", Path(tmp.name) / "reordered.wav")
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
            set_table(page, TABLE)

            # The whole page after a spoken instruction.
            page.get_by_label("or send a WAV file").set_input_files(str(spoken))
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
            page.screenshot(path=str(DOCS / "web.png"), full_page=True)

            section = page.locator("#instruct-section")
            set_table(page, ONE_BALL)  # the only ball on the table, and its small p explained
            follow(page, "the robot picks the ball please")
            section.screenshot(path=str(IMAGES / "page-typed.png"))

            page.get_by_label("Colour").select_option("blue")
            page.get_by_label("Size").select_option("big")
            page.get_by_label("Shape").select_option("box")
            page.get_by_role("button", name="Add object").click()
            page.wait_for_selector("#stale-note:not([hidden])")
            page.wait_for_timeout(400)
            page.locator("main").screenshot(path=str(IMAGES / "page-stale.png"))

            set_table(page, [("green2", "small", "box"), ("blue", "big", "box")])
            follow(page, "grasps the ball")
            section.screenshot(path=str(IMAGES / "page-impossible.png"))

            # A spoken instruction explained: the real answer of the speech endpoint.
            set_table(page, TABLE)
            objects = [f"{c} {s} {sh}" for c, s, sh in TABLE]
            with open(reordered, "rb") as f:
                answer = httpx.post(f"{url}/api/models/demo/speech", files={"audio": ("i.wav", f, "audio/wav")},
                                    data={"objects": json.dumps(objects)}, timeout=60).json()
            page.evaluate("json => window.langboot.showSpokenResult(json)", answer)
            page.wait_for_selector("#voice-steps li")
            page.wait_for_timeout(400)
            section.screenshot(path=str(IMAGES / "page-voice.png"))

            phone = ctx.new_page()
            phone.set_viewport_size({"width": 390, "height": 844})
            phone.goto(url)
            phone.wait_for_selector("body[data-ready=true]")
            set_table(phone, TABLE[:3])
            follow(phone, "the robot taps the ball")
            phone.screenshot(path=str(IMAGES / "page-phone.png"), full_page=True)

            docs = ctx.new_page()
            docs.goto(f"{url}/docs")
            docs.wait_for_selector(".opblock")
            docs.screenshot(path=str(IMAGES / "api-docs.png"))
            ctx.close()
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        tmp.cleanup()
    print(f"wrote {DOCS / 'web.png'} and {IMAGES}/*.png")


if __name__ == "__main__":
    main()
