"""Teaching an empty learner in a real browser (Debian's Chromium, driven by Playwright).

``langboot serve`` runs for real, with the physics world and a fresh database. Through
the teach page, the robot does 40 things in MuJoCo (the object and action drawn as the
experimenter of the physics runs draws them), and each clip is described three times by
typing into the page: the project's describer writes the sentences, from what a person
watching the clip saw (:func:`langboot.experiments.teach.witnessed_record`). Then the
learned network links every colour word to Color and "rolls" to an effect node, the
taught model follows "rolls the ball", the learner and its model survive a restart, and
one description spoken through Chromium's fake microphone joins an experience with the
recognizer's N-best list.

With ``LANGBOOT_SCREENSHOTS=DIR`` the test saves the page's states as PNG files there
(docs/images/teach-*.png are made so).
"""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import httpx
import numpy as np
import pytest

from tests.service.live import chromium_with_microphone, say, start_serve, stop_serve

pytestmark = pytest.mark.slow
pytest.importorskip("sqlalchemy")
pytest.importorskip("mujoco")

N_EXPERIENCES = 40
N_DESCRIPTIONS = 3
SPOKEN = "the robot taps the ball and the ball rolls"
SHOTS = os.environ.get("LANGBOOT_SCREENSHOTS")


class Server:
    """``langboot serve`` with the physics world over one database; restartable."""

    def __init__(self, tmp: Path, model_file: Path) -> None:
        self.tmp, self.model_file = tmp, model_file
        self.db = tmp / "teach.sqlite"
        self.log = tmp / "serve.log"
        self.proc: subprocess.Popen | None = None
        self.url = ""

    def start(self) -> None:
        self.proc, self.url = start_serve(
            ["--model", f"demo={self.model_file}", "--scene", "physics", "--database", str(self.db),
             "--physics-cache", str(self.tmp / "physics")], self.log, probe="/api/teach", timeout=120)

    def stop(self) -> None:
        if self.proc is not None:
            stop_serve(self.proc, timeout=60)
            self.proc = None


@pytest.fixture(scope="module")
def server(web_extra, registry, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("teach-serve")
    model_file = tmp / "demo.json"
    registry["demo"].model.save(model_file)
    s = Server(tmp, model_file)
    s.start()
    yield s
    s.stop()


@pytest.fixture(scope="module")
def microphone(tmp_path_factory) -> tuple[Path, float]:
    """The WAV Chromium's fake microphone plays: a description spoken by espeak-ng."""
    path = tmp_path_factory.mktemp("mic") / "description.wav"
    return path, say(SPOKEN, path)


@pytest.fixture(scope="module")
def browser(tmp_path_factory, microphone):
    wav, _ = microphone
    with chromium_with_microphone(tmp_path_factory.mktemp("profile"), wav, {"width": 1100, "height": 1000}) as context:
        yield context


# Text whose colour has a contrast below 4.5:1 with the background it is drawn on (WCAG 2
# relative luminance; the background is the nearest ancestor's opaque background colour).
LOW_CONTRAST = """() => {
  const lum = (c) => {
    const [r, g, b] = c.match(/[0-9.]+/g).slice(0, 3).map((x) => {
      const v = Number(x) / 255;
      return v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4;
    });
    return 0.2126 * r + 0.7152 * g + 0.0722 * b;
  };
  const opaque = (c) => { const m = c.match(/[0-9.]+/g); return m && (m.length < 4 || Number(m[3]) === 1); };
  const out = [];
  for (const e of document.querySelectorAll("body *")) {
    const text = [...e.childNodes].some((n) => n.nodeType === 3 && n.textContent.trim());
    if (!text || !e.checkVisibility()) continue;
    let b = e, bg = null;
    while (b && !bg) { const c = getComputedStyle(b).backgroundColor; if (opaque(c)) bg = c; b = b.parentElement; }
    const fg = lum(getComputedStyle(e).color), back = lum(bg || "rgb(255,255,255)");
    const ratio = (Math.max(fg, back) + 0.05) / (Math.min(fg, back) + 0.05);
    if (ratio < 4.5) out.push(`${e.tagName}#${e.id}.${e.className}: ${ratio.toFixed(2)}`);
  }
  return out;
}"""


def _shot(page, name: str, selector: str | None = None) -> None:
    if not SHOTS:
        return
    Path(SHOTS).mkdir(parents=True, exist_ok=True)
    target = page.locator(selector) if selector else page
    target.screenshot(path=str(Path(SHOTS) / f"teach-{name}.png"), **({} if selector else {"full_page": True}))


def _plan(n: int, seed: int = 0) -> list[tuple[str, str, str, str]]:
    """(colour, size, shape, action) of each experience, drawn as the physics runs' experimenter draws them."""
    from langboot.experiments.physics import ACTION_PROBABILITIES, ACTIONS
    from langboot.world.physics.objects import ALL_OBJECTS

    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        o = ALL_OBJECTS[int(rng.integers(len(ALL_OBJECTS)))]
        out.append((o.color, o.size, o.shape, ACTIONS[int(rng.choice(3, p=ACTION_PROBABILITIES))]))
    return out


def _act(page, colour: str, size: str, shape: str, action: str, expected_id: int) -> dict:
    page.get_by_role("button", name="Clear").click()
    page.get_by_label("Colour").select_option(colour)
    page.get_by_label("Size").select_option(size)
    page.get_by_label("Shape").select_option(shape)
    page.get_by_role("button", name="Add object").click()
    page.get_by_label("Action").select_option(action)
    page.locator("#target").select_option("0")
    page.get_by_role("button", name="Act", exact=True).click()
    page.wait_for_selector(f"#experience[data-id='{expected_id}']", timeout=90000)
    return page.evaluate("state.experience")


def _teach(page, text: str, version: int) -> None:
    page.get_by_label("Description").fill(text)
    page.get_by_role("button", name="Teach", exact=True).click()
    page.wait_for_selector(f"body[data-version='{version + 1}']", timeout=30000)


def test_teach_an_empty_learner(server, browser, microphone):
    from langboot.data.lexicon import COLOR_WORDS
    from langboot.experiments.teach import EFFECT_NODES, witnessed_record
    from langboot.language.describer import Describer

    started = time.monotonic()
    page = browser.new_page()
    problems: list[str] = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.goto(f"{server.url}/teach", wait_until="load")
    page.wait_for_function("() => document.getElementById('next').textContent.includes('creating a learner')")
    _shot(page, "new-learner")
    page.get_by_label("Name").fill("kid")
    page.get_by_role("button", name="Create").click()
    page.wait_for_function("() => document.getElementById('next').textContent.includes('Put one or more objects')")

    describer = Describer(seed=0)
    version = 0
    for i, (colour, size, shape, action) in enumerate(_plan(N_EXPERIENCES)):
        e = _act(page, colour, size, shape, action, i + 1)
        assert e["action"] == action and e["record"]["Color"] == colour and e["truth"] is not None
        if i == 0:
            _shot(page, "clip", "#act-section")
        seen = witnessed_record(e["truth"], e["event"])
        for _ in range(N_DESCRIPTIONS):
            _teach(page, describer.describe(seen, group=i).text, version)
            version += 1
        if i == 0:
            _shot(page, "typed")
    assert version == N_EXPERIENCES * N_DESCRIPTIONS
    page.get_by_label("Show a word").select_option("rolls")
    page.wait_for_selector("#tables .side table")
    _shot(page, "word-changes", "#learned-section")
    taught = time.monotonic() - started

    info = httpx.get(f"{server.url}/api/teach/learners/kid", timeout=30).json()
    assert info["n_descriptions"] == 120 and info["n_experiences"] == 40
    links = info["links"]
    for word in sorted(set(COLOR_WORDS.values())):
        assert links.get(word) == ["Color"], (word, links.get(word))
    assert set(links.get("rolls", ())) & set(EFFECT_NODES), links.get("rolls")
    # Instruct mode with the taught model: "rolls the ball" taps the ball.
    assert page.locator("#instruct").get_attribute("href") == "/?model=teach%3Akid"
    page.locator("#instruct").click()
    page.wait_for_function("() => document.getElementById('model').value === 'teach:kid'")
    r = httpx.post(f"{server.url}/api/models/teach:kid/instruct", timeout=30,
                   json={"objects": ["yellow small circle", "green1 big box"], "instruction": "rolls the ball"})
    assert r.status_code == 200, r.text
    assert (r.json()["best"]["action"], r.json()["best"]["object"]) == ("tap", "yellow small circle")

    # A restart: the learner, its descriptions and its model are still there.
    server.stop()
    server.start()
    again = httpx.get(f"{server.url}/api/teach/learners/kid", timeout=30).json()
    assert again["version"] == info["version"] and again["links"] == links and again["model"] == "teach:kid"
    assert "teach:kid" in [m["name"] for m in httpx.get(f"{server.url}/api/models", timeout=30).json()]

    # One description spoken through the fake microphone joins the newest experience.
    _, duration = microphone
    page.goto(f"{server.url}/teach?learner=kid", wait_until="load")
    page.wait_for_selector("#experience[data-id='40']")
    page.get_by_role("button", name="Say it instead").click()
    page.wait_for_function("() => document.getElementById('record').getAttribute('aria-pressed') === 'true'")
    page.wait_for_timeout(int((duration + 0.6) * 1000))
    page.get_by_role("button", name="Stop and send").click()
    page.wait_for_selector("#heard-box:not([hidden])", timeout=60000)
    page.wait_for_selector(f"body[data-version='{version + 1}']")
    _shot(page, "spoken", "#describe-section")
    spoken = [d for d in httpx.get(f"{server.url}/api/teach/learners/kid", timeout=30).json()["descriptions"]
              if d["source"] == "spoken"]
    assert len(spoken) == 1 and spoken[0]["experience_id"] == 40 and spoken[0]["has_audio"]
    assert len(spoken[0]["nbest"]) >= 2 and spoken[0]["text"] in [h[0] for h in spoken[0]["nbest"]]
    assert {"ball", "rolls"} <= set(spoken[0]["text"].split())
    # A phone: one column, nothing wider than the screen; and every text readable.
    page.set_viewport_size({"width": 390, "height": 900})
    assert page.evaluate("document.documentElement.scrollWidth") <= 390
    if SHOTS:
        page.screenshot(path=str(Path(SHOTS) / "teach-phone.png"))
    assert page.evaluate(LOW_CONTRAST) == []
    assert problems == []
    assert page.locator("#error").is_hidden(), page.locator("#error").text_content()
    page.close()
    print(f"taught 40 experiences x 3 descriptions through the page in {taught:.1f} s")


def test_undo_and_correct_through_the_page(server, browser):
    # A person's two descriptions of one clip; the second undone, the first corrected, all
    # by clicking: the page's list and the stored learner say the same.
    page = browser.new_page()
    problems: list[str] = []
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.goto(f"{server.url}/teach", wait_until="load")
    page.wait_for_function("() => !document.getElementById('next').textContent.startsWith('Loading')")
    if not page.get_by_label("Name").is_visible():  # closed once a learner exists (the test above)
        page.get_by_text("Start a new learner").click()
    page.get_by_label("Name").fill("fixer")
    page.get_by_role("button", name="Create").click()
    page.wait_for_function("() => document.getElementById('next').textContent.includes('Put one or more objects')")
    _act(page, "blue", "small", "circle", "tap", 1)
    _teach(page, "the robot taps the blue ball", 0)
    _teach(page, "the robot taps the ball and it flibbers", 1)
    assert "flibbers" in page.locator("#changes").inner_text()
    page.get_by_role("button", name="Undo the last description").click()
    page.wait_for_selector("body[data-shown='3']")
    assert page.locator("#descriptions li").count() == 1
    assert "flibbers" not in page.locator("#descriptions").inner_text()
    page.get_by_role("button", name='Correct "the robot taps the blue ball"').click()
    page.get_by_label("Corrected text").fill("the robot taps the blue ball and the ball rolls")
    page.get_by_role("button", name="Save").click()
    page.wait_for_selector("body[data-shown='4']")
    assert page.locator("#descriptions li").count() == 1
    assert "the ball rolls" in page.locator("#descriptions").inner_text()
    info = httpx.get(f"{server.url}/api/teach/learners/fixer", timeout=30).json()
    assert [d["text"] for d in info["descriptions"]] == ["the robot taps the blue ball and the ball rolls"]
    assert info["version"] == 4 and info["n_descriptions"] == 1
    assert problems == []
    assert page.locator("#error").is_hidden(), page.locator("#error").text_content()
    page.close()
