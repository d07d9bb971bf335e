"""The example tables (paper Tables IV and V) against the core inference."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from typer.testing import CliRunner

from langboot.cli import app
from langboot.report import tables as T
from langboot.tasks import TableObject, action_object_table, rescore


@pytest.fixture(scope="module")
def cli_json(shared_data):
    result = CliRunner().invoke(app, ["tables", "--data", str(shared_data), "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["command"] == "tables"
    return doc["result"]


def test_json_shape(cli_json):
    assert set(cli_json) == {"table4", "table5"}
    for name in ("labeled", "recognized"):
        t4 = cli_json["table4"][name]
        assert [e["input"] for e in t4] == list(T.PAPER_INPUTS)
        for e in t4:
            assert set(e) == {"input", "rows", "best"}
            assert [r["object"] for r in e["rows"]] == list(T.PAPER_OBJECTS)
            for r in e["rows"]:
                assert set(r) == {"object", "action", "p"}
        t5 = cli_json["table5"][name]
        assert set(t5) == {"hypotheses", "best"}
        for h, (words, p) in zip(t5["hypotheses"], T.PAPER_NBEST, strict=True):
            assert set(h) == {"words", "asr_p", "per_object", "score"}
            assert h["words"] == words and h["asr_p"] == p
            assert [o["object"] for o in h["per_object"]] == list(T.PAPER_OBJECTS)


@pytest.mark.parametrize("name", ["labeled", "recognized"])
def test_table4_matches_core_inference(cli_json, models, corpus, name):
    model = models[name]
    objs = [TableObject.parse(o, corpus.schema) for o in T.PAPER_OBJECTS]
    actions = corpus.schema["Action"].values
    for e in cli_json["table4"][name]:
        # one query per input, independently of the batch the table used
        probs, _ = action_object_table(model, objs, [e["input"]])
        P = probs[0]
        for o, row in enumerate(e["rows"]):
            assert row["p"] == pytest.approx(P[o].max(), rel=1e-12, abs=1e-15)
            assert row["action"] == actions[int(np.argmax(P[o]))]
        if P.max() == 0:
            assert e["best"] is None
        else:
            o, a = np.unravel_index(np.argmax(P), P.shape)
            assert e["best"] == {"object": str(objs[o]), "action": actions[a], "p": pytest.approx(P[o, a])}
            assert e["best"]["p"] == max(r["p"] for r in e["rows"])


@pytest.mark.parametrize("name", ["labeled", "recognized"])
def test_table5_matches_core_rescoring(cli_json, models, name):
    core = rescore(models[name], list(T.PAPER_OBJECTS), [f"{w}:{p}" for w, p in T.PAPER_NBEST])
    got = cli_json["table5"][name]
    for h, c in zip(got["hypotheses"], core.hypotheses, strict=True):
        assert h["score"] == pytest.approx(c.score, rel=1e-12)
        assert [o["p"] for o in h["per_object"]] == pytest.approx(list(c.per_object), rel=1e-12)
        # eq. 3: the score is the recognizer probability times the sum over objects
        assert h["score"] == pytest.approx(h["asr_p"] * sum(o["p"] for o in h["per_object"]))
    assert got["best"] == core.best.hypothesis.text
    assert got["best"] == max(got["hypotheses"], key=lambda h: h["score"])["words"]


def test_table4_probabilities_are_normalised_over_all_configurations(models, corpus):
    # p(a, F_o | W_s) sums to at most 1 over the objects on the table, and to 1 over
    # every (action, feature configuration): check the latter with all 24 objects.
    schema = corpus.schema
    everything = [
        TableObject.from_mapping({"Color": c, "Shape": s, "Size": z})
        for c in schema["Color"].values for s in schema["Shape"].values for z in schema["Size"].values
    ]
    t = T.table4(models["labeled"], everything, ["rises yellow"])
    probs, _ = action_object_table(models["labeled"], everything, ["rises yellow"])
    assert probs.sum() == pytest.approx(1.0)
    assert t[0].best.p == pytest.approx(probs.max())


def test_renderings_mark_best_and_dash_small(cli_json, models):
    tables = T.example_tables(models)
    text = T.render_text(tables)
    md = T.render_markdown(tables)
    tex = T.render_latex(tables)
    page = T.render_html(tables)
    for name in ("labeled", "recognized"):
        for e in cli_json["table4"][name]:
            if e["best"] is not None:
                cell = f"{e['best']['action']} {e['best']['p']:.2f}"
                assert f"{cell}*" in text
                assert f"**{cell}**" in md
                assert rf"\textbf{{{cell}}}" in tex
                assert re.search(rf'<td [^>]*class="[^"]*\bbest"[^>]*>{cell}</td>', page)
        winner = cli_json["table5"][name]["best"]
        assert f"**{winner}**" in md
    # in Table IV a probability below 0.01 is a dash, never "0.00"
    table4_text = text.split("Table V")[0]
    assert "0.00" not in table4_text
    n_small = sum(r["p"] < T.DASH_BELOW for es in cli_json["table4"].values() for e in es for r in e["rows"])
    assert n_small > 0 and table4_text.count(" - ") + table4_text.count(" -*") >= n_small
    assert max(len(line) for line in text.splitlines()) <= 100
    assert r"\begin{tabular}" in tex and tex.count(r"\begin{tabular}") == tex.count(r"\end{tabular}") == 4


def test_cli_text_formats(shared_data):
    runner = CliRunner()
    for fmt, marker in (("text", "Table IV (labeled)"), ("markdown", "| object "), ("latex", r"\toprule"),
                        ("html", "<table")):
        r = runner.invoke(app, ["tables", "--data", str(shared_data), "--format", fmt])
        assert r.exit_code == 0, r.output
        assert marker in r.stdout
    r = runner.invoke(app, ["tables", "--data", str(shared_data), "--format", "pdf"])
    assert r.exit_code == 2
    assert "Invalid value for '--format'" in r.output


def test_unknown_object_value_is_a_clear_error(models):
    from langboot.errors import UnknownValueError

    with pytest.raises(UnknownValueError, match="unknown object feature 'green'.*did you mean"):
        T.table4(models["labeled"], ["green big circle"], ["small grasped"])

