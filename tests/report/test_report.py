"""The HTML report: every section present, links resolve, written atomically."""

from __future__ import annotations

import dataclasses
import json
from html.parser import HTMLParser
from pathlib import Path

import pytest
from typer.testing import CliRunner

from langboot._json import to_jsonable
from langboot.cli import app
from langboot.report import SECTIONS, write_report


class ReportParser(HTMLParser):
    """Collects section ids, headings, images, links and table classes."""

    def __init__(self):
        super().__init__()
        self.sections: list[str] = []
        self.images: list[str] = []
        self.links: list[str] = []
        self.tables: list[str] = []
        self.ids: set[str] = set()
        self.stack: list[str] = []
        self.text_by_section: dict[str, list[str]] = {}
        self.notes: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "p" and a.get("class") == "note" and self.stack:
            self.notes.append(self.stack[-1])
        if tag == "section":
            self.sections.append(a.get("id", ""))
            self.stack.append(a.get("id", ""))
        elif tag == "img":
            self.images.append(a["src"])
        elif tag == "a":
            self.links.append(a["href"])
        elif tag == "table":
            self.tables.append(a.get("class", ""))

    def handle_endtag(self, tag):
        if tag == "section" and self.stack:
            self.stack.pop()

    def handle_data(self, data):
        if self.stack:
            self.text_by_section.setdefault(self.stack[-1], []).append(data)

    def text(self, section: str) -> str:
        return " ".join(self.text_by_section.get(section, []))


def parse(index: Path) -> ReportParser:
    p = ReportParser()
    p.feed(index.read_text(encoding="utf-8"))
    return p


class FakeRenderer:
    def __init__(self, fail_after: int | None = None):
        self.calls = 0
        self.fail_after = fail_after

    def render(self, source, fmt):
        self.calls += 1
        if self.fail_after is not None and self.calls > self.fail_after:
            raise RuntimeError("renderer died")
        return b'<svg xmlns="http://www.w3.org/2000/svg" width="1" height="1"></svg>'


def test_every_section_is_present_in_order(report_dir):
    p = parse(report_dir / "index.html")
    assert p.sections == list(SECTIONS)
    assert set(SECTIONS) == {
        "summary", "histogram", "affordance-network", "networks", "word-groups", "table4", "table5",
        "accuracy", "staged", "statistics", "recognizer", "iterate", "refusals",
    }


def test_sections_hold_their_content(report_dir, corpus):
    p = parse(report_dir / "index.html")
    imgs = p.images
    assert any("histogram-labeled" in s for s in imgs) and any("histogram-recognized" in s for s in imgs)
    assert any("affordances-labeled" in s for s in imgs)
    assert any("network-labeled" in s for s in imgs) and any("network-recognized" in s for s in imgs)
    assert any("comparison" in s for s in imgs)
    assert sum("group-labeled-" in s for s in imgs) >= 5
    assert any("staged" in s for s in imgs)
    assert p.tables.count("example table4") == 2 and p.tables.count("example table5") == 2
    assert any("stats anova" in c for c in p.tables) and any("stats deviance" in c for c in p.tables)
    assert "p-value" in p.text("statistics")
    assert "with affordances" in p.text("accuracy") and "without affordances" in p.text("accuracy")
    assert "false rejections" in p.text("recognizer") and "paper" in p.text("recognizer")
    assert "1270" in p.text("summary")
    # on the authors' data no section falls back to a note (Table IV may flag an
    # impossible input, which is a result, not a fallback)
    # (the iterative-learning section needs a study, which this report was not given)
    assert set(p.notes) <= {"table4", "iterate"}, p.notes
    assert "No iteration study given" in p.text("iterate")
    # Refusals, the paper's rule beside the calibrated one, for each training set and network.
    refusals = p.text("refusals")
    assert "exact zero" in refusals and "calibrated" in refusals
    summary = json.loads((report_dir / "data" / "report.json").read_text())["refusals"]
    assert {(f["source"], f["model"]) for f in summary} == {(d, t) for d in ("labeled", "recognized")
                                                          for t in ("with_affordances", "without_affordances")}
    labeled = next(f for f in summary if f["source"] == "labeled" and f["model"] == "with_affordances")
    assert labeled["n_impossible"] == 9 and labeled["new_impossible"] >= labeled["old_impossible"]
    assert all(f["new_possible"] == 0 for f in summary)


def test_report_numbers_agree_with_the_core(report_dir, corpus):
    from langboot.experiments import paper_conditions

    summary = json.loads((report_dir / "data" / "report.json").read_text())
    got = {(c["descriptions"], c["topology"]): c for c in summary["conditions"]["scores"]}
    for c in paper_conditions(corpus).scores:
        assert got[(c.descriptions, c.topology.value)]["soft"] == c.soft
        assert got[(c.descriptions, c.topology.value)]["hard"] == c.hard
    tables = json.loads((report_dir / "data" / "tables.json").read_text())
    assert set(tables) == {"table4", "table5"}
    csv = (report_dir / "data" / "staged.csv").read_text().splitlines()
    assert len(csv) == 1 + 2 * 7 * 2  # header + datasets x sizes x repetitions


def test_every_link_and_image_resolves(report_dir):
    p = parse(report_dir / "index.html")
    for ref in p.images + p.links:
        if ref.startswith("#"):
            assert ref[1:] in p.ids, ref
        else:
            assert (report_dir / ref).is_file(), ref
    for f in (report_dir / "figures").glob("*.svg"):
        assert f.stat().st_size > 200, f


def test_a_failed_report_never_replaces_a_good_one(corpus, tmp_path):
    # labeled descriptions only and no instructions: a quick report
    small = dataclasses.replace(corpus, descriptions={corpus.labeled_name: corpus.labeled}, instructions=None)
    out = tmp_path / "rep"
    write_report(small, out, renderer=FakeRenderer())
    good = (out / "index.html").read_text()
    with pytest.raises(RuntimeError, match="renderer died"):
        write_report(small, out, renderer=FakeRenderer(fail_after=3))
    assert (out / "index.html").read_text() == good
    assert sorted(x.name for x in tmp_path.iterdir()) == ["rep"]  # no temporary folder left


def test_missing_parts_still_give_every_section(corpus, tmp_path):
    small = dataclasses.replace(corpus, descriptions={corpus.labeled_name: corpus.labeled}, instructions=None)
    p = parse(write_report(small, tmp_path / "r", renderer=FakeRenderer()))
    assert p.sections == list(SECTIONS)
    assert "No judged instructions" in p.text("accuracy")
    assert "needs judged instructions" in p.text("staged")
    assert "two training sets" in p.text("statistics")
    assert "No recognized descriptions" in p.text("recognizer")


def test_progress_is_reported(report_dir, report_progress):
    names = [s for s, _, _ in report_progress]
    assert "staged learning" in names and "statistics" in names
    staged = [(d, t) for s, d, t in report_progress if s == "staged learning"]
    assert staged[-1] == (28, 28)


@pytest.mark.slow
def test_cli_report_and_staged(shared_data, tmp_path):
    runner = CliRunner()
    r = runner.invoke(app, ["-q", "report", "--data", str(shared_data), "-o", str(tmp_path / "rep"),
                            "--repetitions", "1", "--jobs", "1"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "rep" / "index.html").is_file()
    r = runner.invoke(app, ["-q", "staged", "--data", str(shared_data), "-o", str(tmp_path / "runs.csv"),
                            "--repetitions", "2", "--sizes", "100,200", "--jobs", "1",
                            "--plot", str(tmp_path / "box.png")])
    assert r.exit_code == 0, r.output
    assert len((tmp_path / "runs.csv").read_text().splitlines()) == 1 + 2 * 2 * 2
    assert (tmp_path / "box.png").stat().st_size > 1000
    r = runner.invoke(app, ["staged", "--data", str(shared_data), "-o", str(tmp_path / "x.csv"), "--sizes", "a"])
    assert r.exit_code == 2 and "--sizes must be comma-separated integers" in r.output


def test_iterate_section_shows_a_study(corpus, tmp_path):
    import json

    import numpy as np

    from langboot.experiments.demo import run_demo
    from langboot.experiments.iterate import IterateSettings, IterateStudy, SpokenCorpus, experiment_ids, iterate
    from langboot.tasks.context import NBest

    demo = run_demo(seed=2, n_experiments=20)
    lab = demo.datasets["labeled"]
    words = lab.schema.word_names
    hyps, nbs = [], []
    for bag in lab.bags():
        true = tuple(sorted(bag, key=words.index))
        cands = (true[1:], true)  # the recognizer's first choice drops a word
        hyps.append(cands)
        nbs.append(NBest.from_hypotheses([(cands[0], 0.6), (cands[1], 0.4)], words))
    spoken = SpokenCorpus(lab, tuple(h[1] for h in hyps), tuple(hyps), tuple(nbs), np.zeros(len(hyps), dtype=int),
                          experiment_ids(lab, 20), demo.instructions, demo.corpus)
    runs = {k: iterate(spoken, IterateSettings(rounds=1, lam=1.0, soft=k == "soft")) for k in ("hard", "soft")}
    out = tmp_path / "it"
    (out / "iterate").mkdir(parents=True)
    (out / "iterate" / "study.json").write_text(json.dumps(to_jsonable(IterateStudy(runs, {}))))
    small = dataclasses.replace(corpus, descriptions={corpus.labeled_name: corpus.labeled}, instructions=None)
    p = parse(write_report(small, tmp_path / "r", renderer=FakeRenderer(), iterated=out))
    assert p.sections == list(SECTIONS)
    text = p.text("iterate")
    for s in ("Rounds, hard variant", "Rounds, soft variant", "1-best", "transcriptions", "bag errors", "hard"):
        assert s in text
    assert "iterate" not in p.notes
