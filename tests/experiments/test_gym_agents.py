"""The agents on langboot/TabletopInstruction-v0 and their paired scores."""

from __future__ import annotations

import os

import numpy as np
import pytest

from langboot._json import to_jsonable

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering
pytest.importorskip("mujoco")
gym = pytest.importorskip("gymnasium")

from langboot.experiments.gym_agents import (  # noqa: E402
    INSTRUCTION_ENV_ID,
    ModelAgent,
    RandomAgent,
    gym_scores,
)
from langboot.world.physics.gym_env import N_PARAMS, parse_instruction  # noqa: E402
from langboot.world.rules import COLORS, SHAPES, SIZES  # noqa: E402


@pytest.fixture(scope="module")
def model():
    from langboot.experiments.demo import run_demo

    return run_demo(n_experiments=254, seed=0).conditions.model("labeled")


def _objects(*objs):
    return np.array([[COLORS.index(c), SHAPES.index(s), SIZES.index(z)] for c, s, z in objs])


def test_the_registered_env_uses_the_measured_physics():
    from langboot.experiments.physics import physics_rules

    env = gym.make("langboot.experiments.gym_agents:" + INSTRUCTION_ENV_ID, n_requests=2, image_shape=(24, 32))
    assert env.spec.max_episode_steps is None
    assert env.unwrapped.rules == physics_rules()
    env.close()


def test_the_model_agent_follows_the_words(model):
    space = gym.spaces.Dict({"action": gym.spaces.Discrete(3), "object": gym.spaces.Discrete(3),
                             "params": gym.spaces.Box(-3, 3, (N_PARAMS,))})
    objects = _objects(("blue", "box", "big"), ("yellow", "circle", "small"), ("green1", "box", "small"))
    agent = ModelAgent(model, np.random.default_rng(0))
    for text, action, obj in (("taps the small yellow ball and the ball rolls", 1, 1),
                              ("picks the small green cube and the cube rises", 0, 2),
                              ("the yellow ball rolls", 1, 1)):
        a = agent.act({"objects": objects, "instruction": text}, space)
        assert (a["action"], a["object"]) == (action, obj), text
        assert a["params"].shape == (N_PARAMS,) and np.abs(a["params"]).max() <= 3
    assert agent.refused == 0
    r = RandomAgent(np.random.default_rng(0))
    picks = {(d["action"], d["object"]) for d in (r.act({}, space) for _ in range(200))}
    assert picks == {(a, o) for a in range(3) for o in range(3)}


def test_gym_scores_are_paired_seeded_and_rewards_follow_the_requests(model):
    kw = dict(episodes=2, seeds=(4,), n_requests=2, n_objects=2)
    s = gym_scores(model, **kw)
    assert [a.agent for a in s.scores] == ["random", "learned model"]
    for a in s.scores:
        assert a.rewards.shape == a.fits.shape == (2, 2)
        assert set(np.unique(a.rewards)) <= {0.0, 1.0}
        assert not (a.rewards.astype(bool) & ~a.fits).any()  # a reward needs the right action and object
    again = gym_scores(model, **kw)
    for a, b in zip(s.scores, again.scores, strict=True):
        np.testing.assert_array_equal(a.rewards, b.rewards)
    d = to_jsonable(s)
    diff, _ = s.difference()
    assert d["difference"]["mean"] == pytest.approx(diff)
    assert diff == pytest.approx(s.scores[1].mean - s.scores[0].mean)
    assert d["agents"][1]["requests"] == 4 and d["per_seed"]["4"]["learned model"] == pytest.approx(s.scores[1].mean)
    with pytest.raises(ValueError, match="parameter episodes of gym_scores must be >= 1; got 0"):
        gym_scores(model, episodes=0)


def test_requests_are_possible_under_the_measured_physics():
    from langboot.experiments.physics import physics_rules
    from langboot.world.physics.gym_env import possible_requests, random_instruction
    from langboot.world.physics.objects import ALL_OBJECTS

    rng = np.random.default_rng(3)
    rules = physics_rules()
    for _ in range(50):
        table = [ALL_OBJECTS[i] for i in rng.choice(24, 3, replace=False)]
        req = parse_instruction(random_instruction(table, rules, rng))
        assert req.possible(table, rules)
        assert possible_requests(table, rules) == [
            (i, a, c) for i, o in enumerate(table) for a in ("grasp", "tap", "touch")
            for c in ("still", "rises", "falls", "rolls", "slides") if rules.possible(a, o.shape, o.size, c)]
