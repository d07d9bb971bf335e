"""The service's hardening: security headers on every response, no server paths in any
answer, 415 for a body of a type no endpoint takes, the access log, the docs page."""

from __future__ import annotations

import json
import logging
import re
from html.parser import HTMLParser

import pytest

from tests.helpers import require_shared
from tests.service.test_api import TABLE, error_of

HEADERS = {
    "content-security-policy": None,
    "x-content-type-options": "nosniff",
    "referrer-policy": "no-referrer",
    "x-frame-options": "DENY",
}


def _secured(response) -> None:
    for name, value in HEADERS.items():
        assert name in response.headers, f"{response.request.method} {response.request.url}: no {name}"
        if value is not None:
            assert response.headers[name] == value
    csp = dict(part.strip().split(" ", 1) for part in response.headers["content-security-policy"].split(";"))
    assert csp["script-src"] == "'self'" and csp["frame-ancestors"] == "'none'" and csp["object-src"] == "'none'"
    assert "unsafe-inline" not in response.headers["content-security-policy"]


@pytest.fixture(scope="module")
def failing_client(registry, tmp_path_factory):
    """An app with one more route that fails as a bug would, naming a file of the server."""
    from fastapi.testclient import TestClient

    from langboot.service import create_app

    secret = tmp_path_factory.mktemp("server-side") / "models" / "labeled.json"
    app = create_app(registry)

    @app.get("/api/fail")
    def fail() -> None:
        raise FileNotFoundError(f"[Errno 2] No such file or directory: '{secret}'")

    with TestClient(app, raise_server_exceptions=False) as c:
        yield c, secret


def test_security_headers_on_every_kind_of_response(client, failing_client):
    failing, _ = failing_client
    responses = [
        client.get("/"), client.get("/static/app.js"), client.get("/static/style.css"), client.get("/docs"),
        client.get("/docs-assets/swagger-ui.css"), client.get("/openapi.json"), client.get("/api/health"),
        client.get("/api/models/demo"), client.get("/api/models/demo/network.svg"),
        client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": "grasp the ball"}),
        client.get("/no/such/page"),  # 404 from the routing
        client.get("/static/no-such-file.js"),  # 404 from the static files
        client.delete("/api/health"),  # 405
        client.post("/api/models/demo/instruct", content=b" " * (100 * 1024),
                    headers={"content-type": "application/json"}),  # 413 from the middleware
        client.post("/api/models/demo/instruct", content=b"{}", headers={"content-type": "text/plain"}),  # 415
        client.post("/api/models/demo/instruct", json={"objects": [], "instruction": "x"}),  # 422
        failing.get("/api/fail"),  # 500: a bug, answered by the outermost error handler
    ]
    statuses = [r.status_code for r in responses]
    assert statuses[:10] == [200] * 10 and statuses[10:] == [404, 404, 405, 413, 415, 422, 500]
    for r in responses:
        _secured(r)


def test_raw_audio_body_is_415_not_413(client, spoken_wav):
    """A WAV sent as the body itself (not as a multipart upload): the wrong type, at any size."""
    data = spoken_wav.read_bytes()
    assert len(data) > 64 * 1024  # over the JSON limit: the old answer was 413
    for path in ("/api/models/demo/speech", "/api/models/demo/instruct"):
        err = error_of(client.post(path, content=data, headers={"content-type": "audio/wav"}), 415,
                       "unsupported_media_type")
        assert "'audio/wav'" in err["message"] and "multipart/form-data" in err["message"]
    # Over the upload limit too: still 415, the type is what is wrong.
    big = b"\0" * (5 * 1024 * 1024)
    error_of(client.post("/api/models/demo/speech", content=big, headers={"content-type": "audio/wav"}), 415,
             "unsupported_media_type")


#: An absolute path of this machine: a folder of / followed by more.
def _machine_path_pattern() -> re.Pattern[str]:
    import os

    tops = [e.name for e in os.scandir("/") if e.is_dir() and e.name not in ("api", "static", "docs")]
    return re.compile(r"(?<![\w.:/])/(?:" + "|".join(map(re.escape, tops)) + r")/[\w.+-]+")


def test_no_server_paths_in_answers(failing_client, web_extra, tmp_path):
    """Models learned from a data folder and from a model file: no answer names where they are."""
    from fastapi.testclient import TestClient

    from langboot.service import ModelRegistry, create_app
    from langboot.service.registry import models_from_data, models_from_files

    data = require_shared()
    served = models_from_data(data)
    model_file = tmp_path / "kept" / "away" / "mine.json"
    model_file.parent.mkdir(parents=True)
    served[0].model.save(model_file)
    served += models_from_files([f"mine={model_file}"])
    pattern = _machine_path_pattern()
    with TestClient(create_app(ModelRegistry(served))) as c:
        answers = [c.get("/api/models"), c.get("/api/health"), c.get("/api/limits"), c.get("/openapi.json"),
                   c.get("/"), c.get("/docs")]
        answers += [c.get(f"/api/models/{m.name}") for m in served]
        answers += [c.post("/api/models/mine/instruct", json={"objects": ["red big box"], "instruction": "grasp"}),
                    c.post("/api/models/labeled/instruct", json={"objects": ["nothing"], "instruction": "grasp"}),
                    c.get("/api/models/nope"), c.get("/api/models/labeled/words/nope"),
                    c.get("/api/compare?first=labeled&second=mine")]
        texts = [r.text for r in answers]
    failing, secret = failing_client
    crashed = failing.get("/api/fail")
    err = error_of(crashed, 500, "internal_error")
    assert "labeled.json" in err["message"]  # the file is named, its folder is not
    texts.append(crashed.text)
    for where in (str(data), str(data.resolve()), str(model_file.parent), str(secret.parent)):
        assert all(where not in t for t in texts), where
    leaks = [m.group(0) for t in texts for m in pattern.finditer(t)]
    assert leaks == []
    descriptions = {m["name"]: m["description"] for m in answers[0].json()}
    assert descriptions["labeled"].startswith("labeled descriptions of bayesian_net/")
    assert descriptions["mine"].startswith("mine.json:")


def test_access_log_one_line_per_request_without_bodies(registry, caplog):
    from fastapi.testclient import TestClient

    from langboot.service import create_app
    from langboot.service.headers import ACCESS_LOGGER

    secret_words = "the robot grasps the secret ball"
    with TestClient(create_app(registry, access_log=True)) as c, caplog.at_level(logging.INFO, ACCESS_LOGGER):
        c.get("/api/health")
        c.post("/api/models/demo/instruct?token=hidden", json={"objects": TABLE, "instruction": secret_words})
        c.get("/no/such/page")
        c.post("/api/models/demo/instruct", content=b"x" * 100, headers={"content-type": "audio/wav"})
    lines = [r.getMessage() for r in caplog.records if r.name == ACCESS_LOGGER]
    assert len(lines) == 4
    assert re.fullmatch(r'testclient "GET /api/health" 200 \d+ \d+\.\dms', lines[0])
    assert '"POST /api/models/demo/instruct" 200 ' in lines[1] and '"GET /no/such/page" 404 ' in lines[2]
    assert '"POST /api/models/demo/instruct" 415 ' in lines[3]
    assert all("secret" not in line and "hidden" not in line and "token" not in line for line in lines)


def test_no_access_log_by_default(client, caplog):
    from langboot.service.headers import ACCESS_LOGGER

    with caplog.at_level(logging.INFO, ACCESS_LOGGER):
        client.get("/api/health")
    assert [r for r in caplog.records if r.name == ACCESS_LOGGER] == []


class _Scripts(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.scripts: list[dict] = []
        self.inline_handlers: list[str] = []
        self.inline_styles: list[str] = []
        self._in_script = False
        self.inline_code = ""

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.inline_handlers += [k for k in a if k.startswith("on")]
        if "style" in a:
            self.inline_styles.append(tag)
        if tag == "script":
            self.scripts.append(a)
            self._in_script = True

    def handle_endtag(self, tag):
        if tag == "script":
            self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.inline_code += data.strip()


@pytest.mark.parametrize("path", ["/", "/docs"])
def test_pages_have_no_inline_script(client, path):
    """The CSP forbids inline script; the pages must not need any."""
    html = _Scripts()
    html.feed(client.get(path).text)
    assert html.scripts and all(s.get("src", "").startswith("/") for s in html.scripts)
    assert html.inline_code == "" and html.inline_handlers == [] and html.inline_styles == []
    for s in html.scripts:
        assert client.get(s["src"]).status_code == 200, s["src"]


def test_docs_serve_swagger_ui_5(client):
    """Swagger UI 4 cannot read OpenAPI 3.1: the served bundle must be 5 or later."""
    assert client.get("/openapi.json").json()["openapi"].startswith("3.1")
    bundle = client.get("/docs-assets/swagger-ui-bundle.js").text
    versions = {tuple(map(int, v)) for v in re.findall(r'PACKAGE_VERSION:"(\d+)\.(\d+)\.(\d+)"', bundle)}
    js = client.get("/static/docs.js").text
    assert "/openapi.json" in js
    assert versions and max(versions) >= (5, 0, 0), versions
    assert json.loads(client.get("/openapi.json").text)["paths"]
