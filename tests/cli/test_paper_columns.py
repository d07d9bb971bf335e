"""The paper's figures beside ours in `reproduce`, `tables`, `speech score` and the report.

Each JSON document carries a ``paper`` part (the citation and one record per published
figure: ours, the paper's, the difference, whether they agree, the documented reason);
the text output shows the same side by side. The values are checked against
langboot.data.paper, not against copies of them.
"""

from __future__ import annotations

import re

import pytest

from langboot.data.paper import load_paper
from tests.helpers import cli_document, run_cli

PAPER = load_paper()


def _figures(doc) -> dict[str, dict]:
    paper = doc["paper"]
    assert paper["doi"] == PAPER.citation.doi and paper["citation"] == str(PAPER.citation)
    return {f["key"]: f for f in paper["figures"]}


def test_reproduce_json_has_the_paper_beside_table6(shared_data):
    doc = cli_document("reproduce", "--data", shared_data)
    figures = _figures(doc)
    assert set(figures) == {f"table6.{d}.{t}.{m}" for d, t, m in PAPER.table6}
    scores = {(s["descriptions"], s["topology"]): s for s in doc["result"]["scores"]}
    for (d, t, m), printed in PAPER.table6.items():
        f = figures[f"table6.{d}.{t}.{m}"]
        ours = scores[(d, t)][m]
        assert (f["paper_text"], f["paper"], f["ours"]) == (printed.text, printed.value, ours)
        assert f["difference"] == pytest.approx(ours - printed.value)
        assert f["agrees"] == (printed.format(ours) == printed.text)
    odd = figures["table6.labeled.without_affordances.hard"]
    assert (odd["ours_text"], odd["paper_text"], odd["agrees"]) == ("0.72", "0.71", False)
    assert odd["note"] == PAPER.difference("table6.labeled.without_affordances.hard").why


def test_reproduce_text_shows_ours_paper_and_difference(shared_data):
    r = run_cli("reproduce", "--data", shared_data)
    assert r.exit_code == 0, r.output
    assert "Table VI beside the paper" in r.stdout
    row = next(line for line in r.stdout.splitlines() if "labeled, without affordances, hard" in line)
    assert re.search(r"0\.72\s*│\s*0\.71\s*│\s*\+0\.0070\s*│\s*≠ \[1\]", row), row
    assert "[1] 38 of the 53 judged instructions" in r.stdout
    assert "7 of 8 agree with the paper" in r.stdout and PAPER.citation.doi in r.stdout
    assert max(len(line) for line in r.stdout.splitlines() if not line.startswith("files:")) <= 100


def test_tables_json_and_text_beside_the_paper(shared_data):
    doc = cli_document("tables", "--data", shared_data)
    figures = _figures(doc)
    assert len([k for k in figures if k.startswith("table4.")]) == 2 * 6 * 7
    assert len([k for k in figures if k.startswith("table5.")]) == 2 * (6 * 3 + 3)
    assert all(f["agrees"] for f in figures.values())
    cell = figures["table4.labeled.big rolling.green1 big circle"]
    assert (cell["ours_text"], cell["paper_text"]) == ("tap 0.12*", "tap 0.12*")
    # a probability of 0.0079 prints as 0.01 (the paper's rule), not as a dash
    small = figures["table4.labeled.moving green.green1 big circle"]
    assert small["ours"] == pytest.approx(0.0079, abs=5e-5) and small["ours_text"] == "grasp 0.01"
    score = figures["table5.recognized.tapping box slides.score"]
    assert (score["ours_text"], score["paper_text"]) == ("3.283E-04*", "3.283E-04*")

    r = run_cli("tables", "--data", shared_data)
    assert r.exit_code == 0, r.output
    for name in ("labeled", "recognized"):
        assert f"Table IV ({name}) as published ({PAPER.citation.short})" in r.stdout
        assert f"Table V ({name}) as published" in r.stdout
        assert f"Table IV ({name}) beside the paper: 42 of 42 figures agree" in r.stdout
        assert f"Table V ({name}) beside the paper: 21 of 21 figures agree" in r.stdout
    assert "2.868E-04*" in r.stdout  # the paper's own precision
    assert max(len(line) for line in r.stdout.splitlines()) <= 100
    md = run_cli("tables", "--data", shared_data, "--format", "markdown").stdout
    assert "- Table V (labeled) beside the paper: 21 of 21 figures agree" in md


def test_speech_score_beside_the_paper(shared_data):
    doc = cli_document("speech", "score", "--data", shared_data)
    figures = _figures(doc)
    assert set(figures) == {f"recognizer.{k}" for k in PAPER.recognizer.figures()}
    assert doc["result"]["paper"]["bag_correct"] == PAPER.recognizer.bag_correct.value == 0.827
    f = figures["recognizer.bag_correct"]
    assert (f["label"], f["ours_text"], f["paper_text"], f["agrees"]) == ("authors: bags: correct", "82.3%",
                                                                          "82.7%", False)
    assert f["difference"] == pytest.approx(doc["result"]["authors"]["bag_correct"] - 0.827)
    assert figures["recognizer.vocabulary_correct"]["agrees"]
    assert figures["recognizer.word_accuracy"]["ours_text"] == "n/a"
    r = run_cli("speech", "score", "--data", shared_data)
    assert r.exit_code == 0, r.output
    assert "Beside the paper (Sec. V-C)" in r.stdout and "-0.37 pt" in r.stdout
    assert "4 of 9 agree with the paper" in r.stdout
