"""The page in a real browser: Debian's headless Chromium driven by Playwright.

``langboot serve`` runs for real (the embedded demo world, the real recognizer); the
microphone is Chromium's fake capture device playing a WAV that ``langboot speech say``
wrote, so the recording goes through getUserMedia, WebAudio and the WAV encoder of the
page exactly as a user's voice would. No console errors are allowed, and every control
must have an accessible name (from Chromium's own accessibility tree).
"""

from __future__ import annotations

import pytest

from tests.service.live import browser, server, set_table, spoken_instruction

pytestmark = pytest.mark.slow
__all__ = ["browser", "server", "spoken_instruction"]  # the fixtures (tests.service.live)

CONTROL_ROLES = {"button", "textbox", "combobox", "spinbutton", "checkbox", "radio", "slider", "listbox", "link"}


@pytest.fixture
def page(browser, server):
    page = browser.new_page()
    problems: list[str] = []
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("response", lambda r: problems.append(f"HTTP {r.status} {r.url}") if r.status >= 400 else None)
    page.goto(server, wait_until="load")
    page.wait_for_selector("body[data-ready=true]", timeout=30000)
    yield page
    assert problems == []
    assert page.locator("#error").is_hidden(), page.locator("#error").text_content()
    page.close()


def _unnamed_controls(page) -> tuple[list[dict], int]:
    """Controls without an accessible name in Chromium's accessibility tree, and the number checked."""
    cdp = page.context.new_cdp_session(page)
    nodes = cdp.send("Accessibility.getFullAXTree")["nodes"]
    controls = [n for n in nodes if not n.get("ignored") and n.get("role", {}).get("value") in CONTROL_ROLES]
    unnamed = [{"role": n["role"]["value"], "id": n.get("backendDOMNodeId")} for n in controls
               if not (n.get("name", {}).get("value") or "").strip()]
    return unnamed, len(controls)


def test_type_an_instruction_impossible_words_network_compare(page):
    set_table(page, [("yellow", "small", "circle"), ("green2", "small", "box"), ("blue", "big", "box")])
    page.get_by_label("Instruction").fill("the robot picks the ball please")
    page.get_by_role("button", name="Follow").click()
    page.wait_for_selector("#ranking tbody tr")
    rows = page.locator("#ranking tbody tr")
    assert rows.count() == 9
    first = rows.nth(0).locator("td")
    assert first.nth(1).text_content() == "grasp" and first.nth(2).text_content() == "1: yellow small circle"
    assert page.locator("#verdict").text_content().startswith("The robot will grasp the yellow small circle")
    assert page.locator("#oov-words").text_content() == "please"
    page.wait_for_function("() => document.getElementById('scene').alt.includes('The robot will grasp object 1')")
    assert page.evaluate("document.getElementById('scene').naturalWidth") > 0
    # The physics world (installed in CI): the camera's picture, then the executed action.
    assert page.locator("#scene").get_attribute("src").startswith("data:image/png")
    page.get_by_role("button", name="Do it in the physics world").click()
    page.wait_for_selector("#physics-result:not([hidden])", timeout=90000)
    page.wait_for_function("() => document.getElementById('animation').complete && "
                           "document.getElementById('animation').naturalWidth > 0")
    assert page.locator("#physics-verdict").text_content().startswith("The robot did grasp the yellow small circle")

    # Impossible in this context: a ball is asked for and only boxes are on the table.
    set_table(page, [("green2", "small", "box"), ("blue", "big", "box")])
    page.get_by_label("Instruction").fill("grasps the ball")
    page.get_by_role("button", name="Follow").click()
    page.wait_for_function("() => document.getElementById('verdict').textContent.startsWith('Impossible')")
    assert "Impossible here: nothing on this table fits" in page.locator("#verdict").text_content()

    # The word explorer: parents and the CPT heatmap.
    page.get_by_label("Word", exact=True).select_option("ball")
    page.get_by_role("button", name="Explore word").click()
    page.wait_for_selector("#word-detail:not([hidden])")
    assert page.locator("#word-parents").text_content() == "Shape"
    heads = page.locator("#heatmap thead th").all_text_contents()
    assert heads[1:] == ["Shape=circle", "Shape=box"]
    cells = page.locator("#heatmap tbody td").all_text_contents()
    assert len(cells) == 2 and float(cells[1]) == 0.0 and float(cells[0]) > 0.3

    # The network as SVG, and two models side by side.
    page.get_by_role("button", name="Show the network").click()
    page.wait_for_function("() => document.getElementById('network').complete && "
                           "document.getElementById('network').naturalWidth > 0")
    page.get_by_label("Second model").select_option("demo-no-affordances")
    page.get_by_role("button", name="Compare").click()
    page.wait_for_selector("#compare-result:not([hidden])")
    page.get_by_text("The arcs of both networks in one drawing").click()
    page.wait_for_function("() => document.getElementById('compare-graph').complete && "
                           "document.getElementById('compare-graph').naturalWidth > 0")
    assert page.locator("#compare-words tbody tr").count() >= 1
    assert "impossible" in page.locator("#side-first").text_content()

    unnamed, checked = _unnamed_controls(page)
    assert checked >= 15 and unnamed == []

    # Switching models: the page now asks the model without affordances.
    page.get_by_label("Model", exact=True).select_option("demo-no-affordances")
    page.wait_for_function("() => document.getElementById('model-description').textContent.includes('without')")
    with page.expect_response(lambda r: "/api/models/demo-no-affordances/instruct" in r.url) as answer:
        page.get_by_role("button", name="Follow").click()
    assert answer.value.json()["model"] == "demo-no-affordances"


def test_speak_through_the_microphone(page, spoken_instruction):
    _, duration = spoken_instruction
    set_table(page, [("yellow", "small", "circle"), ("green1", "medium", "box"), ("blue", "big", "box")])
    record = page.get_by_role("button", name="Record instruction")
    record.click()
    page.wait_for_function("() => document.getElementById('record').getAttribute('aria-pressed') === 'true'")
    page.wait_for_timeout(int((duration + 0.6) * 1000))
    page.get_by_role("button", name="Stop and send").click()
    page.wait_for_selector("#speech-result:not([hidden])", timeout=60000)
    heard = page.locator("#heard").text_content().split()
    assert {"small", "ball"} <= set(heard)
    assert page.locator("#nbest tbody tr").count() >= 2
    winner = page.locator("#winner").text_content()
    assert "ball" in winner.split()
    assert page.locator("#nbest tbody tr.best td").nth(1).text_content() == winner
    # The chosen action: the only ball on the table.
    page.wait_for_selector("#instruct-result:not([hidden])")
    assert page.locator("#verdict").text_content().startswith("The robot will")
    assert "yellow small circle" in page.locator("#verdict").text_content()
    assert page.get_by_label("Instruction").input_value() == winner


def test_page_lists_mapped_ignored_and_refused_words(page):
    set_table(page, [("yellow", "small", "circle"), ("blue", "big", "box")])
    page.get_by_label("Instruction").fill("please tap the red ball")
    page.get_by_role("button", name="Follow").click()
    page.wait_for_selector("#ranking tbody tr")
    assert page.locator("#mapped-words").text_content() == "tap \u2192 taps | tapped | tapping"
    assert page.locator("#oov-words").text_content() == "please red"
    assert page.locator("#suggested").text_content().startswith("(red: did you mean")
    assert page.locator("#verdict").text_content().startswith("The robot will tap the yellow small circle")
    page.get_by_label("Instruction").fill("flibber the wug")
    page.get_by_role("button", name="Follow").click()
    page.wait_for_function("() => document.getElementById('verdict').textContent.startsWith('Refused:')")
    assert page.locator("#oov-words").text_content() == "flibber wug"
    assert page.locator("#mapped-line").is_hidden() and page.locator("#physics-controls").is_hidden()


def _watch_voice(page) -> None:
    """Record every level the meter shows and every status the page says, while it runs."""
    page.evaluate("""() => {
      window.__levels = []; window.__statuses = [];
      const meter = document.getElementById('record-level');
      const status = document.getElementById('record-status');
      new MutationObserver(() => window.__statuses.push(status.textContent))
        .observe(status, { childList: true, characterData: true, subtree: true });
      const tick = () => { if (!meter.hidden) window.__levels.push(meter.value); requestAnimationFrame(tick); };
      tick();
    }""")


def test_recording_shows_the_level_and_the_status_and_streams(page, spoken_instruction):
    _, duration = spoken_instruction
    set_table(page, [("yellow", "small", "circle"), ("blue", "big", "box")])
    _watch_voice(page)
    streams = []
    page.on("websocket", lambda ws: streams.append(ws.url))
    page.get_by_role("button", name="Record instruction").click()
    page.wait_for_function("document.getElementById('record').getAttribute('aria-pressed') === 'true'")
    page.wait_for_selector("#record-level:not([hidden])")
    page.wait_for_timeout(int((duration + 0.8) * 1000))  # the whole utterance, however late capture starts
    page.get_by_role("button", name="Stop and send").click()
    page.wait_for_selector("#speech-result:not([hidden])", timeout=60000)
    levels = page.evaluate("window.__levels")
    statuses = page.evaluate("window.__statuses")
    # The meter moved with the voice: silence and speech both shown.
    assert len(levels) > 10 and max(levels) > 0.5 and max(levels) - min(levels) > 0.3
    assert any(s.startswith("Recording") for s in statuses)
    assert any(s.startswith(("Decoding", "Queued")) for s in statuses), statuses
    assert statuses[-1] == "Done."
    assert page.locator("#record-level").is_hidden()
    # Streamed over the WebSocket, not uploaded.
    assert [u.split("/api/")[1] for u in streams] == ["models/demo/speech/stream"]
    assert "ball" in page.locator("#winner").text_content().split()


def test_push_to_talk_on_the_space_bar(page, spoken_instruction):
    _, duration = spoken_instruction
    set_table(page, [("yellow", "small", "circle"), ("blue", "big", "box")])
    # In a text field the space bar types a space and records nothing.
    field = page.get_by_label("Instruction")
    field.fill("the")
    field.press("Space")
    assert field.input_value() == "the " and page.locator("#record").get_attribute("aria-pressed") == "false"
    page.locator("#record-status").evaluate("e => e.textContent = ''")
    # Elsewhere: held down, it records; released, it sends.
    page.locator("h1").click()
    page.keyboard.down("Space")
    page.wait_for_function("document.getElementById('record').getAttribute('aria-pressed') === 'true'")
    page.wait_for_timeout(int((duration + 0.8) * 1000))  # the whole utterance, however late capture starts
    assert page.locator("#record").get_attribute("aria-pressed") == "true"  # key repeats do not stop it
    page.keyboard.up("Space")
    page.wait_for_selector("#speech-result:not([hidden])", timeout=60000)
    assert page.locator("#record").get_attribute("aria-pressed") == "false"
    assert "ball" in page.locator("#winner").text_content().split()
