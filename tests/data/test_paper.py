"""The paper's figures as data (langboot.data.paper), and our figures held against them.

The first half checks the transcription itself: the file loads into immutable records,
bad files give errors naming the file and field, and the paper's own tables are
internally consistent (a Table V score is the recognizer probability times the sum of
its column; a bold Table IV cell is the largest of its column). The second half computes
our figures on the authors' data (../shared) and compares them at the precision the
paper prints: each either agrees, or equals the documented difference of
``Paper.differences`` -- never both, so an undocumented change fails either way.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from langboot.data.paper import Paper, Printed, Table4Cell, load_paper
from langboot.errors import DataFormatError


@pytest.fixture(scope="module")
def paper() -> Paper:
    return load_paper()


def expect(paper: Paper, key: str, theirs: str, ours: str) -> None:
    """Our figure (printed the paper's way) agrees with the paper's, or equals the documented difference."""
    diff = paper.difference(key)
    if diff is None:
        assert ours == theirs, f"{key}: ours {ours}, paper {theirs}, and no documented difference"
    else:
        assert diff.paper == theirs, f"{key}: the difference quotes the paper as {diff.paper}"
        assert ours == diff.langboot != theirs, f"{key}: ours {ours}, documented {diff.langboot}"


# -- the transcription ------------------------------------------------------------------


def test_citation_and_sources(paper):
    c = paper.citation
    assert c.authors[0] == "Giampiero Salvi" and len(c.authors) == 4
    assert (c.volume, c.number, c.year, c.doi) == (42, 3, 2012, "10.1109/TSMCB.2011.2172420")
    assert "Salvi, Luis Montesano" in str(c) and "pp. 660–671" in str(c)
    # every record says where in the paper it comes from
    sources = [paper.table6_source, paper.recognizer.source, paper.staged.source, paper.dataset.source]
    sources += [t.source for t in paper.table4.values()] + [t.source for t in paper.table5.values()]
    sources += [t.source for t in paper.statistics] + [f.source for f in paper.structure]
    assert all(re.search(r"Sec\. [IVX]+|Table [IVX]+|tab:", s) for s in sources), sources


def test_records_are_immutable(paper):
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper.citation.year = 2013  # type: ignore[misc]
    with pytest.raises(TypeError):
        paper.table6[("labeled", "with_affordances", "soft")] = Printed.parse("1.00")  # type: ignore[index]
    with pytest.raises(TypeError):
        paper.differences["x"] = None  # type: ignore[index]
    assert load_paper() is paper  # read once


def test_printed_formats_at_the_papers_precision():
    assert Printed.parse("0.71").format(0.7169811320754716) == "0.72"
    assert Printed.parse("0.70").agrees(0.6981132075471698)
    sci = Printed.parse("9.261E-05")
    assert (sci.value, sci.digits, sci.format(9.2608e-05), sci.format(9.2614e-05)) == (9.261e-05, 3, "9.261E-05",
                                                                                        "9.261E-05")
    assert not sci.agrees(9.2625e-05)
    assert Printed.parse("0.0", style="sci").agrees(0.0) and not Printed.parse("0.0", style="sci").agrees(1e-9)
    assert Printed.parse("5.361e-9").format(5.3614e-9) == "5.361e-9"
    pct = Printed.parse("8.9%")
    assert (pct.value, pct.format(0.0918394828979262)) == (0.089, "9.2%")
    assert Printed.parse("0.002").difference(0.001944414054574539) == pytest.approx(-5.56e-05, abs=1e-7)
    with pytest.raises(ValueError, match="must look like"):
        Printed.parse("about 0.7")


def test_table4_cells():
    assert Table4Cell.parse("-").dash
    cell = Table4Cell.parse("grasp 0.30*")
    assert (cell.action, cell.p.value, cell.best) == ("grasp", 0.30, True)  # type: ignore[union-attr]
    assert cell.agrees("grasp", 0.29699) and not cell.agrees("tap", 0.29699) and not cell.agrees("grasp", 0.2949)
    # a dash is a probability that prints as 0.00 at two decimals; 0.005 already prints as 0.01
    assert Table4Cell.parse("-").agrees("tap", 0.0049) and not Table4Cell.parse("-").agrees("tap", 0.0051)
    with pytest.raises(ValueError, match="Table IV cell"):
        Table4Cell.parse("grasp")


def test_table5_scores_are_recognizer_p_times_column_sums(paper):
    """The paper's own arithmetic checks the transcription of every Table V number."""
    def half_ulp(x: Printed) -> float:  # the largest rounding error of a printed figure
        return 0.0 if x.value == 0 else 0.5 * 10.0 ** (np.floor(np.log10(x.value)) - x.digits)

    for t in paper.table5.values():
        for j, (p, score) in enumerate(zip(t.recognizer_p, t.scores, strict=True)):
            column = [row[j] for row in t.cells]
            slack = p.value * sum(half_ulp(c) for c in column) + half_ulp(score)
            assert abs(p.value * sum(c.value for c in column) - score.value) <= slack, (t.caption, t.hypotheses[j])
        assert t.best == t.hypotheses[int(np.argmax([s.value for s in t.scores]))] == "tapping box slides"


def test_table4_bold_cells_are_column_maxima(paper):
    for t in paper.table4.values():
        for j, text in enumerate(t.inputs):
            column = [row[j] for row in t.cells]
            bold = [c for c in column if c.best]
            shown = [c.p.value for c in column if c.p is not None]
            if not shown:
                assert not bold and t.best(text) is None
                continue
            assert len(bold) == 1 and bold[0].p.value == max(shown), (t.caption, text)  # type: ignore[union-attr]
    # the paper's remark: every pair is impossible for "ball sliding" in (a), not in (b)
    assert paper.table4["labeled"].best("ball sliding") is None
    assert paper.table4["recognized"].best("ball sliding") == "green2 small box"


def test_differences_name_real_figures(paper):
    for key, d in paper.differences.items():
        assert d.paper != d.langboot and len(d.why) > 40, key
        section, _, rest = key.partition(".")
        if section == "structure":
            assert paper.finding(rest)
        elif section == "table6":
            assert paper.accuracy(*rest.split(".")).text == d.paper
        elif section == "recognizer":
            assert paper.recognizer.figures()[rest].text == d.paper
        elif section == "dataset":
            assert str(getattr(paper.dataset, rest)) == d.paper
        else:
            assert section == "staged" and rest in {o.id for o in paper.staged.observations}


def _broken(tmp_path, old: str, new: str):
    text = load_paper().path.read_text(encoding="utf-8")
    assert old in text
    p = tmp_path / "paper.toml"
    p.write_text(text.replace(old, new, 1), encoding="utf-8")
    return p


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('soft = "0.68"', "soft = 0.68", r"table6\.labeled\.without_affordances\.soft: must be str"),
        ('hard = "0.71"', 'hard = "0,71"', r"table6\.labeled\.without_affordances\.hard: must be str|must look like"),
        ('"grasp 0.18",  ', "", r"table4\.labeled\.rows\[2\]: must be a list of 7 strings"),
        ("format_version = 1", "format_version = 2", "unknown version 2"),
        ('check = "no_parents"', 'check = "looks_fine"', r"structure\[0\]\.check: must be one of"),
        ('doi = "10.1109/TSMCB.2011.2172420"', "", r"citation\.doi: missing"),
        ("[staged]", "[staged", "not valid TOML"),
    ],
)
def test_bad_files_name_the_file_and_field(tmp_path, old, new, match):
    path = _broken(tmp_path, old, new)
    with pytest.raises(DataFormatError, match=match) as info:
        load_paper(path)
    assert str(path) in str(info.value)


def test_unreadable_file(tmp_path):
    with pytest.raises(DataFormatError, match="not found|cannot read"):
        load_paper(tmp_path / "absent.toml")


# -- our figures on the authors' data against the paper's -------------------------------


@pytest.fixture(scope="module")
def networks(conditions):
    """The four networks by (descriptions, topology), from the session fixture."""
    return conditions.models


@pytest.fixture(scope="module")
def evaluations(conditions):
    return dict(conditions.evaluations)


def test_dataset_facts(paper, corpus):
    d = paper.dataset
    assert len(corpus.labeled) == len(corpus.recognized) == d.descriptions
    assert d.descriptions == d.experiments * d.descriptions_per_experiment
    assert len(corpus.schema.word_names) == d.vocabulary_size
    expect(paper, "dataset.instructions", str(d.instructions), str(len(corpus.instructions)))


def test_table6(paper, evaluations):
    for (data, topology, measure), printed in paper.table6.items():
        ours = getattr(evaluations[(data, topology)], measure)
        expect(paper, f"table6.{data}.{topology}.{measure}", printed.text, printed.format(ours))
    # the documented cell: 38 of 53 instructions
    assert evaluations[("labeled", "without_affordances")].hard_scores.sum() == 38


def test_table4(paper, networks):
    from langboot.tasks import TableObject, action_object_table

    for data, table in paper.table4.items():
        model = networks[(data, "with_affordances")]
        objects = [TableObject.parse(o, model.schema_) for o in table.objects]
        probs, _ = action_object_table(model, objects, list(table.inputs))  # (inputs, objects, actions)
        actions = model.schema_["Action"].values
        for j, text in enumerate(table.inputs):
            for i, obj in enumerate(table.objects):
                a = int(np.argmax(probs[j, i]))
                cell = table.cells[i][j]
                assert cell.agrees(actions[a], probs[j, i, a]), (data, text, obj, actions[a], probs[j, i, a])
            best = np.unravel_index(int(np.argmax(probs[j])), probs[j].shape)
            ours = table.objects[best[0]] if probs[j][best] > 0 else None
            assert ours == table.best(text), (data, text)


def test_table5(paper, networks):
    from langboot.tasks import rescore

    for data, table in paper.table5.items():
        result = rescore(networks[(data, "with_affordances")], list(table.objects), list(table.nbest))
        for j, h in enumerate(result.hypotheses):
            for i, p in enumerate(h.per_object):
                assert table.cells[i][j].agrees(p), (data, h.words, table.objects[i], p)
            assert table.scores[j].agrees(h.score), (data, h.words, h.score)
        assert result.best is not None and result.best.hypothesis.text == table.best


def test_statistics(paper, evaluations):
    from langboot.evaluation.statistics import analyse_scores

    stats = analyse_scores(evaluations)
    for t in paper.statistics:
        ours = getattr(stats, t.response).p_value(t.term)
        assert t.agrees(ours), (t.response, t.term, ours, t.p)


def test_recognizer_scores_of_the_authors_files(paper, corpus):
    from langboot.speech.scoring import bag_scores, pair_rows

    pairs = pair_rows(corpus.labeled, corpus.recognized)
    rec = corpus.recognized.bags()
    b = bag_scores(corpus.labeled.bags(), [rec[i] for i in pairs], vocabulary_size=len(corpus.schema.word_names))
    per_utterance = b.vocabulary_size  # counts per utterance = rate x vocabulary size
    ours = {
        "bag_correct": b.correct, "bag_false_rejection": b.false_rejection,
        "bag_false_acceptance": b.false_acceptance, "vocabulary_correct": b.vocabulary_accuracy,
        "vocabulary_false_rejection": b.vocabulary_false_rejection,
        "vocabulary_false_acceptance": b.vocabulary_false_acceptance,
        "utterances_per_false_acceptance": 1 / (b.vocabulary_false_acceptance * per_utterance),
        "utterances_per_false_rejection": 1 / (b.vocabulary_false_rejection * per_utterance),
    }
    for key, printed in paper.recognizer.figures().items():
        if key == "word_accuracy":  # the authors' files hold bags: no word order to align
            expect(paper, "recognizer.word_accuracy", printed.text, "n/a")
            continue
        expect(paper, f"recognizer.{key}", printed.text, printed.format(ours[key]))


def test_recognizer_worked_example(paper):
    """tab:recexample: 3 substitutions and 1 insertion; 2 false rejections and 1 false acceptance."""
    from langboot.speech.scoring import bag_scores, word_accuracy

    ex = paper.recognizer.example
    ref, hyp = ex.reference.split(), ex.recognized.split()
    acc = word_accuracy([ref], [hyp])
    assert (acc.substitutions, acc.insertions, acc.deletions) == (ex.substitutions, ex.insertions, ex.deletions)
    assert sorted(set(ref) - set(hyp)) == list(ex.false_rejections)
    assert sorted(set(hyp) - set(ref)) == list(ex.false_acceptances)
    bag = bag_scores([frozenset(ref)], [frozenset(hyp)])
    # 10 distinct words in either bag (the paper's bag rows): 7 correct, 2 rejected, 1 accepted
    assert (bag.correct, bag.false_rejection, bag.false_acceptance) == pytest.approx((0.7, 0.2, 0.1))


def _parents(model) -> dict[str, tuple[str, ...]]:
    return {n: model.structure_.parents_of(n) for n in model.schema_.names}


def test_structure_findings(paper, networks, corpus):
    parents = {d: _parents(networks[(d, "with_affordances")]) for d in ("labeled", "recognized")}
    for f in paper.structure:
        datas = ("labeled", "recognized") if f.data == "both" else (f.data,)
        if f.about_data:
            assert all(f.holds_in(corpus.get(d)) for d in datas), f.id
            continue
        held = " ".join(" ".join(f.holds_for(parents[d], labeled=parents["labeled"])) for d in datas)
        full = " ".join(" ".join(f.expected()) for _ in datas)
        diff = paper.difference(f"structure.{f.id}")
        if diff is None:
            assert held == full, f"{f.id}: holds for {held!r} only, and no documented difference"
        else:
            # a finding on both networks that differs is documented for the one that differs
            ours = " ".join(f.holds_for(parents["recognized"], labeled=parents["labeled"]))
            assert (ours, " ".join(f.expected())) == (diff.langboot, diff.paper), f.id
            if f.data == "both":
                assert f.holds_for(parents["labeled"], labeled=parents["labeled"]) == f.expected(), f.id


def test_structure_checks_can_fail(paper):
    """The checks are not vacuous: a network with every word on Action fails them all."""
    names = list(paper.finding("non-referential-labeled").words) + ["grasps", "small", "is", "rolls", "ball"]
    flat = {w: ("Action",) for w in names} | {"Color": (), "ObjVel": ("Color",)}
    assert paper.finding("non-referential-labeled").holds_for(flat) == ()
    assert paper.finding("color-unlinked").holds_for(flat) == ()
    assert paper.finding("horizontal-rolls-ball-switched").holds_for(flat, labeled={"rolls": ("Shape",),
                                                                                    "ball": ("Shape",)}) == ()


def test_staged_sizes(paper, corpus):
    """The sizes are ours by default; the medians are checked in tests/experiments/test_paper.py."""
    from langboot.evaluation.staged import default_sizes

    assert default_sizes(len(corpus.labeled)) == paper.staged.sizes
    assert paper.staged.repetitions == 50
