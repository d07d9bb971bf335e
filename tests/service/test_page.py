"""The page a newcomer meets, in Debian's headless Chromium (Playwright): the API docs
render, every probability and the voice path are explained, stale answers are marked
and cannot be acted on, a phone gets one column, and axe-core finds no contrast or other
serious problem.

The servers are real ``langboot serve`` processes (the one of ``test_browser``, and one
with ``--scene svg``: no physics world); the spoken answer is the real speech endpoint's
JSON for an espeak-ng recording, shown through ``window.langboot.showSpokenResult``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import httpx
import pytest

from tests.helpers import IN_CI
from tests.service.live import browser, server, serving, set_table, spoken_instruction

pytestmark = pytest.mark.slow
__all__ = ["browser", "server", "spoken_instruction"]  # the fixtures (tests.service.live)

#: axe-core, installed by `make install` (npm) into the virtual environment.
AXE = Path(sys.executable).parent.parent / "node_modules" / "axe-core" / "axe.min.js"
#: axe-core's rules that must pass, besides every rule of serious or critical impact.
AXE_RULES = ("color-contrast", "label", "button-name", "image-alt", "document-title", "html-has-lang",
             "landmark-one-main", "region", "list", "listitem")


def _axe_source() -> str:
    if not AXE.is_file():
        msg = f"axe-core is not installed at {AXE} (make install runs npm install axe-core@^4)"
        if IN_CI:
            pytest.fail(msg)
        pytest.skip(msg)
    return AXE.read_text()


def _axe_problems(page) -> list[str]:
    """axe-core's violations on the page as it is: every rule of AXE_RULES, and anything serious."""
    page.evaluate(_axe_source())  # evaluated, not a <script> tag: the page's CSP allows no inline script
    result = page.evaluate("axe.run(document, {resultTypes: ['violations']})")
    return [f"{v['id']} ({v['impact']}): {v['help']}: " + "; ".join(n["target"][0] for n in v["nodes"][:4])
            for v in result["violations"] if v["id"] in AXE_RULES or v["impact"] in ("serious", "critical")]


@pytest.fixture(scope="module")
def svg_server(web_extra, tmp_path_factory):
    """``langboot serve --scene svg --access-log``: a server without the physics world, logging requests."""
    log = tmp_path_factory.mktemp("serve-svg") / "serve.log"
    with serving(["--scene", "svg", "--seed", "1", "--access-log"], log) as url:
        yield url, log


def _open(browser, url: str, *, width: int = 1280, height: int = 900):
    page = browser.new_page()
    page.set_viewport_size({"width": width, "height": height})
    problems: list[str] = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("response", lambda r: problems.append(f"HTTP {r.status} {r.url}") if r.status >= 400 else None)
    page.goto(url, wait_until="load")
    return page, problems


def _ready(browser, url: str, **kw):
    page, problems = _open(browser, url, **kw)
    page.wait_for_selector("body[data-ready=true]", timeout=30000)
    return page, problems


def _follow(page, text: str) -> None:
    page.get_by_label("Instruction").fill(text)
    with page.expect_response(lambda r: r.url.endswith("/instruct")):
        page.get_by_role("button", name="Follow").click()
    # The answer for this instruction is on screen and announced.
    page.wait_for_function("""text => { const r = window.langboot.state.result;
        return r !== null && r.instruction === text && !window.langboot.state.stale &&
          document.getElementById('announce').textContent === document.getElementById('verdict').textContent; }""",
                           arg=text)


def test_api_docs_render_the_operations(browser, server):
    """Swagger UI 5 reads FastAPI's OpenAPI 3.1: the operations are on the page (4.x said 'Unable to render')."""
    page, problems = _open(browser, f"{server}/docs")
    page.wait_for_selector(".opblock", timeout=30000)
    text = page.locator("#swagger-ui").inner_text()
    assert "Unable to render" not in text
    for path in ("/api/health", "/api/models/{model}/instruct", "/api/models/{model}/speech",
                 "/api/models/{model}/examples", "/api/compare"):
        assert page.locator(".opblock-summary-path", has_text=path).count() >= 1, path
    assert page.locator(".opblock").count() >= 12
    assert problems == []  # nothing refused by the Content-Security-Policy, no script error
    page.close()


def test_typed_result_explained_then_stale(browser, server):
    page, problems = _ready(browser, server)
    set_table(page, [("yellow", "small", "circle"), ("green2", "small", "box"), ("blue", "big", "box")])
    # Examples for this table, each made of words of the vocabulary.
    page.wait_for_selector("#examples button")
    vocabulary = set(page.locator("#vocabulary").text_content().split())
    examples = page.locator("#examples button").all_text_contents()
    assert examples and all(set(e.split()) <= vocabulary for e in examples)
    assert page.locator("#vocabulary-size").text_content() == str(len(vocabulary))
    page.locator("#examples button").first.click()
    page.wait_for_function("() => document.getElementById('announce').textContent.startsWith('The robot will')")
    assert page.get_by_label("Instruction").input_value() == examples[0]

    _follow(page, "the robot picks the ball please")
    explain = page.locator("#explain").text_content()
    assert explain.startswith("Of all actions on these objects, this is the most likely: ")
    assert "3 actions \u00d7 24 kinds = 72 pairs" in explain
    shares = [float(t.rstrip("%")) for t in page.locator("#ranking tbody td:nth-child(4)").all_text_contents()]
    assert abs(sum(shares) - 100) <= len(shares)  # rounded percentages of the table's pairs
    assert page.locator("#oov-words").text_content() == "please"
    assert page.locator("#announce").text_content() == page.locator("#verdict").text_content()
    execute = page.get_by_role("button", name="Do it in the physics world")
    assert execute.is_visible() and execute.is_enabled()

    # The table changes: the answer is marked out of date and "Do it" cannot act on it.
    page.get_by_label("Colour").select_option("blue")
    page.get_by_label("Size").select_option("small")
    page.get_by_label("Shape").select_option("circle")
    page.get_by_role("button", name="Add object").click()
    page.wait_for_selector("#stale-note:not([hidden])")
    assert page.locator("#stale-note").is_visible() and not execute.is_visible()
    assert "stale" in page.locator("#instruct-result").get_attribute("class")
    page.wait_for_function("() => document.getElementById('announce').textContent.includes('out of date')")
    # Following again clears the mark; editing the instruction sets it again.
    _follow(page, "the robot picks the ball")
    assert page.locator("#stale-note").is_hidden() and execute.is_visible() and execute.is_enabled()
    page.get_by_label("Instruction").press_sequentially(" now")
    assert page.locator("#stale-note").is_visible() and not execute.is_visible()

    # An impossible verdict: no "Do it" (the [hidden] attribute wins over .row's display).
    set_table(page, [("green2", "small", "box"), ("blue", "big", "box")])
    _follow(page, "grasps the ball")
    assert page.locator("#verdict").text_content().startswith("Impossible")
    assert not execute.is_visible()
    assert page.locator("#explain li").first.text_content().startswith(("Every (action, object) pair on this table",
                                                                      "Some pairs on this table"))
    assert problems == [] and page.locator("#error").is_hidden()
    page.close()


def test_no_physics_no_do_it_button(browser, svg_server):
    """--scene svg: no physics world, so no button whose click could only give a 503."""
    svg_server, log = svg_server
    page, problems = _ready(browser, svg_server)
    assert httpx.get(f"{svg_server}/api/health").json()["physics"] is False
    set_table(page, [("yellow", "small", "circle"), ("blue", "big", "box")])
    _follow(page, "the robot picks the ball")
    assert page.locator("#verdict").text_content().startswith("The robot will grasp")
    assert not page.get_by_role("button", name="Do it in the physics world").is_visible()
    assert page.locator("#scene").get_attribute("src").startswith("data:image/svg+xml")
    assert problems == []
    page.close()
    # --access-log: one line per request, the instruction's words never in it.
    line = re.compile(r'\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d+ 127\.0\.0\.1 "(GET|POST) (\S+)" (\d{3}) \d+ \d+\.\dms')
    lines = [m.groups() for m in map(line.fullmatch, log.read_text().splitlines()) if m]
    assert ("GET", "/", "200") in lines and ("GET", "/static/app.js", "200") in lines
    assert ("POST", "/api/models/demo/instruct", "200") in lines
    lines = [line for line in log.read_text().splitlines() if '" ' in line]
    assert any('"POST /api/models/demo/instruct" 200 ' in line for line in lines)
    assert any('"GET /static/app.js" 200 ' in line for line in lines)
    assert not any("picks" in line for line in lines)


def test_spoken_result_explained(browser, server, spoken_instruction):
    """The speech endpoint's real answer for a recording, shown by the function the voice module calls."""
    wav, _ = spoken_instruction
    objects = ["yellow small circle", "green1 medium box", "blue big box"]
    with open(wav, "rb") as f:
        answer = httpx.post(f"{server}/api/models/demo/speech", files={"audio": ("i.wav", f, "audio/wav")},
                            data={"objects": __import__("json").dumps(objects)}, timeout=60).json()
    page, problems = _ready(browser, server)
    set_table(page, [("yellow", "small", "circle"), ("green1", "medium", "box"), ("blue", "big", "box")])
    page.evaluate("json => window.langboot.showSpokenResult(json)", answer)
    page.wait_for_selector("#speech-result:not([hidden])")
    steps = page.locator("#voice-steps li").all_text_contents()
    heard = " ".join(answer["recognition"]["words"])
    assert steps[0].startswith(f"Heard: \u201c{heard}\u201d") and "1-best" in steps[0]
    assert "N-best list" in steps[1] and answer["rescored"][0]["words"] in steps[1]
    assert f"\u201c{answer['winner']}\u201d" in steps[2]
    first = answer["rescored"][0]["words"]
    assert ("not the recognizer's first" in steps[2]) == (answer["winner"] != first)
    assert page.locator("#verdict").text_content().startswith("The robot will")
    assert page.locator("#explain").text_content().startswith("Of all actions on these objects")
    assert problems == []
    page.close()


@pytest.mark.parametrize("width", [390, 1280])
def test_layout_and_accessibility(browser, server, width):
    """One column and nothing wider than a 390 px phone; axe-core finds no contrast or serious problem."""
    page, problems = _ready(browser, server, width=width, height=800)
    set_table(page, [("yellow", "small", "circle"), ("green2", "small", "box"), ("blue", "big", "box"),
                      ("green1", "medium", "circle")])
    _follow(page, "the robot taps the ball please")
    page.get_by_label("Word", exact=True).select_option("ball")
    page.get_by_role("button", name="Explore word").click()
    page.wait_for_selector("#word-detail:not([hidden])")
    assert page.evaluate("document.documentElement.scrollWidth") <= width
    lefts = page.evaluate("[...document.querySelectorAll('main > section')].map(s => s.getBoundingClientRect().left)")
    if width < 600:
        assert len(set(lefts)) == 1  # one column
    assert page.locator("#announce").get_attribute("aria-live") == "polite"
    assert _axe_problems(page) == []
    # The impossible verdict's colours too.
    _follow(page, "grasps the big yellow box")
    assert _axe_problems(page) == []
    assert problems == []
    page.close()
