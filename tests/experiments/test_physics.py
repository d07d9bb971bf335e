"""Physics experiments through vision and X-means, the closed loop and the CLI."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering
pytest.importorskip("mujoco")

from langboot.data.descriptors import PERCEIVED_NODES  # noqa: E402
from langboot.experiments.physics import (  # noqa: E402
    PhysicsExperiments,
    PhysicsSettings,
    describing_records,
    perceive_physics,
    physics_rules,
    simulate_physics,
)
from langboot.world.physics import PhysicalObject, SceneError  # noqa: E402

SMALL = PhysicsSettings(n_experiments=6, seed=3)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    cache = tmp_path_factory.mktemp("physics-cache")
    return simulate_physics(SMALL, cache_dir=cache), cache


def test_run_has_truth_descriptors_and_the_authors_layout(small_run):
    run, _ = small_run
    assert len(run) == 6 and run.ids == tuple(str(i) for i in range(1, 7))
    assert run.descriptors is not None and len(run.descriptors) == 6
    assert run.descriptors["Color"].shape == (6, 16)
    # the embodied layout: displacement and height gain, load-bearing contact
    assert run.descriptors["ObjVel"].shape == (6, 3) and run.descriptors["Contact"].shape == (6, 2)
    assert (run.descriptors["Contact"][:, 1] <= run.descriptors["Contact"][:, 0] + 1e-12).all()
    np.testing.assert_allclose(run.descriptors["Color"].sum(axis=1), 1.0)
    exps = run.experiments()
    assert exps.dataset.schema.names == ("Action", "Color", "Shape", "Size", "ObjVel", "ObjHandVel", "HandVel",
                                         "Contact")
    # touches are still; descriptions say what happened
    for rec, drec, concept in zip(run.truth, describing_records(run), run.concepts, strict=True):
        from langboot.data.lexicon import effect_concept

        assert effect_concept(drec["Action"], drec["Shape"], drec) == concept
        assert {k: rec[k] for k in ("Action", "Color", "Shape", "Size")} == \
            {k: drec[k] for k in ("Action", "Color", "Shape", "Size")}


@pytest.mark.parametrize("event", ["lift", "drop", "miss", "roll", "slide", "stay", "rest", "moved"])
@pytest.mark.parametrize("contact", ["short", "long"])
@pytest.mark.parametrize("obj_vel", ["slow", "medium", "fast"])
def test_describing_records_say_what_really_happened_whatever_the_readings(event, contact, obj_vel):
    """Readings contradict the event as they do in the physics world (a missed grasp of a
    big object with long contact, a tap that left a cube in place at medium speed): the
    describer still names the event's concept."""
    from langboot.data.lexicon import effect_concept
    from langboot.world.physics.outcome import EVENT_CONCEPT

    action = {"lift": "grasp", "drop": "grasp", "miss": "grasp", "roll": "tap", "slide": "tap", "stay": "tap",
              "rest": "touch", "moved": "touch"}[event]
    shape = "circle" if event == "roll" else "box"
    concept = EVENT_CONCEPT[event] or "slides"
    rec = {"Action": action, "Color": "blue", "Shape": shape, "Size": "big", "ObjVel": obj_vel,
           "ObjHandVel": "slow", "HandVel": "slow", "Contact": contact}
    run = PhysicsExperiments(settings=PhysicsSettings(n_experiments=1), ids=("1",), truth=(rec,), events=(event,),
                             concepts=(concept,), measures={}, descriptors=None, params=({},))
    (drec,) = describing_records(run)
    assert effect_concept(action, shape, drec) == concept
    assert {k: drec[k] for k in ("Action", "Color", "Shape", "Size", "ObjHandVel", "HandVel")} == \
        {k: rec[k] for k in ("Action", "Color", "Shape", "Size", "ObjHandVel", "HandVel")}


def test_cache_gives_back_the_same_run_and_changed_settings_do_not(small_run):
    run, cache = small_run
    files = list(cache.glob("physics-*.json"))
    assert len(files) == 1
    again = simulate_physics(SMALL, cache_dir=cache)
    assert again.truth == run.truth
    np.testing.assert_array_equal(again.descriptors["Shape"], run.descriptors["Shape"])
    assert PhysicsSettings(n_experiments=6, seed=4).key() != SMALL.key()
    round_trip = PhysicsExperiments.from_dict(json.loads(files[0].read_text()))
    assert round_trip.events == run.events


def test_parallel_run_equals_serial_run():
    settings = PhysicsSettings(n_experiments=4, seed=1, camera=False)
    serial, par = simulate_physics(settings), simulate_physics(settings, n_jobs=2)
    assert par.truth == serial.truth and par.events == serial.events
    np.testing.assert_array_equal(par.measures["travel"], serial.measures["travel"])
    assert serial.descriptors is None  # no camera: truth only


def test_perception_names_clusters_with_the_schemas_values(small_run):
    run, _ = small_run
    from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES

    p = perceive_physics(run)
    assert len(p.records) == 6
    for rec, true in zip(p.records, run.truth, strict=True):
        assert rec["Action"] == true["Action"]
        for node in PERCEIVED_NODES:
            assert rec[node] in PAPER_AFFORDANCE_VALUES[node]
    rep = p.report(run.truth)
    assert {s.node for s in rep.scores} == set(PERCEIVED_NODES)
    # (how well X-means finds the categories needs hundreds of experiments: the slow demo test)


def test_rules_from_measured_physics():
    rules = physics_rules()
    assert rules.possible("tap", "circle", "small", "rolls")
    assert not rules.possible("tap", "box", "small", "rolls")
    assert not rules.possible("grasp", "circle", "big", "rises")  # a big ball does not fit the hand
    assert rules.possible("touch", "box", "big", "still")


def test_bad_settings():
    with pytest.raises(SceneError, match="at least one object"):
        PhysicsSettings(objects=())
    from langboot.world.physics import UnknownObjectError

    with pytest.raises(UnknownObjectError):
        PhysicsSettings(objects=("small purple ball",))


@pytest.fixture(scope="module")
def symbolic_model():
    from langboot.experiments.demo import run_demo

    return run_demo(n_experiments=254, seed=0).conditions.model("labeled")


def test_closed_loop_executes_and_checks(symbolic_model):
    from langboot.experiments.act import act
    from langboot.world.physics.world import PhysicsWorld

    world = PhysicsWorld(camera=False)
    table = [PhysicalObject("yellow", "circle", "small"), PhysicalObject("green2", "box", "medium")]
    r = act(symbolic_model, table, "rolls the ball", world=world, seed=0)
    print(f"\n'rolls the ball': {r.action} the {r.object}: {r.true_effect} ({r.event})")
    assert not r.refused and r.action == "tap" and r.object == table[0]
    assert r.requested == {"rolls"} and r.achieved is True
    # no ball on the table: impossible here, and nothing is executed
    refused = act(symbolic_model, table[1:], "rolls the yellow ball", world=world, seed=0)
    assert refused.refused and refused.action is None and refused.event is None and refused.achieved is None
    with pytest.raises(SceneError, match="at least one object"):
        act(symbolic_model, [], "rolls the ball", world=world)
