"""Effects emerge from the physics, not from rules: relations on a fixed seed, rates printed.

Nothing here is scripted: each episode is a controller acting on a MuJoCo scene; the
event is read from the simulator's true state (langboot.world.physics.outcome).
"""

from __future__ import annotations

import numpy as np
import pytest

from langboot.world.physics.objects import COLORS, PhysicalObject
from langboot.world.physics.outcome import outcome
from langboot.world.physics.world import CENTRE, Placement


def _episodes(world, action, shape, size, n, seed):
    rng = np.random.default_rng(seed)
    outs = []
    for i in range(n):
        obj = PhysicalObject(COLORS[i % len(COLORS)], shape, size)
        place = Placement(obj, CENTRE[0] + rng.normal(0, 0.02), CENTRE[1] + rng.normal(0, 0.02),
                          float(rng.normal(0, 0.25)))
        outs.append(outcome(world.run(action, [place], rng=rng)))
    return outs


@pytest.fixture(scope="module")
def taps(physics_world):
    return {shape: _episodes(physics_world, "tap", shape, "medium", 8, seed=1) for shape in ("circle", "box")}


def test_tapped_spheres_roll_far_more_often_than_cubes(taps):
    rolled = {s: float(np.mean([o.travel >= 0.03 for o in outs])) for s, outs in taps.items()}
    travel = {s: float(np.mean([o.travel for o in outs])) for s, outs in taps.items()}
    print(f"\ntap, medium objects: moved >= 3 cm: spheres {rolled['circle']:.0%}, cubes {rolled['box']:.0%}; "
          f"mean travel: spheres {100 * travel['circle']:.1f} cm, cubes {100 * travel['box']:.1f} cm")
    assert rolled["circle"] >= rolled["box"] + 0.5
    assert travel["circle"] > 5 * travel["box"]
    assert {o.event for o in taps["circle"]} <= {"roll", "stay"} and {o.event for o in taps["box"]} <= {"slide", "stay"}


def test_big_objects_fail_to_be_grasped_more_often_than_small(physics_world):
    fail = {}
    for size in ("small", "big"):
        outs = _episodes(physics_world, "grasp", "circle", size, 5, seed=2) + \
            _episodes(physics_world, "grasp", "box", size, 5, seed=3)
        fail[size] = float(np.mean([o.event != "lift" for o in outs]))
    print(f"\ngrasp: failed (not lifted): small {fail['small']:.0%}, big {fail['big']:.0%}")
    assert fail["big"] >= fail["small"] + 0.5


def test_touches_leave_objects_still_with_long_contact(physics_world):
    outs = _episodes(physics_world, "touch", "circle", "small", 4, seed=4) + \
        _episodes(physics_world, "touch", "box", "big", 4, seed=5)
    still = float(np.mean([o.travel < 0.01 for o in outs]))
    contact = [o.contact for o in outs]
    print(f"\ntouch: object still {still:.0%}; contact {min(contact):.2f}-{max(contact):.2f} s")
    assert still == 1.0
    assert min(contact) >= 0.8
    assert {o.concept for o in outs} == {"still"}


def test_some_grasps_fail_and_the_object_falls(physics_world):
    # Medium cubes fit the hand; a weak grip (the grip force is drawn per grasp) lets them slip.
    # (physics_effects.json: 10% of 30 such grasps dropped the cube, 17% never lifted it.)
    outs = _episodes(physics_world, "grasp", "box", "medium", 16, seed=10)
    events = [o.event for o in outs]
    rates = {e: events.count(e) / len(events) for e in sorted(set(events))}
    print(f"\ngrasp, medium cubes: {rates}")
    drops = [o for o in outs if o.event == "drop"]
    assert drops, "no grasp slipped"
    assert "lift" in events  # most grasps hold
    for o in drops:  # it rose with the hand, then ended lower: it fell
        assert o.rise >= 0.005 and o.end_rise < 0.05 and o.end_rise < o.rise
