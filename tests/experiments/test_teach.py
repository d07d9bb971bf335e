"""Teach mode's sessions (langboot.experiments.teach) over a real store.

Experiences come from the symbolic world (langboot.world.simulate) and descriptions from
the project's describer; one test acts in the MuJoCo world.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from langboot.data.lexicon import COLOR_WORDS
from langboot.data.schema import AFFORDANCE_NODES
from langboot.experiments.teach import (
    EFFECT_NODES,
    Teacher,
    learn,
    model_changes,
    vocabulary_of,
    word_table,
)
from langboot.language.describer import Describer
from langboot.world.simulator import simulate

pytest.importorskip("sqlalchemy")
from langboot.store import StaleVersionError, TeachStore  # noqa: E402

COLOURS = sorted(set(COLOR_WORDS.values()))


def _records(n: int, seed: int) -> list[dict[str, str]]:
    data = simulate(n, seed=seed).dataset()
    return [dict(zip(data.schema.names, row, strict=True)) for row in data.records()]


def _described(records, k: int, seed: int) -> tuple[list[dict[str, str]], list[str]]:
    """Each record described ``k`` times by the describer (description-major, as the authors' file)."""
    d = Describer(seed=seed)
    recs, texts = [], []
    for _ in range(k):
        for i, r in enumerate(records):
            recs.append(r)
            texts.append(d.describe(r, group=i).text)
    return recs, texts


def _effect_parent(model, word: str) -> bool:
    return any(p in EFFECT_NODES for p in model.structure_.parents_of(word))


@pytest.fixture
def store(tmp_path):
    s = TeachStore.open(str(tmp_path / "teach.sqlite"))
    yield s
    s.close()


@pytest.fixture
def teacher(store):
    return Teacher(store)


@pytest.fixture(params=["sqlite", "postgres"])
def any_store(request, tmp_path):
    """The store on SQLite and on a real PostgreSQL server (tests/postgres.py): `serve --database URL`."""
    url = str(tmp_path / "teach.sqlite") if request.param == "sqlite" else request.getfixturevalue("postgres_database")
    s = TeachStore.open(url)
    yield s, url
    s.close()


def _add(store, name: str, records) -> list[int]:
    return [store.add_experience(name, action=r["Action"], object=f"{r['Size']} {r['Color']} {r['Shape']}",
                                 record=r, truth=r).id for r in records]


def test_vocabulary_in_first_use_order():
    assert vocabulary_of(["The robot TAPS the ball.", "the ball rolls"]) == ("the", "robot", "taps", "ball", "rolls")
    assert learn([], []) is None


def test_symbolic_world_three_descriptions_link_more_than_one():
    """40 symbolic experiences, 10 seeds: what one and three descriptions each link.

    Measured (not the issue's claim word for word): with one description each, "yellow"
    is already linked to Color in most seeds, while "rolls" mostly stays unlinked; with
    three each, every colour word is linked to Color in every seed and "rolls" gets an
    effect parent in most.
    """
    colour_ok = {1: 0, 3: 0}
    rolls_effect = {1: 0, 3: 0}
    for seed in range(10):
        records = _records(40, seed)
        for k in (1, 3):
            model = learn(*_described(records, k, seed))
            assert model is not None and model.n_examples_ == 40 * k
            words = model.schema_.word_names
            colour_ok[k] += all(model.structure_.parents_of(w) == ("Color",) for w in COLOURS if w in words)
            rolls_effect[k] += "rolls" in words and _effect_parent(model, "rolls")
    assert colour_ok[3] == 10 and colour_ok[1] <= 6
    assert rolls_effect[1] <= 3 and rolls_effect[3] >= 6


def test_session_relearns_after_each_description(store, teacher):
    teacher.create("kid")
    assert teacher.model("kid") is None
    records = _records(40, 0)
    ids = _add(store, "kid", records)
    recs, texts = _described(records, 3, 0)
    version = 0
    for k, t in enumerate(texts):
        out = teacher.describe("kid", ids[k % 40], t, expected_version=version, request_id=f"r{k}")
        version += 1
        assert out.learner.version == version and out.description.text == t
    model = teacher.model("kid")
    assert model.n_examples_ == 120
    # The session learns exactly what learn() learns from the same rows.
    direct = learn(recs, texts)
    assert {w: model.structure_.parents_of(w) for w in model.schema_.word_names} == \
        {w: direct.structure_.parents_of(w) for w in direct.schema_.word_names}
    assert all(model.structure_.parents_of(w) == ("Color",) for w in COLOURS)
    # A model version per description, the latest on the learner's version.
    assert store.latest_model("kid").version == 120
    assert store.check_integrity() == []


def test_retry_stale_version_undo_and_correct(any_store):
    store, url = any_store
    teacher = Teacher(store)
    teacher.create("kid")
    records = _records(12, 1)
    ids = _add(store, "kid", records)
    recs, texts = _described(records, 2, 1)
    for k, t in enumerate(texts):
        teacher.describe("kid", ids[k % 12], t, expected_version=k, request_id=f"id-{k}")
    before = teacher.model("kid")
    # A retry of the last write: the same description back, nothing added, the model kept.
    again = teacher.describe("kid", ids[11], texts[-1], expected_version=23, request_id="id-23")
    assert again.description.id == store.descriptions("kid")[-1].id and again.learner.version == 24
    assert len(store.descriptions("kid")) == 24 and again.changes == ()
    # Another client's version: refused with the current one.
    with pytest.raises(StaleVersionError) as err:
        teacher.describe("kid", ids[0], "the robot grasps the ball", expected_version=3)
    assert err.value.current == 24
    # A description that changes links; undo gives the model back.
    grown = teacher.describe("kid", ids[0], "blue blue zorp", expected_version=24)
    assert any(c.word == "zorp" and c.before is None for c in grown.changes)
    undone = teacher.undo("kid", expected_version=25)
    assert undone.description.status == "undone"
    assert any(c.word == "zorp" and c.after is None for c in undone.changes)
    after_undo = teacher.model("kid")
    assert after_undo.schema_.word_names == before.schema_.word_names
    assert all(after_undo.structure_.parents_of(w) == before.structure_.parents_of(w)
               for w in before.schema_.word_names)
    # Correct a description: the new text is learned, the old kept as replaced.
    first = store.descriptions("kid")[0]
    fixed = teacher.correct("kid", first.id, first.text + " quickly", expected_version=26)
    assert fixed.description.text.endswith("quickly")
    assert "quickly" in teacher.model("kid").schema_.word_names
    kept = [d for d in store.descriptions("kid", active_only=False) if d.id == first.id]
    assert kept[0].status == "replaced"
    assert store.check_integrity() == []
    # Another process on the same database (a restart): the same model from the stored version.
    again = TeachStore.open(url)
    try:
        reread = Teacher(again).model("kid")
        assert reread.schema_.word_names == teacher.model("kid").schema_.word_names
        assert all(reread.structure_.parents_of(w) == teacher.model("kid").structure_.parents_of(w)
                   for w in reread.schema_.word_names)
    finally:
        again.close()


def test_spoken_description_is_chosen_in_context(store, teacher):
    """The recognizer's first hypothesis names the wrong colour; the learner's model, which
    knows the experience is a yellow object, picks the runner-up; both are stored."""
    teacher.create("kid")
    records = _records(40, 2)
    ids = _add(store, "kid", records)
    _, texts = _described(records, 3, 2)
    for k, t in enumerate(texts):
        teacher.describe("kid", ids[k % 40], t, expected_version=k)
    # A description of a yellow object that names its colour, and the same with another colour.
    d = Describer(seed=99)
    i, right = next((i, t) for i, r in enumerate(records) if r["Color"] == "yellow"
                    for t in [d.describe(r).text] if " yellow " in f" {t} ")
    wrong = f" {right} ".replace(" yellow ", " blue ").strip()
    nbest = [(wrong, 0.5), (right, 0.4)]
    out = teacher.describe_spoken("kid", ids[i], nbest, audio=b"RIFF....WAVE", audio_type="audio/wav",
                                  expected_version=120)
    assert out.description.text == right
    assert out.description.source == "spoken" and out.description.has_audio
    assert [h for h, _ in out.description.nbest] == [h for h, _ in nbest]
    assert out.rescored[1].score > out.rescored[0].score
    # An empty learner has no context: the recognizer's first.
    teacher.create("new")
    e = _add(store, "new", records[:1])[0]
    assert teacher.choose_hypothesis("new", e, nbest)[0] == nbest[0][0]


def test_tables_and_changes():
    records = _records(40, 4)
    recs, texts = _described(records, 3, 4)
    small = learn(recs[:5], texts[:5])
    big = learn(recs, texts)
    changes = {c.word: c for c in model_changes(small, big)}
    assert changes["blue"].after == ("Color",)
    table = word_table(big, "blue")
    assert table.parents == ("Color",) and len(table.rows) == 4
    by_colour = {r.values[0]: r.p for r in table.rows}
    assert by_colour["blue"] > 0.2 and max(by_colour[c] for c in by_colour if c != "blue") < 0.05
    assert word_table(big, "nonsense") is None and word_table(None, "blue") is None


def test_learner_from_a_model_file(store, teacher, tmp_path):
    records = _records(40, 5)
    trained = learn(*_described(records, 2, 5))
    path = tmp_path / "m.json"
    trained.save(path)
    teacher.create("m", origin="model", model_path=path)
    assert teacher.model("m").structure_.parents_of("blue") == trained.structure_.parents_of("blue")
    ids = _add(store, "m", records[:3])
    out = teacher.describe("m", ids[0], "the robot grasps the ball", expected_version=0)
    assert out.learner.version == 1
    assert teacher.model("m").n_examples_ == 1  # the file holds no examples: learned from what was taught


def test_robot_chooses_what_it_is_least_sure_about(store, teacher):
    from langboot.experiments.teach import choose_trial
    from langboot.world.physics.objects import PhysicalObject

    table = [PhysicalObject.parse("small yellow ball"), PhysicalObject.parse("big blue box")]
    # Tapped the ball 20 times: the robot is surest about that, so it picks something else.
    tapped = [{"Action": "tap", "Color": "yellow", "Shape": "circle", "Size": "small", "ObjVel": "fast",
               "ObjHandVel": "fast", "HandVel": "fast", "Contact": "short"}] * 20
    action, target, score = choose_trial(tapped, table, np.random.default_rng(0))
    assert (action, target) != ("tap", 0) and score > 0
    assert set(tapped[0]) == set(AFFORDANCE_NODES)


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="needs the physics extra")
def test_act_in_the_physics_world(store, tmp_path):
    import contextlib

    from langboot.experiments.teach import RobotSenses
    from langboot.world.physics.objects import PhysicalObject
    from langboot.world.physics.world import PhysicsWorld

    senses = RobotSenses.learn(12, cache_dir=tmp_path / "cache")
    table = [PhysicalObject.parse("small yellow ball"), PhysicalObject.parse("big green1 box")]
    with contextlib.closing(PhysicsWorld(camera=True)) as world:
        teacher = Teacher(store, senses=senses, run_in_world=lambda fn: fn(world))
        teacher.create("kid")
        e = teacher.act("kid", table, action="tap", target=0)
        chosen = teacher.act("kid", table)
    assert e.action == "tap" and e.object == "small yellow ball"
    assert set(e.record) == set(AFFORDANCE_NODES) and set(e.truth) == set(AFFORDANCE_NODES)
    assert {e.record[n] for n in ("Color", "Shape", "Size")} == {"yellow", "circle", "small"}
    assert e.has_clip and e.n_stills == 1
    clip, mime = store.media("kid", e.id, "clip")
    assert mime == "image/gif" and clip[:6] in (b"GIF89a", b"GIF87a")
    assert store.media("kid", e.id, "still0")[0][:8] == b"\x89PNG\r\n\x1a\n"
    assert chosen.id == 2 and chosen.action in ("grasp", "tap", "touch")
