"""``.../speech/stream``: a recording sent while it is made (a WebSocket), and what it refuses.

Real espeak-ng speech and the real pocketsphinx recognizer in its worker process.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from langboot.speech.audio import load_audio, to_pcm16

TABLE = ["yellow small circle", "green1 medium box", "blue big box"]
URL = "/api/models/demo/speech/stream"


@pytest.fixture(scope="module")
def app(registry):
    from fastapi.testclient import TestClient

    from langboot.service import ServiceLimits, create_app

    app = create_app(registry, limits=ServiceLimits(max_audio_seconds=6.0))
    with TestClient(app) as client:
        yield client


def _stream(client, pcm: bytes, *, start: dict | None = None, block: int = 3200) -> list[dict]:
    """Send ``pcm`` in blocks, then stop: every message the server sent, in order."""
    with client.websocket_connect(URL) as ws:
        ws.send_text(json.dumps(start or {"objects": TABLE, "sample_rate": 16000}))
        first = ws.receive_json()
        if first["type"] == "error":
            return [first]
        for i in range(0, len(pcm), block):
            ws.send_bytes(pcm[i:i + block])
        ws.send_text(json.dumps({"type": "stop"}))
        messages = []
        while not messages or messages[-1]["type"] not in ("result", "error"):
            messages.append(ws.receive_json())
        return messages


def _pcm(path) -> bytes:
    """The 16-bit samples of a 16 kHz WAV, as they are in the file (what the page streams)."""
    import soundfile as sf

    samples, rate = sf.read(str(path), dtype="int16")
    assert rate == 16000
    return samples.astype("<i2").tobytes()


def test_a_stream_gives_the_answer_of_an_upload_of_the_same_samples(app, spoken_wav):
    messages = _stream(app, _pcm(spoken_wav))
    assert [m["status"] for m in messages if m["type"] == "status"][-1] == "decoding"
    result = messages[-1]
    assert result["type"] == "result"
    assert set(result["timings"]) >= {"flush", "queue", "finish", "rescore", "stop_to_decoded"}
    upload = app.post("/api/models/demo/speech", files={"audio": ("i.wav", spoken_wav.read_bytes(), "audio/wav")},
                      data={"objects": json.dumps(TABLE)})
    assert upload.status_code == 200
    assert result["result"] == upload.json()
    assert "ball" in result["result"]["winner"].split()
    assert result["result"]["instruction"]["best"]["object"] == "yellow small circle"


def test_blocks_of_any_size_give_the_same_answer(app, spoken_wav):
    pcm = _pcm(spoken_wav)
    answers = [_stream(app, pcm, block=b)[-1]["result"] for b in (1001, 32000)]  # odd sizes split samples
    assert answers[0] == answers[1]


@pytest.mark.parametrize(("start", "status", "code"), [
    ({"objects": TABLE, "sample_rate": 48000}, 422, "bad_audio"),
    ({"objects": TABLE, "sample_rate": True}, 422, "bad_audio"),
    ({"objects": TABLE}, 422, "bad_audio"),
    ({"objects": ["pink box"], "sample_rate": 16000}, 422, "unknown_value"),
    ({"objects": [], "sample_rate": 16000}, 422, "no_objects"),
    ({"objects": "yellow small circle", "sample_rate": 16000}, 422, "invalid_field"),
    (["not", "an", "object"], 422, "invalid_field"),
])
def test_a_bad_start_is_a_clear_error(app, start, status, code):
    with app.websocket_connect(URL) as ws:
        ws.send_text(json.dumps(start))
        error = ws.receive_json()["error"]
        assert (error["status"], error["code"]) == (status, code)
        closed = ws.receive()
    assert closed["type"] == "websocket.close" and closed["code"] == 4000 + status


def test_an_unknown_model_and_a_start_that_is_not_json(app):
    with app.websocket_connect("/api/models/nope/speech/stream") as ws:
        ws.send_text(json.dumps({"objects": TABLE, "sample_rate": 16000}))
        assert ws.receive_json()["error"]["code"] == "unknown_model"
    with app.websocket_connect(URL) as ws:
        ws.send_text("{oops")
        assert ws.receive_json()["error"]["code"] == "malformed_json"
    with app.websocket_connect(URL) as ws:
        ws.send_bytes(b"\0\0")
        assert ws.receive_json()["error"]["code"] == "bad_message"


def test_silent_short_and_long_streams_are_refused(app):
    silent = _stream(app, to_pcm16(np.zeros(32000)))[-1]["error"]
    assert silent["status"] == 422 and "silent" in silent["message"]
    short = _stream(app, to_pcm16(0.1 * np.ones(800)))[-1]["error"]
    assert short["status"] == 422 and "at least 0.1 s" in short["message"]
    # 7 s of audio against a limit of 6 s: refused when the block passes it.
    with app.websocket_connect(URL) as ws:
        ws.send_text(json.dumps({"objects": TABLE, "sample_rate": 16000}))
        assert ws.receive_json()["type"] == "ready"
        rng = np.random.default_rng(0)
        error = None
        for _ in range(7):
            ws.send_bytes(to_pcm16(0.05 * rng.standard_normal(16000)))
        error = ws.receive_json()["error"]
    assert (error["status"], error["code"]) == (422, "audio_too_long")


def test_a_block_over_the_limit_and_an_unknown_message(app):
    with app.websocket_connect(URL) as ws:
        ws.send_text(json.dumps({"objects": TABLE, "sample_rate": 16000}))
        assert ws.receive_json()["type"] == "ready"
        ws.send_bytes(b"\0" * (64 * 1024 + 2))
        assert ws.receive_json()["error"]["status"] == 413
    with app.websocket_connect(URL) as ws:
        ws.send_text(json.dumps({"objects": TABLE, "sample_rate": 16000}))
        assert ws.receive_json()["type"] == "ready"
        ws.send_text("hello")
        assert ws.receive_json()["error"]["code"] == "bad_message"


def test_a_client_that_goes_away_frees_its_place(app, spoken_wav):
    service = app.app.state.service
    with app.websocket_connect(URL) as ws:
        ws.send_text(json.dumps({"objects": TABLE, "sample_rate": 16000}))
        assert ws.receive_json()["type"] == "ready"
        ws.send_bytes(to_pcm16(load_audio(spoken_wav))[:16000])
    # The server saw the close and cancelled the utterance; the next stream works.
    assert _stream(app, to_pcm16(load_audio(spoken_wav)))[-1]["type"] == "result"
    assert service.pending_audio == 0


def test_a_raw_wav_body_to_the_upload_is_415(app, spoken_wav):
    r = app.post("/api/models/demo/speech", content=spoken_wav.read_bytes(), headers={"content-type": "audio/wav"})
    assert r.status_code == 415 and r.json()["error"]["code"] == "unsupported_media_type"
