"""The teaching store's API, on SQLite and on a real PostgreSQL server (the store fixture)."""

from __future__ import annotations

import pytest

from langboot.errors import UnknownValueError
from langboot.store import (
    MAX_CLIP_BYTES,
    MAX_STILL_BYTES,
    DuplicateLearnerError,
    InvalidFieldError,
    NothingToUndoError,
    StaleVersionError,
    StoreSizeError,
    TeachStore,
    UnknownExperienceError,
    UnknownLearnerError,
)
from tests.store.conftest import RECORD

PNG = b"\x89PNG\r\n\x1a\n" + bytes(range(256))


def _with_experiences(store, name="alice", n=3):
    store.create_learner(name, origin="empty", note="a test")
    for i in range(n):
        store.add_experience(name, action="grasp", object=f"blue small box {i}", record=RECORD,
                             truth=RECORD, event="the box rises", params={"speed": 0.5 + i},
                             descriptors=None, stills=[PNG, PNG[::-1]], clip=b"mp4" * 10)
    return store.learner(name)


def test_a_learner_starts_empty_and_counts_what_it_is_taught(store):
    learner = _with_experiences(store)
    assert (learner.version, learner.n_experiences, learner.n_descriptions) == (0, 3, 0)
    assert [e.id for e in store.experiences("alice")] == [1, 2, 3]
    d = store.add_description("alice", 2, text="the robot grasps the box", nbest=[("the robot grasps", -1.5)])
    assert (d.id, d.experience_id, d.status, d.version, d.nbest) == (1, 2, "active", 1,
                                                                      (("the robot grasps", -1.5),))
    assert store.learner("alice").version == 1 and store.learner("alice").n_descriptions == 1
    assert [x.name for x in store.learners()] == ["alice"]
    assert store.check_integrity() == []


def test_experiences_keep_their_media_and_readings(store):
    _with_experiences(store, n=1)
    e = store.experience("alice", 1)
    assert (e.n_stills, e.has_clip, e.record, e.truth, e.params) == (2, True, RECORD, RECORD, {"speed": 0.5})
    assert store.media("alice", 1, "still0") == (PNG, "image/png")
    assert store.media("alice", 1, "still1") == (PNG[::-1], "application/octet-stream")
    assert store.media("alice", 1, "clip") == (b"mp4" * 10, "video/mp4")
    with pytest.raises(InvalidFieldError, match="has no 'still2' .*still0, still1, clip"):
        store.media("alice", 1, "still2")


def test_descriptors_round_trip_exactly(store):
    store.create_learner("d", origin="empty")
    desc = {"Color": [0.1 * i for i in range(16)], "Shape": [1 / 3, 2 / 7, 0.0, 1e-300, 5.0],
            "Size": [0.05, 0.04], "ObjVel": [0.25], "ObjHandVel": [-0.125], "HandVel": [3.0], "Contact": [1.5]}
    store.add_experience("d", action="tap", object="o", record=RECORD, descriptors=desc)
    got = store.experience("d", 1).descriptors
    assert got == {k: tuple(v) for k, v in desc.items()}


def test_writes_are_versioned(store):
    _with_experiences(store)
    store.add_description("alice", 1, text="one", expected_version=0)
    with pytest.raises(StaleVersionError) as err:
        store.add_description("alice", 1, text="two", expected_version=0)
    assert err.value.current == 1
    with pytest.raises(StaleVersionError):
        store.undo_last("alice", expected_version=5)
    with pytest.raises(StaleVersionError):
        store.correct("alice", 1, "uno", expected_version=0)
    assert store.learner("alice").version == 1 and len(store.descriptions("alice")) == 1


def test_a_retried_request_is_stored_once(store):
    _with_experiences(store)
    a = store.add_description("alice", 1, text="the robot taps", request_id="r-1", expected_version=0)
    # the retry carries the version the first attempt saw: it gets the first answer, not a 409
    b = store.add_description("alice", 1, text="the robot taps", request_id="r-1", expected_version=0)
    assert a == b and store.learner("alice").version == 1
    with pytest.raises(InvalidFieldError, match="request_id: 'r-1' was already used for description 1"):
        store.add_description("alice", 2, text="another", request_id="r-1")


def test_undo_and_correct_keep_the_history(store):
    _with_experiences(store)
    store.add_description("alice", 1, text="the robot grasps the ball", audio=b"RIFF....", audio_type="audio/wav",
                          nbest=[("the robot grasps the ball", -3.0), ("the robot grasps the box", -3.5)],
                          source="spoken")
    store.add_description("alice", 2, text="he taps")
    new = store.correct("alice", 1, "the robot grasps the box")
    assert (new.id, new.experience_id, new.source, new.has_audio, new.nbest[1][0]) == (
        3, 1, "spoken", True, "the robot grasps the box")
    assert store.audio("alice", 3) == (b"RIFF....", "audio/wav")
    undone = store.undo_last("alice")
    assert undone.id == 3
    every = {d.id: d for d in store.descriptions("alice", active_only=False)}
    assert (every[1].status, every[1].replaced_by, every[3].status) == ("replaced", 3, "undone")
    assert [d.id for d in store.descriptions("alice")] == [2]
    assert store.writes("alice") == [(1, "add", 1), (2, "add", 2), (3, "correct", 3), (4, "undo", 3)]
    with pytest.raises(InvalidFieldError, match="description 1 of 'alice' is replaced by 3"):
        store.correct("alice", 1, "again")
    store.undo_last("alice")
    with pytest.raises(NothingToUndoError):
        store.undo_last("alice")
    assert store.learner("alice").version == 5 and store.check_integrity() == []


def test_model_versions(store):
    _with_experiences(store)
    assert store.latest_model("alice") is None
    store.add_description("alice", 1, text="one")
    m0 = store.save_model("alice", version=0, model_json='{"m": 0}', summary={"arcs": 0})
    store.save_model("alice", version=1, model_json='{"m": 1}', summary={"arcs": 3})
    again = store.save_model("alice", version=1, model_json='{"other": 1}')
    assert again.summary == {"arcs": 3}  # idempotent: the first save stays
    assert m0.model_json is None and store.latest_model("alice").model_json == '{"m": 1}'
    assert [(m.version, m.model_json) for m in store.models("alice")] == [(0, None), (1, None)]
    with pytest.raises(InvalidFieldError, match="version: learner 'alice' is at version 1"):
        store.save_model("alice", version=2, model_json="{}")


def test_errors_name_the_field(store):
    _with_experiences(store, n=1)
    with pytest.raises(DuplicateLearnerError, match="'alice' exists already"):
        store.create_learner("alice", origin="empty")
    with pytest.raises(UnknownLearnerError, match="did you mean 'alice'"):
        store.add_description("alicе", 1, text="x")  # a Cyrillic e
    with pytest.raises(UnknownExperienceError, match="no experience 9 .*1..1"):
        store.add_description("alice", 9, text="x")
    with pytest.raises(InvalidFieldError, match="^name: "):
        store.create_learner("../etc", origin="empty")
    with pytest.raises(InvalidFieldError, match="^origin: "):
        store.create_learner("bob", origin="somewhere")
    with pytest.raises(InvalidFieldError, match="^text: is empty"):
        store.add_description("alice", 1, text="   ")
    with pytest.raises(InvalidFieldError, match="^source: "):
        store.add_description("alice", 1, text="x", source="telepathy")
    with pytest.raises(UnknownValueError, match="value 'purple' of node 'Color' in record"):
        store.add_experience("alice", action="tap", object="o", record={**RECORD, "Color": "purple"})
    with pytest.raises(InvalidFieldError, match="record: lacks the node.s. Contact"):
        store.add_experience("alice", action="tap", object="o", record={k: v for k, v in RECORD.items()
                                                                          if k != "Contact"})
    with pytest.raises(InvalidFieldError, match=r"nbest\[0\] score: must be finite"):
        store.add_description("alice", 1, text="x", nbest=[("x", float("nan"))])
    assert store.learner("alice").version == 0 and store.learner("alice").n_experiences == 1


@pytest.mark.parametrize("field, call", [
    ("text", lambda s: s.add_description("alice", 1, text="x" * 501)),
    ("audio", lambda s: s.add_description("alice", 1, text="x", audio=b"\0" * (16 * 2**20 + 1))),
    ("clip", lambda s: s.add_experience("alice", action="tap", object="o", record=RECORD,
                                        clip=b"\0" * (MAX_CLIP_BYTES + 1))),
    ("stills[1]", lambda s: s.add_experience("alice", action="tap", object="o", record=RECORD,
                                             stills=[PNG, b"\0" * (MAX_STILL_BYTES + 1)])),
])
def test_sizes_are_checked_before_any_work(store, field, call):
    _with_experiences(store, n=1)
    with pytest.raises(StoreSizeError) as err:
        call(store)
    assert err.value.field == field and str(err.value).startswith(f"{field} is ")
    assert store.learner("alice").n_experiences == 1 and store.learner("alice").version == 0


def test_a_deleted_learner_leaves_nothing_behind(store):
    _with_experiences(store)
    store.add_description("alice", 1, text="one")
    store.save_model("alice", version=1, model_json="{}")
    _with_experiences(store, "bob", n=1)
    store.delete_learner("alice")
    assert [x.name for x in store.learners()] == ["bob"]
    with pytest.raises(UnknownLearnerError):
        store.experiences("alice")
    assert store.check_integrity() == []


def test_it_survives_a_restart(store_url):
    with TeachStore.open(store_url) as s:
        _with_experiences(s)
        s.add_description("alice", 3, text="kept", request_id="k")
    with TeachStore.open(store_url) as s:
        assert [(d.text, d.request_id) for d in s.descriptions("alice")] == [("kept", "k")]
        assert s.learner("alice").version == 1


def test_the_integrity_check_finds_a_broken_history(store):
    _with_experiences(store)
    store.add_description("alice", 1, text="one")
    store.add_description("alice", 1, text="two")
    from sqlalchemy import text

    with store._engine.begin() as conn:  # damage it behind the store's back
        conn.execute(text("DELETE FROM description_writes WHERE version = 1"))
        conn.execute(text("UPDATE learners SET version = 7"))
    problems = store.check_integrity()
    assert any("version 7 but its 1 description writes are numbered [2]" in p for p in problems), problems
    assert any("1 writes made descriptions, but 2 are stored" in p for p in problems), problems


def test_a_batch_is_all_or_nothing(store):
    _with_experiences(store, n=1)
    with pytest.raises(UnknownExperienceError):
        with store.batch("alice"):
            store.add_description("alice", 1, text="one")
            store.add_description("alice", 1, text="two")
            store.add_description("alice", 5, text="no such experience")
    assert store.learner("alice").version == 0 and store.descriptions("alice") == []
    with store.batch("alice"):
        store.add_description("alice", 1, text="one")
        with pytest.raises(StaleVersionError):  # a failed write inside undoes only itself
            store.add_description("alice", 1, text="two", expected_version=0)
        store.add_description("alice", 1, text="three")
    assert [d.text for d in store.descriptions("alice")] == ["one", "three"]
    assert store.check_integrity() == []
