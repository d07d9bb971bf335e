"""The loop closes: attempts, the robot's own experience, learning from it, naming with words."""

from __future__ import annotations

import os

import numpy as np
import pytest

from langboot._json import to_jsonable
from langboot.bn import WordAffordanceModel
from langboot.data import Dataset, Schema
from langboot.data.descriptors import EMBODIED_COLUMNS, Descriptors
from langboot.tasks.perceive import WordGrounding, description_concepts

os.environ.setdefault("MUJOCO_GL", "egl")


def test_description_concepts_follow_the_lexicon():
    assert description_concepts({"the", "box", "slides"}) == {"slides": 1.0}
    assert description_concepts({"ball", "is", "rolling"}) == {"rolls": 1.0}
    moves = description_concepts({"moves"})  # said of rising, rolling and sliding objects alike
    assert set(moves) == {"rises", "rolls", "slides"} and sum(moves.values()) == pytest.approx(1.0)
    assert description_concepts({"moves", "rolls"}) == {"rolls": 1.0}
    assert description_concepts({"the", "robot"}) == {}


def test_word_grounding_puts_the_boundary_where_the_words_do():
    # Tapped cubes travel 0-10 cm; people say "slides" from 3 cm on. One descriptor, the
    # distance: the nearest described experiences decide.
    rng = np.random.default_rng(0)
    travel = rng.uniform(0.0, 0.10, 200)
    concepts = [{"slides": 1.0} if t >= 0.03 else {"still": 1.0} for t in travel]
    g = WordGrounding(("tap",) * 200, travel[:, None], tuple(concepts))
    assert g.concept("tap", np.array([0.05])) == "slides"
    assert g.concept("tap", np.array([0.01])) == "still"
    wrong = sum(g.concept("tap", np.array([t])) != ("slides" if t >= 0.03 else "still")
                for t in np.linspace(0.0, 0.10, 101) if abs(t - 0.03) > 0.004)
    assert wrong == 0
    # Another action's experiences say nothing about a tap.
    assert g.concept("grasp", np.array([0.05])) is None
    with pytest.raises(ValueError, match="parameter k of WordGrounding"):
        WordGrounding(("tap",), np.zeros((1, 1)), ({"still": 1.0},), k=0)


def _taps(n, seed):
    """Tapped cubes and balls: travel decides for cubes (slides from 3 cm), a ball that
    travels rolls; a second descriptor (the hand's speed) is noise, wider than the travel."""
    rng = np.random.default_rng(seed)
    shapes = rng.choice(["box", "circle"], n)
    travel = np.where(shapes == "box", rng.uniform(0.0, 0.06, n), rng.uniform(0.04, 0.3, n))
    X = np.column_stack([travel, rng.normal(0.0, 1.0, n)])
    concepts = tuple({"rolls": 1.0} if s == "circle" else {"slides": 1.0} if t >= 0.03 else {"still": 1.0}
                     for s, t in zip(shapes, travel, strict=True))
    return ("tap",) * n, X, concepts, tuple(shapes)


def test_fisher_weights_and_shapes_keep_noise_and_other_shapes_out():
    actions, X, concepts, shapes = _taps(300, 0)
    _, Xt, truth, shapes_t = _taps(400, 1)
    plain = WordGrounding(actions, X, concepts, k=5, weighting="standard")
    weighed = WordGrounding(actions, X, concepts, shapes=shapes)

    def wrong(g):
        return sum(g.concept("tap", x, s) != max(c, key=c.get) for x, c, s in zip(Xt, truth, shapes_t, strict=True))

    # The noisy descriptor blurs the 3 cm boundary and mixes short rolls with slides ...
    assert wrong(plain) > 40
    # ... weighed by its Fisher ratio it hardly counts, and balls meet only balls.
    assert wrong(weighed) < 15
    assert all(weighed.concept("tap", x, "circle") == "rolls" for x in Xt[:50])
    # A shape never experienced falls back to the action's experiences.
    assert weighed.concept("tap", np.array([0.2, 0.0]), "cylinder") is not None
    with pytest.raises(ValueError, match="parameter weighting of WordGrounding"):
        WordGrounding(actions, X, concepts, weighting="euclid")


def test_grounding_cv_leaves_each_experience_out():
    from langboot.tasks.perceive import fisher_ratios, grounding_cv

    actions, X, concepts, shapes = _taps(120, 2)
    scores = grounding_cv(actions, X, concepts, shapes, ks=(1, 5))
    assert len(scores) == 2 * 2 * 2 and all(s.n == 120 for s in scores)
    assert [s.agree for s in scores] == sorted((s.agree for s in scores), reverse=True)
    best = scores[0]
    assert best.by_shape and best.weighting == "fisher" and best.agree > 110
    # Left out means left out: one experience alone cannot name itself.
    alone = grounding_cv(("tap", "touch"), np.zeros((2, 1)), ({"slides": 1.0}, {"still": 1.0}), ("box", "box"),
                         ks=(1,), weightings=("standard",), by_shape=(False,))
    assert alone[0].agree == 0
    assert fisher_ratios(np.ones((4, 2)), np.zeros(4)).tolist() == [1.0, 1.0]


def _attempt(action, obj, readings, seed):
    from langboot.experiments.act import Attempt

    rng = np.random.default_rng(seed)
    desc = {n: rng.random(len(EMBODIED_COLUMNS[n])) for n in EMBODIED_COLUMNS}
    return Attempt(action, obj, 0, 0.5, "still", "still", "miss", tuple(readings.items()), desc, ())


def test_record_experience_appends_in_the_authors_layout(tmp_path):
    from dataclasses import replace

    from langboot.data.descriptors import read_descriptors
    from langboot.data.io import read_experiments
    from langboot.experiments.act import ActResult, record_experience
    from langboot.world.physics.objects import PhysicalObject

    big = PhysicalObject("blue", "circle", "big")
    effect = {"ObjVel": "slow", "ObjHandVel": "slow", "HandVel": "slow", "Contact": "short"}
    r = ActResult("rises the big ball", (big,), False, "grasp", big, 0.5, frozenset({"rises"}),
                  attempts=(_attempt("grasp", big, effect, 0), _attempt("grasp", big, effect, 1)))
    root = tmp_path / "exp"
    assert record_experience(root, [r]) == 2
    # Refused requests and attempts without percepts add nothing.
    refused = ActResult("rolls the box", (big,), True, None, None, 0.0, frozenset({"rolls"}))
    unseen = replace(r, attempts=(replace(r.attempts[0], readings=()),))
    assert record_experience(root, [refused, unseen]) == 0
    assert record_experience(root, [r]) == 2
    exps = read_experiments(root / "config" / "affdata.txt", Schema.paper())
    assert exps.ids == ("1", "2", "3", "4")
    assert exps.dataset.records()[0] == ["grasp", "blue", "circle", "big", "slow", "slow", "slow", "short"]
    ids, desc = read_descriptors(root / "perception" / "descriptors.txt")
    assert ids == exps.ids and len(desc) == 4
    assert desc["Contact"].shape == (4, len(EMBODIED_COLUMNS["Contact"]))


def _lift_world(n: int, seed: int, big_rises: float) -> tuple[Dataset, list[dict]]:
    """Grasps of small objects rise; of big ones they rise with probability ``big_rises``
    (a robot whose perception or describers got it wrong); three descriptions each."""
    schema = Schema.paper()
    rng = np.random.default_rng(seed)
    records, bags = [], []
    for _ in range(n):
        a = "grasp" if rng.random() < 0.6 else "tap"
        z, s = rng.choice(["small", "big"]), rng.choice(["circle", "box"])
        c = rng.choice(["green1", "yellow", "blue"])
        rises = a == "grasp" and (z == "small" or rng.random() < big_rises)
        eff = ("fast", "slow", "fast", "long") if rises else ("slow", "slow", "slow", "short")
        if a == "tap":
            eff = ("fast", "medium", "fast", "short")
        rec = dict(zip(("Action", "Color", "Shape", "Size", "ObjVel", "ObjHandVel", "HandVel", "Contact"),
                       (a, c, s, z) + eff, strict=True))
        effect = "rises" if rises else ("still" if a == "grasp" else ("rolls" if s == "circle" else "slides"))
        for _ in range(3):
            records.append(rec)
            bags.append(["the", "robot", {"grasp": "grasps", "tap": "taps"}[a], z,
                         {"circle": "ball", "box": "box"}[s], effect])
    return Dataset.from_experiences(schema, records, bags), records[::3]


def test_new_experience_teaches_the_robot_what_its_grasps_do():
    from langboot.tasks import follow_instruction

    data, _ = _lift_world(300, 1, big_rises=0.5)
    model = WordAffordanceModel().fit(data).calibrate_refusal(data)
    before = follow_instruction(model, ["blue big circle"], "rises the big ball").judgement
    # The robot grasps big balls 40 times and sees them stay on the table every time.
    schema = data.schema
    aff = schema.subschema(schema.affordance_names)
    failed = Dataset.from_records(aff, [["grasp", "blue", "circle", "big", "slow", "slow", "slow", "short"]] * 40)
    learned = model.with_experience(data, failed, weight=3)
    after = follow_instruction(learned, ["blue big circle"], "rises the big ball").judgement
    assert after.score < before.score
    p = {m: m.posterior(["Contact"], evidence={"Action": "grasp", "Size": "big", "Shape": "circle"})
         .probabilities[0][schema.encode("Contact", "long")] for m in (model, learned)}
    assert p[learned] < p[model]
    # The words, the structure and the calibration are the model's own.
    assert learned.structure_ == model.structure_ and learned.refusal_ is model.refusal_
    for w in schema.word_names:
        assert np.array_equal(learned.network_.cpt(w), model.network_.cpt(w))
    assert learned.n_examples_ == model.n_examples_ + 120
    with pytest.raises(ValueError, match="must hold the affordance nodes"):
        model.with_experience(data, data)


@pytest.mark.slow
def test_the_robot_tries_again_when_it_sees_it_failed(tmp_path):
    """A real MuJoCo robot that learned from 40 experiences with its camera: when it sees
    that a grasp did not lift the big ball, it tries again; it stops when it sees success."""
    pytest.importorskip("mujoco")
    from langboot.experiments.act import act
    from langboot.experiments.physics import PhysicsSettings, _world
    from langboot.experiments.physics_demo import physics_learning
    from langboot.world.physics.objects import PhysicalObject

    pl = physics_learning(PhysicsSettings(n_experiments=40, seed=3), cache_dir=tmp_path / "cache")
    model = WordAffordanceModel.from_dict({k: v for k, v in pl.model.to_dict().items() if k != "refusal"})
    world = _world(None, True, 1.0)
    big, small = PhysicalObject("blue", "circle", "big"), PhysicalObject("yellow", "circle", "small")
    perceiver = pl.perceiver()
    r = act(model, (big,), "grasps the big ball", world=world, perceiver=perceiver, seed=0, attempts=3)
    assert len(r.attempts) == 1  # no effect asked: one action
    r = act(model, (big, small), "rises the ball", world=world, perceiver=perceiver, seed=1, attempts=3)
    assert 1 <= len(r.attempts) <= 3
    for k, a in enumerate(r.attempts):
        last = k == len(r.attempts) - 1
        # It goes on only after seeing the effect did not happen, and stops when it sees it.
        assert (a.perceived_effect == "rises") == (last and r.perceived_achieved)
        assert a.descriptors is not None and a.readings
    assert r.achieved == any(a.true_effect == "rises" for a in r.attempts)
    d = to_jsonable(r)
    assert len(d["attempts"]) == len(r.attempts) and "descriptors" not in d["attempts"][0]
    assert isinstance(perceiver.descriptors, Descriptors)
