"""The app's layout: one router per feature, each usable on its own, and a short create_app."""

from __future__ import annotations

import inspect

TABLE = ["yellow small circle", "green2 small box", "blue big box"]


def test_create_app_is_short():
    from langboot.service.app import create_app

    lines = inspect.getsource(create_app).splitlines()
    assert len(lines) <= 60, f"create_app has {len(lines)} lines; the routes belong in langboot.service.routes"


def test_every_route_comes_from_a_router(client):
    """create_app defines no route itself: each API path is one of a router's, once."""
    from fastapi.routing import APIRoute, iter_route_contexts

    from langboot.service.routes import ROUTERS

    served = sorted((c.path, m) for c in iter_route_contexts(client.app.routes) if isinstance(c.route, APIRoute)
                    for m in c.route.methods)
    declared = sorted((r.path, m) for router in ROUTERS for r in router.routes if isinstance(r, APIRoute)
                      for m in r.methods)
    assert served == declared
    assert len(set(declared)) == len(declared)
    assert {("/", "GET"), ("/api/models/{model}/instruct", "POST"), ("/api/compare.svg", "GET")} <= set(declared)


def _alone(router, registry):
    """An app of ``router`` only, over the same kind of state create_app builds."""
    from fastapi import FastAPI
    from fastapi.testclient import TestClient

    from langboot.service.errors import EXCEPTION_HANDLERS
    from langboot.service.limits import ServiceLimits
    from langboot.service.scene import SvgSceneRenderer
    from langboot.service.state import Service

    app = FastAPI(exception_handlers=EXCEPTION_HANDLERS)
    app.state.service = Service(registry, ServiceLimits(max_objects=2), None, SvgSceneRenderer())
    app.include_router(router)
    return TestClient(app)


def test_a_router_serves_on_its_own_with_the_app_state(client, registry):
    """The instruction router in an app of its own answers as in the full app, and reads its
    limits from that app's state (here: at most 2 objects), not from the full app's."""
    from langboot.service.routes import instructions

    alone = _alone(instructions.router, registry)
    body = {"objects": TABLE[:2], "instruction": "grasp the ball"}
    assert alone.post("/api/models/demo/instruct", json=body).json() == \
        client.post("/api/models/demo/instruct", json=body).json()
    r = alone.post("/api/models/demo/instruct", json={**body, "objects": TABLE})
    assert r.status_code == 422 and r.json()["error"]["code"] == "too_many_objects"
    assert client.post("/api/models/demo/instruct", json={**body, "objects": TABLE}).status_code == 200
    assert alone.get("/api/models").status_code == 404  # the models router is not part of this app
    r = alone.post("/api/models/demo/speech", files={"audio": ("a.wav", b"RIFF", "audio/wav")},
                   data={"objects": '["yellow small circle"]'})
    assert r.status_code == 503 and r.json()["error"]["code"] == "speech_unavailable"


def test_route_helpers_are_plain_functions(client, registry):
    """The conversion behind a route can be called without HTTP, and gives the route's answer."""
    from langboot.service.routes import instructions, models, words

    demo = registry["demo"]
    assert client.get("/api/models/demo/words/ball").json() == words.word_info(demo, "ball").model_dump()
    assert client.get("/api/models").json()[0] == models.summary(demo)
    objects = client.app.state.service.objects(demo, TABLE)
    assert client.post("/api/models/demo/instruct", json={"objects": TABLE, "instruction": "tap the box"}).json() \
        == instructions.follow(demo, objects, "tap the box")
