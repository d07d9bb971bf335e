"""The physics world in the service: the camera's picture of the table and executed actions (real MuJoCo)."""

from __future__ import annotations

import base64
import io
import os

import numpy as np
import pytest

from tests.helpers import IN_CI
from tests.service.test_api import error_of

pytestmark = pytest.mark.slow
TABLE = ["yellow small circle", "blue big box", "green1 medium box"]


@pytest.fixture(scope="module")
def physics_client(registry):
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco  # noqa: F401
    except ImportError:
        if IN_CI:
            pytest.fail("CI needs mujoco (pip install 'langboot[physics]')")
        pytest.skip("mujoco is not installed (pip install 'langboot[physics]')")
    from fastapi.testclient import TestClient

    from langboot.service import create_app
    from langboot.service.physics import PhysicsActor, PhysicsSceneRenderer, SharedWorld

    world = SharedWorld()
    app = create_app(registry, renderer=PhysicsSceneRenderer(world), actor=PhysicsActor(world))
    with TestClient(app) as c:
        yield c


def _image(data_url: str) -> np.ndarray:
    import imageio.v3 as iio

    return iio.imread(io.BytesIO(base64.b64decode(data_url.split(",", 1)[1])), index=None)


def test_health_says_physics(physics_client):
    h = physics_client.get("/api/health").json()
    assert h["physics"] is True and h["renderer"] == "physics"


def test_camera_picture_of_the_table(physics_client):
    body = {"objects": TABLE, "highlight": 0, "action": "tap"}
    a = physics_client.post("/api/models/demo/scene", json=body).json()
    assert a["renderer"] == "physics" and a["media_type"] == "image/png"
    assert a["alt"].startswith("The robot's camera view. A table with 3 objects")
    img = _image(a["image"])
    assert img.shape == (240, 320, 3) and img.std() > 10
    marked = np.all(img == [255, 127, 14], axis=-1).sum()
    assert marked > 20  # the marker above the chosen object
    # The same table looks the same; without the marker, no marker pixels.
    assert physics_client.post("/api/models/demo/scene", json=body).json()["image"] == a["image"]
    # Another action on the same object: the same picture (from the cache), the caption of that action.
    grasp = physics_client.post("/api/models/demo/scene", json={**body, "action": "grasp"}).json()
    assert "The robot will tap object 1" in a["alt"]
    assert "The robot will grasp object 1" in grasp["alt"] and "tap" not in grasp["alt"]
    assert grasp["image"] == a["image"]
    plain = _image(physics_client.post("/api/models/demo/scene", json={"objects": TABLE}).json()["image"])
    assert np.all(plain == [255, 127, 14], axis=-1).sum() < marked
    # A table the world cannot set (two identical objects) is drawn instead.
    twice = physics_client.post("/api/models/demo/scene", json={"objects": TABLE + TABLE[:1]}).json()
    assert twice["media_type"] == "image/svg+xml" and "(Drawn: the physics world has one object" in twice["alt"]


def test_executed_action_and_its_effect(physics_client, registry):
    from langboot.experiments.act import act
    from langboot.service.physics import physical_table
    from langboot.tasks import TableObject
    from langboot.world.physics.world import PhysicsWorld

    text = "the robot taps the ball and it rolls"
    r = physics_client.post("/api/models/demo/act", json={"objects": TABLE, "instruction": text, "seed": 3})
    assert r.status_code == 200, r.text
    body = r.json()
    assert not body["refused"] and body["action"] == "tap" and body["object"] == "yellow small circle"
    assert body["object_index"] == 0 and body["requested"] == ["rolls"]
    assert body["achieved"] == (body["true_effect"] in body["requested"])
    frames = _image(body["animation"])
    assert frames.ndim == 4 and frames.shape[0] == body["frames"] >= 5
    # The library, on its own world with the same seed, does the same.
    model = registry["demo"].model
    objects = [TableObject.parse(o, model.schema_) for o in TABLE]
    lib = act(model, physical_table(objects), text, world=PhysicsWorld(camera=False), seed=3)
    assert (lib.action, lib.true_effect, lib.event) == (body["action"], body["true_effect"], body["event"])


def test_impossible_request_is_not_executed(physics_client):
    r = physics_client.post("/api/models/demo/act",
                            json={"objects": ["green2 small box", "blue big box"], "instruction": "grasps the ball"})
    body = r.json()
    assert body["refused"] and body["action"] is None and body["animation"] is None and body["frames"] == 0


def test_act_errors(physics_client, client):
    error_of(physics_client.post("/api/models/demo/act", json={"objects": TABLE + TABLE[:1], "instruction": "taps"}),
             422, "invalid_table")
    error_of(physics_client.post("/api/models/demo/act", json={"objects": TABLE, "instruction": " "}),
             422, "empty_instruction")
    # A service without the physics world says how to get it.
    err = error_of(client.post("/api/models/demo/act", json={"objects": TABLE, "instruction": "taps the ball"}),
                   503, "physics_unavailable")
    assert "langboot[physics]" in err["message"]
