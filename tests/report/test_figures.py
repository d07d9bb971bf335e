"""Structure figures: grouping, comparison styles, rendering (real graphviz and a fake)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from langboot.bn import Structure, WordAffordanceModel
from langboot.errors import ExternalToolError
from langboot.report import figures as F
from tests.helpers import IN_CI, tiny_dataset


class FakeRenderer:
    """Records what it was asked to draw; returns a tiny valid SVG."""

    def __init__(self):
        self.calls = []

    def render(self, source: str, fmt: str) -> bytes:
        self.calls.append((source, fmt))
        return b'<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"></svg>'


@pytest.fixture(scope="module")
def models(corpus, conditions):
    """The session's networks, plus one learned on every 13th description (a sparse structure)."""
    return {
        "labeled": conditions.model("labeled", "with_affordances"),
        "recognized": conditions.model("recognized", "with_affordances"),
        "baseline": conditions.model("labeled", "without_affordances"),
        "small": WordAffordanceModel().fit(corpus.labeled.subset(np.arange(0, 1270, 13))),
    }


@pytest.mark.parametrize("name", ["labeled", "recognized", "baseline", "small"])
def test_groups_cover_every_word_exactly_once(models, name):
    m = models[name]
    groups = F.word_groups(m)
    words = [w for ws in groups.values() for w in ws]
    assert sorted(words) == sorted(m.schema_.word_names)
    assert len(words) == len(set(words))
    for parents, ws in groups.items():
        for w in ws:
            assert m.structure_.parents_of(w) == parents
    text = F.format_groups(m)
    assert len(text.splitlines()) == len(groups)
    for w in m.schema_.word_names:
        assert sum(line.split(": ", 1)[1].split().count(w) for line in text.splitlines()) == 1


def test_groups_are_ordered_by_parent_set_size(models):
    m = models["labeled"]
    sizes = [len(k) for k in F.word_groups(m)]
    assert sizes == sorted(sizes)


def test_network_graph_fills_affordances_only(models):
    m = models["labeled"]
    src = F.network_graph(m).source
    for a in m.schema_.affordance_names:
        assert f"{a} [fillcolor=\"{F.AFFORDANCE_FILL}\"" in src
    for w in ("the", "rises", "ball"):
        assert f"{w} [fillcolor=white" in src
    assert src.count("->") == len(m.structure_.arcs)
    aff = F.affordance_graph(m).source
    n_aff_arcs = sum(1 for _, c in m.structure_.arcs if m.schema_[c].kind == "affordance")
    assert aff.count("->") == n_aff_arcs


def test_comparison_styles():
    schema = tiny_dataset().schema
    a = Structure.from_parents({"Action": [], "ObjVel": ["Action"], "grasps": ["Action"], "rolls": ["ObjVel"],
                                "the": []}, schema)
    b = Structure.from_parents({"Action": [], "ObjVel": ["Action"], "grasps": ["Action"], "rolls": [],
                                "the": ["ObjVel"]}, schema)
    diff = F.arc_differences(a, b)
    assert diff == {"both": [("Action", "ObjVel"), ("Action", "grasps")], "first": [("ObjVel", "rolls")],
                    "second": [("ObjVel", "the")]}
    src = F.comparison_graph(a, b, schema, ("A", "B")).source
    assert 'ObjVel -> rolls [color="#1f5fbf" penwidth=1.6 style=dashed]' in src
    assert 'ObjVel -> the [color="#c0392b" penwidth=2.0 style=dotted]' in src
    assert "Action -> grasps [color=black penwidth=1.2 style=solid]" in src
    assert "only A" in src and "only B" in src
    styles = {tuple(sorted(s.items())) for s in F.COMPARISON_STYLES.values()}
    assert len(styles) == 3  # three distinct styles


def test_write_graph_with_fake_renderer(tmp_path, models):
    fake = FakeRenderer()
    paths = F.write_graph(F.group_graph(("Action",), ["taps", "tapped"]), tmp_path / "g", fake, ("svg", "png"))
    assert paths["dot"].read_text().startswith("digraph")
    assert [f for _, f in fake.calls] == ["svg", "png"]
    assert paths["svg"].read_bytes().startswith(b"<svg")


def _need_dot():
    if shutil.which("dot") is None:
        if IN_CI:
            pytest.fail("CI needs Graphviz's dot (apt-get install graphviz)")
        pytest.skip("Graphviz's dot is not installed")


def test_real_graphviz_renders_svg_and_png(tmp_path, models):
    _need_dot()
    paths = F.write_graph(F.network_graph(models["small"]), tmp_path / "net", F.GraphvizRenderer(), ("svg", "png"))
    svg = paths["svg"].read_text()
    assert "<svg" in svg and ">Action<" in svg and ">rises<" in svg
    assert paths["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_missing_graphviz_names_the_install_command(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))  # no dot on this PATH
    r = F.GraphvizRenderer()
    with pytest.raises(ExternalToolError, match="apt-get install graphviz"):
        r.check()
    with pytest.raises(ExternalToolError, match="apt-get install graphviz"):
        r.render("digraph { a -> b }", "svg")


def test_histogram_and_boxplots(tmp_path):
    from langboot.evaluation.staged import StagedResult, StagedRun

    p = F.word_histogram({"the": 10, "ball": 3, "rolls": 0}, tmp_path / "h", n_examples=10)
    assert p["svg"].read_text().count("<svg") == 1
    assert p["png"].read_bytes()[:4] == b"\x89PNG"
    runs = tuple(StagedRun(d, "with_affordances", s, r, 0.5 + 0.01 * r, 1.0 * (r % 2), 0)
                 for d in ("labeled", "recognized") for s in (10, 20) for r in range(4))
    p = F.staged_boxplots(StagedResult(runs, 0, (10, 20), 4), tmp_path / "b", formats=("png",))
    assert p["png"].stat().st_size > 1000


def test_langboot_structure_prints_the_same_groups(models, tmp_path):


    m = models["labeled"]
    m.save(tmp_path / "m.json")
    from tests.helpers import cli_json

    groups = {tuple(g["parents"]): g["words"] for g in cli_json("structure", "--model", tmp_path / "m.json")["groups"]}
    assert groups == F.word_groups(m)
