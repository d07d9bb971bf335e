"""The web service says which words it used, mapped and ignored, and refuses instructions that name nothing."""

from __future__ import annotations

from pathlib import Path

import pytest

TABLE = ["yellow small circle", "green2 small box", "blue big box"]
STATIC = Path(__file__).parents[2] / "src" / "langboot" / "service" / "static"


def _instruct(client, text):
    r = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": text})
    assert r.status_code == 200, r.text
    return r.json()


def test_mapped_and_ignored_words(client):
    from langboot.service import schemas as S

    body = _instruct(client, "please tap the red bäll")
    S.InstructResponse.model_validate(body)
    assert body["mapped"] == {"tap": ["taps", "tapped", "tapping"]}
    assert body["ignored"] == ["please", "red", "bäll"]
    assert set(body["suggestions"]) == {"red", "bäll"} and "ball" in body["suggestions"]["bäll"]
    assert body["refusal"] is None and body["best"]["action"] == "tap"


def test_no_content_word_is_refused(client):
    body = _instruct(client, "flibber the wug")
    assert body["impossible"] and body["choices"] == [] and body["best"] is None
    assert body["refusal"] == body["reason"] and "action, an object or an effect" in body["reason"]
    assert body["ignored"] == ["flibber", "wug"] and set(body["suggestions"]) == {"flibber", "wug"}


@pytest.mark.parametrize("text", ["grasp the small ball", "tap the small ball", "pick up the big box"])
def test_the_page_examples_are_understood(client, text):
    """The page's own example (and the old one) use words the model understands, and nothing is ignored."""
    if text != "grasp the small ball":
        assert text in (STATIC / "index.html").read_text(encoding="utf-8")
    body = _instruct(client, text)
    assert body["ignored"] == [] and body["refusal"] is None and not body["impossible"]
    verb = text.split()[0]
    assert body["best"]["action"] == {"grasp": "grasp", "tap": "tap", "pick": "grasp"}[verb]


def test_the_page_shows_mapped_and_ignored_words():
    html = (STATIC / "index.html").read_text(encoding="utf-8")
    js = (STATIC / "app.js").read_text(encoding="utf-8")
    for ident in ("mapped-words", "oov-words", "suggested"):
        assert f'id="{ident}"' in html and f'$("{ident}")' in js
    assert "result.ignored" in js and "result.suggestions" in js and "r.refusal" in js
