"""Our results beside the paper's (langboot.experiments.paper) on the authors' data.

Each comparison must carry the paper's figure exactly as published (from
langboot.data.paper), ours printed the same way, and a note exactly where the
difference is documented.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from langboot.data.paper import load_paper
from langboot.experiments import paper_conditions
from langboot.experiments.paper import (
    FLAT_SHARE,
    compare_accuracy,
    compare_figure,
    compare_recognizer,
    compare_staged,
    compare_statistics,
    compare_structure,
    comparison_frame,
)

PAPER = load_paper()


def test_accuracy_comparison(conditions):
    rows = {c.key: c for c in compare_accuracy(conditions)}
    assert len(rows) == 8
    for (data, topology, measure), printed in PAPER.table6.items():
        c = rows[f"table6.{data}.{topology}.{measure}"]
        ours = getattr(conditions.get(data, topology), measure)
        assert (c.paper_text, c.paper, c.ours, c.ours_text) == (printed.text, printed.value, ours,
                                                                printed.format(ours))
        assert c.difference == pytest.approx(ours - printed.value, abs=1e-12)
    odd = rows["table6.labeled.without_affordances.hard"]
    assert (odd.ours_text, odd.paper_text, odd.agrees) == ("0.72", "0.71", False)
    assert odd.note.startswith("38 of the 53")
    assert [k for k, c in rows.items() if not c.agrees] == ["table6.labeled.without_affordances.hard"]
    assert all(c.note == "" for c in rows.values() if c.agrees)


def test_extra_training_sets_have_no_paper_figure(corpus):
    result = paper_conditions(corpus, extra={"again": corpus.labeled.subset(range(300))})
    assert {c.key.split(".")[1] for c in compare_accuracy(result)} == {"labeled", "recognized"}


def test_comparison_frame(conditions):
    frame = comparison_frame(compare_accuracy(conditions))
    assert list(frame.columns) == ["label", "ours", "paper", "difference", "agrees", "note"]
    assert frame.loc["table6.labeled.with_affordances.soft", "paper"] == "0.90"
    assert frame["agrees"].sum() == 7


def test_statistics_comparison(conditions):
    from langboot.evaluation.statistics import analyse_scores

    rows = {c.key: c for c in compare_statistics(analyse_scores(dict(conditions.evaluations)))}
    assert set(rows) == {"statistics.soft.data", "statistics.soft.topology", "statistics.hard.data",
                         "statistics.hard.topology"}
    assert all(c.agrees for c in rows.values())
    assert (rows["statistics.soft.data"].ours_text, rows["statistics.soft.data"].paper_text) == ("5.361e-9",) * 2
    assert rows["statistics.hard.topology"].ours_text == "0.002"
    hard_data = rows["statistics.hard.data"]
    assert hard_data.paper_text == "not significant" and math.isnan(hard_data.paper)
    assert hard_data.ours == pytest.approx(0.1745, abs=1e-4)


def test_recognizer_comparison(corpus):
    from langboot.speech.scoring import bag_scores, pair_rows

    pairs = pair_rows(corpus.labeled, corpus.recognized)
    rec = corpus.recognized.bags()
    rows = {c.key: c for c in compare_recognizer(bag_scores(corpus.labeled.bags(), [rec[i] for i in pairs]))}
    assert len(rows) == len(PAPER.recognizer.figures())
    want = {"bag_correct": "82.3%", "bag_false_rejection": "9.2%", "bag_false_acceptance": "8.5%",
            "vocabulary_correct": "96.8%", "vocabulary_false_rejection": "1.6%",
            "vocabulary_false_acceptance": "1.5%", "utterances_per_false_acceptance": "1.3",
            "utterances_per_false_rejection": "1.2", "word_accuracy": "n/a"}
    assert {k.removeprefix("recognizer."): c.ours_text for k, c in rows.items()} == want
    for k, c in rows.items():
        assert c.agrees == (PAPER.difference(k) is None), k
        assert bool(c.note) == (not c.agrees), k


def test_structure_comparison(conditions, corpus):
    parents = {d: {n: conditions.model(d).structure_.parents_of(n) for n in conditions.model(d).schema_.names}
               for d in ("labeled", "recognized")}
    rows = compare_structure(parents, {"labeled": corpus.labeled, "recognized": corpus.recognized})
    assert {c.id for c in rows} == {f.id for f in PAPER.structure}
    # a finding about both networks is held against each
    both = [c for c in rows if c.id == "grasp-words-on-handvel"]
    assert [(c.data, c.holds) for c in both] == [("labeled", True), ("recognized", False)]
    assert "picking" not in both[1].held and both[1].note.startswith('In our recognized network "picking"')
    failing = {c.id for c in rows if not c.holds}
    assert failing == {k.removeprefix("structure.") for k in PAPER.differences if k.startswith("structure.")}
    assert all(c.note for c in rows if not c.holds) and not any(c.note for c in rows if c.holds)
    # only the labeled network: the findings about the recognized one are left out
    only = compare_structure({"labeled": parents["labeled"]})
    assert {c.data for c in only} == {"labeled"} and all(c.holds for c in only)


@pytest.mark.slow
def test_staged_comparison(corpus):
    """Seed 0 as `langboot staged`: every run's sample depends only on (seed, data, size,
    repetition), so running the sizes 100 and 300 alone gives the full run's medians; at
    1270 all repetitions are the same run."""
    from langboot.evaluation.staged import StagedResult, staged_learning

    data = {"labeled": corpus.labeled, "recognized": corpus.recognized}
    small = staged_learning(data, corpus.instructions, sizes=(100, 300), repetitions=50, seed=0, n_jobs=1)
    full = staged_learning(data, corpus.instructions, sizes=(1270,), repetitions=2, seed=0, n_jobs=1)
    for d in data:
        for m in ("soft", "hard"):
            assert np.ptp(full.scores(d, "with_affordances", 1270, m)) == 0  # "no variation can be seen"
    both = StagedResult(small.runs + full.runs, 0, (100, 300, 1270), 50)
    rows = {c.key: c for c in compare_staged(both)}
    assert not rows["staged.sizes"].agrees and rows["staged.repetitions"].agrees  # sizes: only 3 of 7 run
    flat = {k.removeprefix("staged.flat-above-300."): (c.ours_text, round(c.ours, 2), c.agrees)
            for k, c in rows.items() if k.startswith("staged.flat")}
    assert flat == {
        "labeled.soft": ("0.68 / 0.84 / 0.90", 0.74, True), "labeled.hard": ("0.80 / 0.94 / 0.94", 1.0, True),
        "recognized.soft": ("0.43 / 0.51 / 0.64", 0.4, False),
        "recognized.hard": ("0.55 / 0.69 / 0.81", 0.54, False),
    }
    note = PAPER.difference("staged.flat-above-300")
    assert note is not None
    assert all(x in note.why for text, _, _ in flat.values() for x in text.split(" / "))
    assert rows["staged.flat-above-300.recognized.soft"].note == note.why
    assert 0.54 < FLAT_SHARE < 0.74


def test_compare_figure_lookup_and_errors():
    c = compare_figure("recognizer.bag_correct", 0.827)
    assert (c.agrees, c.note, c.source) == (True, "", PAPER.recognizer.source)
    assert compare_figure("recognizer.word_accuracy", None).ours_text == "n/a"
    with pytest.raises(KeyError, match="pass printed="):
        compare_figure("statistics.soft.data", 1e-9)
