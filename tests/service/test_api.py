"""The JSON API: every endpoint, its numbers against the library, and its errors."""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from langboot.tasks import follow_instruction, rescore

TABLE = ["yellow small circle", "green2 small box", "blue big box"]
BOXES = ["green2 small box", "blue big box"]
SVG = "{http://www.w3.org/2000/svg}"


def error_of(response, status: int, code: str) -> dict:
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith("application/json")
    err = response.json()["error"]
    assert err["status"] == status and err["code"] == code and err["message"]
    return err


def wav_bytes(samples: np.ndarray, rate: int = 16000) -> bytes:
    import soundfile as sf

    buf = io.BytesIO()
    sf.write(buf, samples, rate, format="WAV", subtype="PCM_16")
    return buf.getvalue()


# -- service and models ----------------------------------------------------------------

def test_health_limits_and_models(client, registry):
    h = client.get("/api/health").json()
    assert h == {"status": "ok", "models": ["demo", "demo-no-affordances"], "speech": True, "physics": False,
                 "renderer": "svg"}
    limits = client.get("/api/limits").json()
    assert limits["max_objects"] == 20 and limits["max_instruction"] == 300 and limits["max_audio_seconds"] == 15
    models = client.get("/api/models").json()
    assert [m["name"] for m in models] == ["demo", "demo-no-affordances"]
    demo = registry["demo"].model
    assert models[0]["n_arcs"] == len(demo.structure_.arcs) and models[0]["n_examples"] == demo.n_examples_ == 600
    assert models[0]["with_affordances"] and not models[1]["with_affordances"]


def test_model_info(client, registry):
    info = client.get("/api/models/demo").json()
    schema = registry["demo"].model.schema_
    assert info["features"] == {n: list(schema[n].values) for n in ("Color", "Shape", "Size")}
    assert info["actions"] == ["grasp", "tap", "touch"]
    assert info["vocabulary"] == list(schema.word_names) and len(info["vocabulary"]) == 49


def test_unknown_model_and_route(client):
    err = error_of(client.get("/api/models/nope"), 404, "unknown_model")
    assert "'demo'" in err["message"]
    # A request can only name a served model: a path is just an unknown name.
    error_of(client.get("/api/models/..%2F..%2Fetc%2Fpasswd"), 404, "not_found")
    error_of(client.post("/api/models/..%2Fmodel.json/instruct", json={"objects": TABLE, "instruction": "x"}),
             404, "not_found")
    error_of(client.get("/api/nothing-here"), 404, "not_found")
    error_of(client.get("/api/models/demo/instruct"), 405, "method_not_allowed")


def test_openapi_and_docs_are_local(client):
    spec = client.get("/openapi.json").json()
    assert {"/api/models/{model}/instruct", "/api/models/{model}/speech", "/api/models/{model}/words/{word}",
            "/api/compare", "/api/models/{model}/network.svg"} <= set(spec["paths"])
    docs = client.get("/docs").text
    assert "/docs-assets/swagger-ui-bundle.js" in docs and "cdn" not in docs.lower()
    assert client.get("/docs-assets/swagger-ui-bundle.js").status_code == 200


def test_page_and_static_files(client):
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    for asset in ("/static/app.js", "/static/voice.js", "/static/style.css", "/static/recorder-worklet.js",
                  "/static/favicon.svg"):
        assert client.get(asset).status_code == 200, asset
    # Nothing from the internet: no absolute URLs in the page or its script.
    for text in (page.text, client.get("/static/app.js").text, client.get("/static/style.css").text):
        assert "http://" not in text and "https://" not in text


# -- typed instructions ----------------------------------------------------------------

def test_instruct_matches_the_library(client, registry):
    r = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": "the robot picks the ball"})
    assert r.status_code == 200
    body = r.json()
    lib = follow_instruction(registry["demo"].model, TABLE, "the robot picks the ball")
    assert body["words"] == list(lib.words) == ["the", "robot", "picks", "ball"]
    assert len(body["choices"]) == len(TABLE) * 3
    assert [(c["action"], c["object_index"]) for c in body["choices"]] == [
        (c.action, c.object_index) for c in lib.choices]
    assert [c["p"] for c in body["choices"]] == pytest.approx([c.probability for c in lib.choices], rel=1e-12)
    ps = [c["p"] for c in body["choices"]]
    assert ps == sorted(ps, reverse=True) and 0 < sum(ps) <= 1 + 1e-9
    assert [c["rank"] for c in body["choices"]] == list(range(1, 10))
    # "picks" is a grasp word and the ball is the only circle: the robot grasps it.
    assert body["best"] == body["choices"][0]
    assert body["best"]["action"] == "grasp" and body["best"]["object"] == "yellow small circle"
    assert not body["impossible"] and body["reason"] is None


def test_instruct_objects_as_mappings(client):
    as_text = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": "taps the box"}).json()
    mapped = [{"Color": "yellow", "Size": "small", "Shape": "circle"}, "green2 small box",
              {"Color": "blue", "Shape": "box", "Size": "big"}]
    as_map = client.post("/api/models/demo/instruct", json={"objects": mapped, "instruction": "taps the box"}).json()
    assert as_map["choices"] == as_text["choices"]


def test_out_of_vocabulary_words_are_reported(client):
    body = client.post("/api/models/demo/instruct",
                       json={"objects": TABLE, "instruction": "please grab the ball quickly"}).json()
    assert body["words"] == ["the", "ball"] and body["out_of_vocabulary"] == ["please", "grab", "quickly"]
    assert not body["impossible"]


def test_impossible_in_this_context(client, registry):
    # "ball": p(ball | box) = 0 in the learned CPT, and only boxes are on the table.
    cpt = registry["demo"].model.network_.cpt("ball")
    assert registry["demo"].model.structure_.parents_of("ball") == ("Shape",) and cpt[1, 1] == 0
    body = client.post("/api/models/demo/instruct", json={"objects": BOXES, "instruction": "grasps the ball"}).json()
    assert body["impossible"] and body["best"] is None
    assert body["verdict"] == "impossible here" and body["reason"].startswith("impossible here: nothing on this table")
    assert all(c["p"] == 0 for c in body["choices"])
    # The same words with a ball on the table are possible.
    assert not client.post("/api/models/demo/instruct",
                           json={"objects": TABLE, "instruction": "grasps the ball"}).json()["impossible"]


def test_contradictory_words_are_impossible(client, registry):
    # In this demo world balls never slide: the words have probability 0 under the model.
    body = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": "the ball slides"}).json()
    assert body["impossible"] and body["evidence_probability"] == 0
    assert body["verdict"] == "impossible" and "'slides'" in body["reason"] and " 0 of " in body["reason"]
    assert follow_instruction(registry["demo"].model, TABLE, "the ball slides").inconsistent


def test_no_known_word_is_impossible(client):
    body = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": "fetch coffee"}).json()
    assert body["impossible"] and body["choices"] == [] and body["words"] == []
    assert "vocabulary" in body["reason"]


# -- errors of the issue -----------------------------------------------------------------

def test_malformed_json(client):
    r = client.post("/api/models/demo/instruct", content=b'{"objects": [', headers={"content-type": "application/json"})
    error_of(r, 400, "malformed_json")


def test_wrong_content_type(client):
    body = json.dumps({"objects": TABLE, "instruction": "grasp"}).encode()
    error_of(client.post("/api/models/demo/instruct", content=body, headers={"content-type": "text/plain"}),
             415, "unsupported_media_type")
    error_of(client.post("/api/models/demo/instruct", content=body), 415, "unsupported_media_type")
    err = error_of(client.post("/api/models/demo/speech", json={"objects": TABLE}), 415, "unsupported_media_type")
    assert "multipart/form-data" in err["message"]


def test_unknown_object_value(client):
    r = client.post("/api/models/demo/instruct", json={"objects": ["yelow small circle"], "instruction": "grasp"})
    err = error_of(r, 422, "unknown_value")
    assert err["field"] == "objects[0]" and "did you mean 'yellow'" in err["message"]
    r = client.post("/api/models/demo/instruct",
                    json={"objects": [{"Color": "pink", "Shape": "box", "Size": "big"}], "instruction": "grasp"})
    assert "'pink'" in error_of(r, 422, "unknown_value")["message"]
    r = client.post("/api/models/demo/instruct", json={"objects": ["small circle"], "instruction": "grasp"})
    assert "Color" in error_of(r, 422, "invalid_object")["message"]


def test_empty_instruction(client):
    for text in ("", "   \n"):
        r = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": text})
        assert error_of(r, 422, "empty_instruction")["field"] == "instruction"
    r = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": "?!"})
    error_of(r, 422, "invalid_instruction")
    error_of(client.post("/api/models/demo/instruct", json={"objects": TABLE}), 422, "invalid_field")


def test_instruction_of_10000_characters(client):
    r = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": "grasp " * 1667})
    err = error_of(r, 422, "instruction_too_long")
    assert "10002 characters; the limit is 300" in err["message"]


def test_1000_objects(client):
    r = client.post("/api/models/demo/instruct", json={"objects": ["blue big box"] * 1000, "instruction": "grasp"})
    assert "1000 objects; at most 20" in error_of(r, 422, "too_many_objects")["message"]
    error_of(client.post("/api/models/demo/instruct", json={"objects": [], "instruction": "grasp"}), 422, "no_objects")


def test_50_mb_upload_is_refused_before_reading(client):
    big = b"\0" * (50 * 1024 * 1024)
    r = client.post("/api/models/demo/speech", files={"audio": ("big.wav", big, "audio/wav")},
                    data={"objects": json.dumps(TABLE)})
    assert "limit is 4194304 bytes" in error_of(r, 413, "request_too_large")["message"]
    # JSON bodies have a smaller limit.
    r = client.post("/api/models/demo/instruct", content=b" " * (100 * 1024), headers={"content-type":
                                                                                         "application/json"})
    error_of(r, 413, "request_too_large")


def test_streamed_body_without_length_is_cut_at_the_limit(client):
    def chunks():
        for _ in range(100):
            yield b" " * 1024

    r = client.post("/api/models/demo/instruct", content=chunks(), headers={"content-type": "application/json"})
    error_of(r, 413, "request_too_large")


def test_audio_that_is_not_audio(client):
    r = client.post("/api/models/demo/speech", files={"audio": ("x.wav", b"RIFF but not really", "audio/wav")},
                    data={"objects": json.dumps(TABLE)})
    err = error_of(r, 422, "bad_audio")
    assert "not readable WAV/FLAC" in err["message"] and "BytesIO" not in err["message"]
    r = client.post("/api/models/demo/speech", files={"audio": ("x.wav", b"", "audio/wav")},
                    data={"objects": json.dumps(TABLE)})
    assert "empty" in error_of(r, 422, "bad_audio")["message"]


def test_silent_recording(client, spoken_wav):
    r = client.post("/api/models/demo/speech", files={"audio": ("s.wav", wav_bytes(np.zeros(32000)), "audio/wav")},
                    data={"objects": json.dumps(TABLE)})
    assert "silent" in error_of(r, 422, "bad_audio")["message"]


def test_audio_too_long_is_refused_from_its_header(client):
    # 20 s at 8 kHz: the header says so; the limit is 15 s.
    r = client.post("/api/models/demo/speech",
                    files={"audio": ("l.wav", wav_bytes(0.1 * np.ones(160000), rate=8000), "audio/wav")},
                    data={"objects": json.dumps(TABLE)})
    assert "20.0 s of audio; the limit is 15 s" in error_of(r, 422, "audio_too_long")["message"]


def test_speech_form_errors(client, spoken_wav):
    audio = ("i.wav", spoken_wav.read_bytes(), "audio/wav")
    error_of(client.post("/api/models/demo/speech", files={"audio": audio}, data={"objects": "[oops"}),
             400, "malformed_json")
    error_of(client.post("/api/models/demo/speech", files={"audio": audio}, data={"objects": '{"a": 1}'}),
             422, "invalid_field")
    error_of(client.post("/api/models/demo/speech", files={"audio": audio}, data={"objects": '["pink box"]'}),
             422, "unknown_value")
    error_of(client.post("/api/models/demo/speech", files={"audio": audio}), 422, "invalid_field")


# -- speech ----------------------------------------------------------------------------

def test_speech_recognizes_rescores_and_follows(client, registry, spoken_wav):
    r = client.post("/api/models/demo/speech", files={"audio": ("i.wav", spoken_wav.read_bytes(), "audio/wav")},
                    data={"objects": json.dumps(TABLE)})
    assert r.status_code == 200, r.text
    body = r.json()
    rec = body["recognition"]
    assert 2.0 < rec["duration"] < 3.0 and "ball" in rec["words"] and "small" in rec["words"]
    nbest = [(h["words"], h["p"]) for h in rec["nbest"]]
    assert 1 < len(nbest) <= 10 and sum(p for _, p in nbest) == pytest.approx(1.0)
    # Eq. 3 by the library on the same N-best list and table.
    lib = rescore(registry["demo"].model, TABLE, nbest)
    assert [h["score"] for h in body["rescored"]] == pytest.approx([h.score for h in lib.hypotheses], rel=1e-12)
    for h in body["rescored"]:
        assert h["score"] == pytest.approx(sum(h["per_object"]) * h["asr_p"], rel=1e-12)
    assert sum(h["p_context"] for h in body["rescored"]) == pytest.approx(1.0)
    best = max(body["rescored"], key=lambda h: h["score"])
    assert body["winner"] == best["words"] == lib.best.hypothesis.text
    assert body["changed_by_context"] == (body["winner"] != nbest[0][0])
    # Added fields: each candidate's verdict on this table, and the highest score whatever the verdict.
    assert [h["verdict"] for h in body["rescored"]] == [h.verdict for h in lib.hypotheses]
    assert body["best_by_score"] == lib.best_by_score.hypothesis.text
    # The chosen action is instruction following on the winner.
    follow = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": body["winner"]}).json()
    assert body["instruction"] == follow
    assert body["instruction"]["best"]["object"] == "yellow small circle"


# -- the table ---------------------------------------------------------------------------

def test_random_scene_is_seeded(client, registry):
    a = client.get("/api/models/demo/random-scene?n=7&seed=42").json()
    assert a == client.get("/api/models/demo/random-scene?n=7&seed=42").json()
    assert a["seed"] == 42 and len(a["objects"]) == 7
    assert len({o["name"] for o in a["objects"]}) == 7  # distinct objects
    values = registry["demo"].feature_values
    for o in a["objects"]:
        assert all(o["features"][f] in values[f] for f in values)
        assert o["name"] == f"{o['features']['Color']} {o['features']['Size']} {o['features']['Shape']}"
    drawn = client.get("/api/models/demo/random-scene?n=2").json()
    assert drawn == client.get(f"/api/models/demo/random-scene?n=2&seed={drawn['seed']}").json()
    error_of(client.get("/api/models/demo/random-scene?n=13"), 422, "too_many_objects")
    error_of(client.get("/api/models/demo/random-scene?n=0"), 422, "invalid_field")


def test_scene_svg(client):
    r = client.post("/api/models/demo/scene", json={"objects": TABLE, "highlight": 0, "action": "grasp"})
    body = r.json()
    assert body["renderer"] == "svg" and body["media_type"] == "image/svg+xml"
    assert body["alt"].startswith("A table with 3 objects") and "grasp object 1 (yellow small circle)" in body["alt"]
    import base64

    svg = ET.fromstring(base64.b64decode(body["image"].split(",", 1)[1]))
    groups = svg.findall(f"{SVG}g")
    assert len(groups) == 3 and [g.get("class") for g in groups] == ["chosen", None, None]
    assert len(groups[0].findall(f"{SVG}circle")) == 2 and groups[2].find(f"{SVG}rect") is not None
    # Big objects are drawn bigger than small ones.
    small = float(groups[1].find(f"{SVG}rect").get("width"))
    big = float(groups[2].find(f"{SVG}rect").get("width"))
    assert big > small
    error_of(client.post("/api/models/demo/scene", json={"objects": TABLE, "highlight": 3}), 422, "invalid_field")
    error_of(client.post("/api/models/demo/scene", json={"objects": TABLE, "highlight": 0, "action": "kick"}),
             422, "unknown_value")
    error_of(client.post("/api/models/demo/scene", json={"objects": TABLE, "colour": "red"}), 422, "invalid_field")


# -- what words mean -----------------------------------------------------------------------

def test_words_and_word_cpt(client, registry):
    model = registry["demo"].model
    words = client.get("/api/models/demo/words").json()
    assert [w["word"] for w in words] == list(model.vocabulary)
    assert all(tuple(w["parents"]) == model.structure_.parents_of(w["word"]) for w in words)
    # The word with the most parents: its heatmap is its CPT, row-major.
    word = max(model.vocabulary, key=lambda w: len(model.structure_.parents_of(w)))
    info = client.get(f"/api/models/demo/words/{word}").json()
    parents = model.structure_.parents_of(word)
    assert len(parents) >= 2 and info["parents"] == list(parents)
    cpt = model.network_.cpt(word)
    want = np.where(cpt.sum(-1) > 0, cpt[..., 1], np.nan).reshape(-1, cpt.shape[-2])
    got = np.array([[np.nan if v is None else v for v in row] for row in info["matrix"]])
    np.testing.assert_allclose(got, want, equal_nan=True)
    assert len(info["rows"]) == want.shape[0] and info["columns"] == list(model.schema_[parents[-1]].values)
    assert info["usage"] == pytest.approx(float(model.engine.query((), {word: 1}).evidence_probability[0]))
    ball = client.get("/api/models/demo/words/ball").json()
    assert ball["parents"] == ["Shape"] and ball["columns"] == ["circle", "box"] and ball["matrix"][0][1] == 0
    err = error_of(client.get("/api/models/demo/words/bal"), 404, "unknown_word")
    assert "did you mean 'ball'" in err["message"]
    error_of(client.get("/api/models/demo/words/Action"), 404, "unknown_word")


def test_network_svg(client, registry):
    r = client.get("/api/models/demo/network.svg")
    assert r.status_code == 200 and r.headers["content-type"].startswith("image/svg+xml")
    svg = ET.fromstring(r.content)
    titles = {t.text for t in svg.iter(f"{SVG}title")}
    model = registry["demo"].model
    assert set(model.schema_.names) <= titles
    assert {f"{p}&#45;&gt;{c}" for p, c in model.structure_.arcs} <= titles or \
        {f"{p}->{c}" for p, c in model.structure_.arcs} <= titles
    assert client.get("/api/models/demo/network.svg").content == r.content  # drawn once, cached


def test_compare_two_models(client, registry):
    body = client.get("/api/compare?first=demo&second=demo-no-affordances").json()
    a, b = registry["demo"].model.structure_, registry["demo-no-affordances"].model.structure_
    assert {tuple(x) for x in body["arcs_both"]} == set(a.arcs) & set(b.arcs)
    assert {tuple(x) for x in body["arcs_only_first"]} == set(a.arcs) - set(b.arcs)
    assert {tuple(x) for x in body["arcs_only_second"]} == set(b.arcs) - set(a.arcs)
    # Without affordances, words have at most one parent.
    assert all(len(w["second"]) <= 1 for w in body["words"])
    assert any(not w["same"] for w in body["words"])
    svg = client.get("/api/compare.svg?first=demo&second=demo-no-affordances")
    assert svg.status_code == 200 and ET.fromstring(svg.content).tag == f"{SVG}svg"
    error_of(client.get("/api/compare?first=demo&second=zz"), 404, "unknown_model")
    error_of(client.get("/api/compare?first=demo"), 422, "invalid_field")


def test_recordings_beyond_the_queue_limit_are_refused(registry, spoken_wav):
    import asyncio

    import httpx

    from langboot.service import ServiceLimits, create_app

    app = create_app(registry, limits=ServiceLimits(max_pending_audio=1))

    async def send_three():
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://test") as c:
            def one():
                return c.post("/api/models/demo/speech",
                              files={"audio": ("i.wav", spoken_wav.read_bytes(), "audio/wav")},
                              data={"objects": json.dumps(TABLE)})
            return await asyncio.gather(one(), one(), one())

    try:
        responses = asyncio.run(send_three())
    finally:
        app.state.service.recognition.close()
    statuses = sorted(r.status_code for r in responses)
    assert statuses[0] == 200 and 503 in statuses
    busy = next(r for r in responses if r.status_code == 503)
    assert busy.headers["retry-after"] == "5" and busy.json()["error"]["code"] == "busy"


def test_a_dead_recognizer_worker_is_replaced(registry, spoken_wav):
    import os
    import signal

    from fastapi.testclient import TestClient

    from langboot.service import create_app

    app = create_app(registry)
    files = {"audio": ("i.wav", spoken_wav.read_bytes(), "audio/wav")}
    with TestClient(app) as c:
        first = c.post("/api/models/demo/speech", files=files, data={"objects": json.dumps(TABLE)})
        assert first.status_code == 200
        for pid in app.state.service.recognition.worker_pids():
            os.kill(pid, signal.SIGKILL)
        dead = c.post("/api/models/demo/speech", files=files, data={"objects": json.dumps(TABLE)})
        assert error_of(dead, 503, "tool_unavailable")["message"].startswith("the recognizer's worker process died")
        again = c.post("/api/models/demo/speech", files=files, data={"objects": json.dumps(TABLE)})
        assert again.status_code == 200 and again.json()["winner"] == first.json()["winner"]


# -- what keeps typed instructions quick under load ------------------------------------

def test_every_typed_answer_is_an_instruct_response(client):
    """The endpoint serializes plain values: each answer has exactly the documented fields and types."""
    from langboot.service import schemas as S

    for objects, text in ((TABLE, "the robot picks the ball"), (BOXES, "grasps the ball"),
                          (TABLE, "the ball slides"), (TABLE, "fetch coffee"), (TABLE, "taps the box")):
        body = client.post("/api/models/demo/instruct", json={"objects": objects, "instruction": text}).json()
        assert S.InstructResponse.model_validate(body).model_dump(mode="json") == body


def test_typed_instructions_need_no_worker_thread(client, monkeypatch):
    """The content-type check and the inference run on the event loop: no thread hand-off
    per request (FastAPI runs a plain-def dependency in its thread pool)."""
    import fastapi.dependencies.utils as fdu
    import fastapi.routing as fr

    def no_thread(*args, **kwargs):
        raise AssertionError("a typed instruction went to the thread pool")

    monkeypatch.setattr(fdu, "run_in_threadpool", no_thread)
    monkeypatch.setattr(fr, "run_in_threadpool", no_thread)
    r = client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": "taps the box"})
    assert r.status_code == 200 and r.json()["best"]["action"] == "tap"
    error_of(client.post("/api/models/demo/instruct", content=b"{}", headers={"content-type": "text/plain"}),
             415, "unsupported_media_type")


def test_parsed_object_names_are_remembered_within_a_bound(registry, monkeypatch):
    from langboot.service import state as service_app
    from langboot.service.limits import ServiceLimits

    monkeypatch.setattr(service_app, "_MAX_PARSED_OBJECTS", 2)
    service = service_app.Service(registry, ServiceLimits(), None, None)
    demo = registry["demo"]
    first = service.objects(demo, TABLE[:1])
    assert service.objects(demo, TABLE[:1])[0] is first[0]  # the same object, parsed once
    with pytest.raises(service_app.ApiError, match="unknown_value|yelow"):
        service.objects(demo, ["yelow small circle"])
    assert ("demo", "yelow small circle") not in service._parsed  # a failure is not remembered
    for _ in range(3):
        service.objects(demo, TABLE)
        assert len(service._parsed) <= 2
    assert [str(o) for o in service.objects(demo, TABLE)] == TABLE


def test_recognizer_workers_run_at_the_lowest_priority(client, spoken_wav):
    """Recognition yields the processor to typed instructions (nice 19)."""
    import os

    files = {"audio": ("i.wav", spoken_wav.read_bytes(), "audio/wav")}
    assert client.post("/api/models/demo/speech", files=files, data={"objects": json.dumps(TABLE)}).status_code == 200
    pids = client.app.state.service.recognition.worker_pids()
    assert pids
    assert {os.getpriority(os.PRIO_PROCESS, pid) for pid in pids} == {19}
