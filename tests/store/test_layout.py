"""Export and import in the authors' layout: the same learner back; the authors' data imports."""

from __future__ import annotations

import filecmp
import os

import pytest

from langboot.data import read_corpus
from langboot.errors import DataFormatError
from langboot.store import TEACH_JSON, DuplicateLearnerError, TeachStore, export_learner, import_learner
from tests.helpers import run_cli
from tests.store.test_store import PNG


def _taught(store, n_experiences=40, per=3, seed=0):
    """A learner taught like a person would: simulated experiences, the describer's sentences."""
    from langboot.language.describer import describe_experiments
    from langboot.world import simulate

    sim = simulate(n_experiences, seed=seed, descriptors=True)
    described = describe_experiments(sim.records, per, seed=seed)
    store.create_learner("robby", origin="empty", note="taught in a test")
    for i, rec in enumerate(sim.records):
        d = {k: list(v[i]) for k, v in sim.descriptors.features.items()}
        store.add_experience("robby", action=rec["Action"], object=f"{rec['Color']} {rec['Shape']}", record=rec,
                             truth=rec, params={"i": float(i)}, descriptors=d,
                             stills=[PNG] if i % 7 == 0 else [], clip=b"clip%d" % i if i % 11 == 0 else None)
    for j, (text, exp_index) in enumerate(zip(described.texts, described.experiment, strict=True)):
        exp = 1 + int(exp_index)
        store.add_description("robby", exp, text=text, source="spoken" if j % 5 == 0 else "typed",
                              audio=b"RIFF%d" % j if j % 5 == 0 else None,
                              audio_type="audio/wav" if j % 5 == 0 else None,
                              nbest=[(text, -1.0), (text + " too", -2.5)] if j % 5 == 0 else None,
                              request_id=f"req-{j}")
    store.correct("robby", 2, "the robot grasps the yellow ball")
    store.undo_last("robby")
    store.add_description("robby", 1, text="baltazar taps the box and it slides")
    return store.learner("robby")


def _files(root):
    return sorted(os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root) for f in fs)


def test_export_import_export_gives_the_same_learner(store, tmp_path):
    taught = _taught(store)
    a = export_learner(store, "robby", tmp_path / "a")
    corpus = read_corpus(a)
    assert len(corpus.labeled) == taught.n_descriptions and len(corpus.experiments.ids) == 40
    assert corpus.labeled_name == "robby_lab" and os.path.isfile(a / "perception" / "descriptors.txt")
    with TeachStore.open(tmp_path / "other.sqlite") as other:
        back = import_learner(other, a)
        assert back == taught
        assert other.descriptions("robby", active_only=False) == store.descriptions("robby", active_only=False)
        assert other.experiences("robby") == store.experiences("robby")
        assert other.writes("robby") == store.writes("robby")
        assert other.media("robby", 8, "still0") == store.media("robby", 8, "still0")
        assert other.audio("robby", 1) == store.audio("robby", 1)
        assert other.check_integrity() == []
        b = export_learner(other, "robby", tmp_path / "b")
    assert _files(a) == _files(b)
    match, mismatch, errors = filecmp.cmpfiles(a, b, _files(a), shallow=False)
    assert (mismatch, errors) == ([], []) and len(match) > 5


def test_the_exported_words_are_the_active_descriptions(store, tmp_path):
    store.create_learner("w", origin="empty")
    from tests.store.conftest import RECORD

    store.add_experience("w", action="tap", object="o", record=RECORD)
    store.add_description("w", 1, text="Zorp rolls, the BALL!")
    store.add_description("w", 1, text="gone")
    store.undo_last("w")
    corpus = read_corpus(export_learner(store, "w", tmp_path / "w"))
    assert corpus.schema.word_names == ("zorp", "rolls", "the", "ball")
    assert corpus.labeled.records()[0][8:] == ["zorp", "rolls", "the", "ball"]


def test_langboot_learn_and_report_run_on_an_exported_learner(tmp_path):
    with TeachStore.open(tmp_path / "t.sqlite") as store:
        _taught(store)
        root = export_learner(store, "robby", tmp_path / "export")
    r = run_cli("learn", "--data", str(root), "-o", str(tmp_path / "model.json"), "--json")
    assert r.exit_code == 0, r.stderr
    import json

    result = json.loads(r.stdout)["result"]
    assert result["n_examples"] == 120 and result["n_arcs"] > 0
    # The HTML report runs on it too (no instructions file: the sections that need one are left out).
    r = run_cli("report", "--data", str(root), "-o", str(tmp_path / "report"))
    assert r.exit_code == 0, r.stderr
    page = (tmp_path / "report" / "index.html").read_text(encoding="utf-8")
    assert "rolls" in page and "120" in page


@pytest.mark.shared
def test_the_authors_data_imports_and_exports_as_it_was(shared_data, tmp_path):
    with TeachStore.open(tmp_path / "t.sqlite") as store:
        learner = import_learner(store, shared_data, name="authors")
        assert (learner.n_experiences, learner.n_descriptions, learner.version) == (254, 1270, 1270)
        assert store.descriptions("authors")[0].text == "the baltazar touching is ball and inert"
        root = export_learner(store, "authors", tmp_path / "out")
        assert store.check_integrity() == []
    for f in ("config/networkDefinition.txt", "config/affdata.txt"):
        assert filecmp.cmp(root / f, shared_data / f, shallow=False), f
    assert filecmp.cmp(root / "data/authors_lab_aff_bag.txt", shared_data / "data/sent-1-5_lab_aff_bag.txt",
                       shallow=False)
    assert not os.path.exists(tmp_path / "out" / "data" / "instructions_judgement.txt")  # never copied


def test_import_refuses_what_it_cannot_read(store, tmp_path):
    _taught(store, n_experiences=5, per=1)
    root = export_learner(store, "robby", tmp_path / "x")
    with pytest.raises(DuplicateLearnerError):
        import_learner(store, root)
    assert store.learner("robby").n_experiences == 5  # the existing one untouched
    doc = (root / TEACH_JSON).read_text(encoding="utf-8")
    (root / TEACH_JSON).write_text(doc.replace('"text": "the robot grasps the yellow ball"', '"text": 7'),
                                   encoding="utf-8")
    with pytest.raises(DataFormatError, match="teach.json: not a valid teach export .*text"):
        import_learner(store, root, name="copy")
    assert [x.name for x in store.learners()] == ["robby"]  # the half-imported copy is gone
    with pytest.raises(DataFormatError, match="folder not found"):
        import_learner(store, tmp_path / "nowhere")
