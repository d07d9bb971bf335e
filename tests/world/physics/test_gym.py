"""The Gymnasium environments of the physics world, their requests and the world's proprioception."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering
pytest.importorskip("mujoco")
gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from langboot.data.vocabulary import PAPER_VOCABULARY  # noqa: E402
from langboot.world.physics import gym_env  # noqa: E402
from langboot.world.physics.controllers import FINGERS_OPEN, PARAMETERS  # noqa: E402
from langboot.world.physics.gym_env import (  # noqa: E402
    CHARSET,
    MAX_INSTRUCTION_LENGTH,
    N_PARAMS,
    TabletopEnv,
    TabletopInstructionEnv,
    parse_instruction,
    possible_requests,
    random_instruction,
)
from langboot.world.physics.objects import ALL_OBJECTS, PhysicalObject  # noqa: E402
from langboot.world.physics.world import Placement  # noqa: E402
from langboot.world.rules import WorldRules  # noqa: E402

SMALL = (24, 32)


def _zero_action(action: int, obj: int) -> dict:
    return {"action": action, "object": obj, "params": np.zeros(N_PARAMS)}


@pytest.fixture(scope="module")
def bandit():
    env = gym.make("langboot/Tabletop-v0", n_objects=2, goal="rolls", image_shape=SMALL)
    yield env
    env.close()


def test_one_action_ends_the_episode_by_termination_not_truncation(bandit):
    assert bandit.spec.max_episode_steps is None  # no TimeLimit wrapper that would set truncated
    obs, info = bandit.reset(seed=0)
    assert obs["image"].shape == (*SMALL, 3) and len(info["objects"]) == 2
    _, reward, terminated, truncated, info = bandit.step(_zero_action(1, 0))
    assert terminated is True and truncated is False
    assert reward == (1.0 if info["effect"] == "rolls" else 0.0)


def test_check_env_passes_on_the_bandit():
    env = TabletopEnv(n_objects=2, image_shape=SMALL)
    check_env(env, skip_render_check=True)
    env.close()


def test_params_has_one_entry_per_parameter_of_the_longest_action_and_the_docs_say_so():
    longest = max(len(p) for p in PARAMETERS.values())
    assert N_PARAMS == longest == 8
    env = TabletopEnv(n_objects=1, image_shape=SMALL)
    assert env.action_space["params"].shape == (longest,)
    env.close()
    from langboot.world.physics.controllers import parameters_at

    assert parameters_at("grasp", np.zeros(N_PARAMS)) == {n: m for n, (m, _) in PARAMETERS["grasp"].items()}
    with pytest.raises(ValueError, match="at least 6 entries for touch"):
        parameters_at("touch", np.zeros(5))
    doc = gym_env.__doc__
    assert f"Box(-3, 3, ({longest},))" in doc
    for action, params in PARAMETERS.items():
        line = next(x for x in doc.splitlines() if x.strip().startswith(f"- {action}:"))
        assert line.split(":", 1)[1].split(",") == [f" {i} {n}" for i, n in enumerate(params)]


def test_out_of_range_indices_and_bad_params_name_the_field_and_the_range(bandit):
    bandit.reset(seed=1)
    with pytest.raises(ValueError, match=r"the object index action\['object'\] of TabletopEnv must be an integer "
                                         r"in 0\.\.1 \(the 2 objects on the table\); got 2"):
        bandit.step(_zero_action(0, 2))
    with pytest.raises(ValueError, match=r"action index action\['action'\] .* in 0\.\.2 \(grasp, tap, touch\); got 3"):
        bandit.step(_zero_action(3, 0))
    with pytest.raises(ValueError, match=r"action\['object'\] .* got -1"):
        bandit.step(_zero_action(0, -1))
    with pytest.raises(ValueError, match=r"parameters action\['params'\] of TabletopEnv must be 8 finite numbers"):
        bandit.step({"action": 0, "object": 0, "params": np.zeros(7)})
    with pytest.raises(ValueError, match="keys 'action', 'object' and 'params'"):
        bandit.step({"action": 0})
    with pytest.raises(ValueError, match="parameter n_objects of TabletopEnv must be an integer in 1..5; got 6"):
        TabletopEnv(n_objects=6)


def test_proprioception_is_hand_fingers_and_touch(physics_world):
    w = physics_world
    w.reset([Placement(PhysicalObject("yellow", "box", "big"))], np.random.default_rng(0))
    p = w.proprioception()
    assert p.shape == (7,)
    np.testing.assert_array_equal(p[:3], w.hand_position())
    np.testing.assert_allclose(p[3:5], FINGERS_OPEN, atol=2e-3)  # the hand waits with open fingers
    np.testing.assert_array_equal(p[5:], [0.0, 0.0])  # touching nothing
    ep = w.run("touch", [Placement(PhysicalObject("yellow", "box", "big"))], rng=np.random.default_rng(0))
    assert ep.touch.max() > 0  # the sensors the proprioception reads do respond
    np.testing.assert_array_equal(w.touch_readings(), w.proprioception()[5:])


# -- verbal requests ---------------------------------------------------------------------

def test_parse_instruction_reads_verbs_objects_and_effects():
    r = parse_instruction("taps the green ball and the ball rolls")
    assert r.actions == {"tap"} and r.colors == {"green1", "green2"} and r.shapes == {"circle"}
    assert r.sizes == {"small", "medium", "big"} and r.concepts == {"rolls"}
    ball = PhysicalObject("green2", "circle", "big")
    assert r.satisfied("tap", ball, "rolls")
    assert not r.satisfied("tap", ball, "still")
    assert not r.satisfied("grasp", ball, "rolls")
    assert not r.satisfied("tap", PhysicalObject("blue", "circle", "big"), "rolls")
    moves = parse_instruction("the small cube moves")
    assert moves.actions == {"grasp", "tap", "touch"} and moves.concepts == {"rises", "rolls", "slides"}
    assert moves.satisfied("grasp", PhysicalObject("blue", "box", "small"), "rises")
    assert not moves.satisfied("grasp", PhysicalObject("blue", "box", "big"), "rises")


def test_generated_instructions_are_possible_in_vocabulary_and_fit_the_text_space():
    rules = WorldRules()
    rng = np.random.default_rng(7)
    space = gym.spaces.Text(MAX_INSTRUCTION_LENGTH, min_length=0, charset=CHARSET)
    kinds = set()
    for _ in range(300):
        table = [ALL_OBJECTS[i] for i in rng.choice(len(ALL_OBJECTS), size=int(rng.integers(1, 6)), replace=False)]
        text = random_instruction(table, rules, rng)
        assert space.contains(text), text
        assert set(text.split()) <= set(PAPER_VOCABULARY), text
        req = parse_instruction(text)
        assert req.concepts and req.possible(table, rules), (text, table)
        kinds.add(len(req.actions) == 1)
    assert kinds == {True, False}  # with and without a verb


def test_rules_decide_which_effects_are_requested():
    grasp_lifts, tap_stays = {"lift": 1.0}, {"stay": 1.0}
    rules = WorldRules(event_probabilities_table={
        (a, s, z): grasp_lifts if a == "grasp" else tap_stays if a == "tap" else {"rest": 1.0}
        for a in ("grasp", "tap", "touch") for s in ("circle", "box") for z in ("small", "medium", "big")})
    table = [PhysicalObject("blue", "box", "big"), PhysicalObject("yellow", "circle", "small")]
    cells = possible_requests(table, rules)
    assert {(a, c) for _, a, c in cells} == {("grasp", "rises"), ("tap", "still"), ("touch", "still")}
    rng = np.random.default_rng(0)
    asked = {frozenset(parse_instruction(random_instruction(table, rules, rng)).concepts) for _ in range(60)}
    assert asked <= {frozenset({"rises"}), frozenset({"still"}), frozenset({"rises", "rolls", "slides"})}
    assert frozenset({"still"}) in asked and frozenset({"rises"}) in asked


def test_instruction_env_passes_check_env_and_runs_its_requests():
    env = TabletopInstructionEnv(WorldRules(), n_objects=2, n_requests=3, image_shape=SMALL)
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=5)
    table = env.table
    assert len(obs["objects"]) == 2 and info["objects"] == [str(o) for o in table]
    rewards = []
    for k in range(3):
        text = obs["instruction"]
        assert env.observation_space.contains(obs) and text
        obs, reward, terminated, truncated, info = env.step(_zero_action(k % 3, k % 2))
        obj = table[k % 2]
        assert info["instruction"] == text and info["object"] == str(obj)
        assert reward == float(parse_instruction(text).satisfied(info["action"], obj, info["effect"]))
        assert terminated is (k == 2) and truncated is False
        rewards.append(reward)
    assert obs["instruction"] == ""
    with pytest.raises(RuntimeError, match="the episode has ended"):
        env.step(_zero_action(0, 0))
    with pytest.raises(ValueError, match="parameter rules of TabletopInstructionEnv must be a WorldRules"):
        TabletopInstructionEnv(rules=None)
    env.close()
