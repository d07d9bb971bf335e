"""Figures of the results: learned structures (graphviz) and plots (matplotlib).

Structure figures are built as graphviz ``Digraph`` objects (their DOT source is
written beside every picture) and rendered by a :class:`GraphRenderer`: the real one
runs Graphviz's ``dot``; tests can pass a fake. Plots use matplotlib's object API
(``Figure`` + the Agg canvas), so importing this module never changes the user's
matplotlib backend.
"""

from __future__ import annotations

import io
import re
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Protocol

from langboot.bn.model import WordAffordanceModel
from langboot.bn.structure import Structure
from langboot.data.conditions import Topology
from langboot.data.schema import Schema
from langboot.errors import ExternalToolError
from langboot.experiments.structure import word_groups

AFFORDANCE_FILL = "#cfe2f3"
INSTALL_GRAPHVIZ = "apt-get install graphviz (Debian/Ubuntu) or brew install graphviz (macOS)"

#: Arc styles of :func:`comparison_graph`: both networks, only the first, only the second.
COMPARISON_STYLES = {
    "both": {"color": "black", "style": "solid", "penwidth": "1.2"},
    "first": {"color": "#1f5fbf", "style": "dashed", "penwidth": "1.6"},
    "second": {"color": "#c0392b", "style": "dotted", "penwidth": "2.0"},
}


class GraphRenderer(Protocol):
    """Turns DOT source into an image."""

    def render(self, source: str, fmt: str) -> bytes:
        """The graph described by DOT ``source`` as ``fmt`` (e.g. ``"svg"``) bytes."""
        ...


class GraphvizRenderer:
    """Renders with Graphviz's ``dot`` program (Debian package ``graphviz``)."""

    def __init__(self, engine: str = "dot") -> None:
        self.engine = engine

    def check(self) -> None:
        """Make sure the Graphviz program exists.

        Raises
        ------
        ExternalToolError
            With the install command, when it does not.
        """
        if shutil.which(self.engine) is None:
            raise ExternalToolError(f"Graphviz's {self.engine!r} program was not found: {INSTALL_GRAPHVIZ}")

    def render(self, source: str, fmt: str) -> bytes:
        """The graph described by DOT ``source`` as ``fmt`` bytes, drawn by Graphviz.

        Raises
        ------
        ExternalToolError
            If Graphviz is missing or fails.
        """
        import graphviz

        try:
            return graphviz.Source(source, engine=self.engine).pipe(format=fmt)
        except graphviz.ExecutableNotFound:
            raise ExternalToolError(f"Graphviz's {self.engine!r} program was not found: {INSTALL_GRAPHVIZ}") from None
        except graphviz.CalledProcessError as exc:
            msg = (exc.stderr or b"").decode(errors="replace").strip()
            raise ExternalToolError(f"graphviz {self.engine} failed: {msg or exc}") from None


def _digraph(name: str, **graph_attr):
    import graphviz

    g = graphviz.Digraph(name)
    g.attr(fontname="Helvetica", **graph_attr)
    g.attr("node", fontname="Helvetica", fontsize="11")
    g.attr("edge", arrowsize="0.6")
    return g


def _affordance_node(g, name: str) -> None:
    g.node(name, shape="box", style="rounded,filled", fillcolor=AFFORDANCE_FILL)


def _word_node(g, name: str) -> None:
    g.node(name, shape="ellipse", style="filled", fillcolor="white")


def _structure(s: WordAffordanceModel | Structure) -> Structure:
    return s.structure_ if isinstance(s, WordAffordanceModel) else s


def network_graph(model: WordAffordanceModel, *, title: str | None = None):
    """The full network: affordance nodes filled, word nodes white.

    Affordance nodes form the left column (in K2 order), words the right.
    """
    schema, st = model.schema_, model.structure_
    g = _digraph("network", rankdir="LR", ranksep="1.6", nodesep="0.08", label=title or "", labelloc="t")
    with g.subgraph(name="cluster_affordances") as c:
        c.attr(label="affordances", style="dashed", color="grey")
        for a in schema.affordance_names:
            _affordance_node(c, a)
    with g.subgraph(name="words") as c:
        c.attr(rank="same")
        for w in schema.word_names:
            _word_node(c, w)
    for p, ch in st.arcs:
        g.edge(p, ch, color="#555555" if schema[ch].kind == "word" else "black")
    return g


def affordance_graph(model: WordAffordanceModel, *, title: str | None = None):
    """The affordance subnetwork: affordance nodes and the arcs among them."""
    schema, st = model.schema_, model.structure_
    g = _digraph("affordances", rankdir="TB", label=title or "", labelloc="t")
    for a in schema.affordance_names:
        _affordance_node(g, a)
    for p, ch in st.arcs:
        if schema[ch].kind == "affordance":
            g.edge(p, ch)
    return g


def format_groups(model: WordAffordanceModel) -> str:
    """The parent-set groups as text, one line per group."""
    lines = []
    for ps, ws in word_groups(model).items():
        lines.append("{" + ", ".join(ps) + "}: " + " ".join(ws))
    return "\n".join(lines) + "\n"


def group_slug(parents: Sequence[str]) -> str:
    """A file-name-safe name of a parent set (``"none"`` for the empty set)."""
    return "+".join(re.sub(r"[^A-Za-z0-9_-]", "_", p) for p in parents) or "none"


def group_graph(parents: Sequence[str], words: Sequence[str], *, title: str | None = None, per_row: int = 8):
    """One parent-set group: its parents (filled) and its words (white).

    Words are laid out in rows of ``per_row`` (invisible arcs stack the rows) so that a
    large group stays narrow.
    """
    label = title if title is not None else "{" + ", ".join(parents) + "}" + f": {len(words)} words"
    g = _digraph("group", rankdir="TB", label=label, labelloc="t", nodesep="0.1")
    for p in parents:
        _affordance_node(g, p)
    for w in words:
        _word_node(g, w)
    for p in parents:
        for w in words:
            g.edge(p, w)
    for i in range(per_row, len(words)):
        g.edge(words[i - per_row], words[i], style="invis")
    return g


def comparison_graph(
    first: WordAffordanceModel | Structure,
    second: WordAffordanceModel | Structure,
    schema: Schema,
    names: tuple[str, str] = ("labeled", "recognized"),
    *,
    words: bool = True,
):
    """Arcs of two networks over one schema: in both, only in the first, only in the second.

    Styles follow :data:`COMPARISON_STYLES`; a legend names them.
    """
    a, b = set(_structure(first).arcs), set(_structure(second).arcs)
    g = _digraph("comparison", rankdir="LR", ranksep="1.6", nodesep="0.08", labelloc="t",
                 label=f"arcs in both (solid), only {names[0]} (dashed blue), only {names[1]} (dotted red)")
    with g.subgraph(name="cluster_affordances") as c:
        c.attr(label="affordances", style="dashed", color="grey")
        for n in schema.affordance_names:
            _affordance_node(c, n)
    used = {n for arc in a | b for n in arc}
    if words:
        with g.subgraph(name="words") as c:
            c.attr(rank="same")
            for w in schema.word_names:
                if w in used:
                    _word_node(c, w)
    order = {n: i for i, n in enumerate(schema.names)}
    for arc in sorted(a | b, key=lambda pc: (order[pc[1]], order[pc[0]])):
        if not words and schema[arc[1]].kind == "word":
            continue
        kind = "both" if arc in a and arc in b else "first" if arc in a else "second"
        g.edge(*arc, **COMPARISON_STYLES[kind])
    with g.subgraph(name="cluster_legend") as c:
        c.attr(label="legend", color="grey")
        for i, (kind, label) in enumerate((("both", "both"), ("first", f"only {names[0]}"),
                                            ("second", f"only {names[1]}"))):
            c.node(f"_l{i}a", label="", shape="point")
            c.node(f"_l{i}b", label=label, shape="plaintext")
            c.edge(f"_l{i}a", f"_l{i}b", **COMPARISON_STYLES[kind])
    return g


def arc_differences(first, second) -> dict[str, list[tuple[str, str]]]:
    """Arcs in both structures, only in the first, only in the second (sorted)."""
    a, b = set(_structure(first).arcs), set(_structure(second).arcs)
    return {"both": sorted(a & b), "first": sorted(a - b), "second": sorted(b - a)}


def write_graph(graph, path_stem: str | Path, renderer: GraphRenderer, formats: Sequence[str] = ("svg",)) -> dict:
    """Write ``STEM.dot`` and ``STEM.<fmt>`` for each format; returns the paths by format."""
    from langboot._io import write_bytes_atomic, write_text_atomic

    stem = Path(path_stem)
    source = graph.source
    paths = {"dot": stem.with_suffix(".dot")}
    write_text_atomic(paths["dot"], source)
    for fmt in formats:
        p = stem.with_suffix("." + fmt)
        write_bytes_atomic(p, renderer.render(source, fmt), tag="figure")
        paths[fmt] = p
    return paths


# -- matplotlib plots -----------------------------------------------------------------

def _figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path_stem: str | Path, formats: Sequence[str]) -> dict:
    from langboot._io import write_bytes_atomic

    stem = Path(path_stem)
    out = {}
    for fmt in formats:
        p = stem.with_suffix("." + fmt)
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=110, metadata={"Date": None} if fmt == "svg" else None)
        write_bytes_atomic(p, buf.getvalue(), tag="figure")
        out[fmt] = p
    return out


def word_histogram(counts: Mapping[str, int], path_stem: str | Path, *, n_examples: int | None = None,
                   title: str = "Word occurrences", formats: Sequence[str] = ("svg", "png")) -> dict:
    """Bars of how many descriptions contain each word, in vocabulary order."""
    words = list(counts)
    fig = _figure(max(6.0, 0.17 * len(words) + 1), 3.4)
    ax = fig.add_subplot()
    ax.bar(range(len(words)), [counts[w] for w in words], color="#4a78b5")
    # Words are data: "$" must not start matplotlib's math mode.
    ax.set_xticks(range(len(words)), words, rotation=90, fontsize=8, parse_math=False)
    ax.set_xlim(-0.7, len(words) - 0.3)
    ax.set_ylabel("descriptions containing the word")
    ax.set_title(title + (f" ({n_examples} descriptions)" if n_examples else ""))
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, path_stem, formats)


def staged_boxplots(result, path_stem: str | Path, *, formats: Sequence[str] = ("svg", "png")) -> dict:
    """Box plots of soft and hard accuracy per training size, one panel per dataset and measure.

    ``result`` is a :class:`langboot.evaluation.staged.StagedResult`. With two topologies
    the boxes of each size stand side by side.
    """
    datasets, topologies, sizes = result.datasets, result.topologies, result.sizes
    fig = _figure(4.2 * len(datasets) + 0.5, 6.2)
    axes = fig.subplots(2, len(datasets), squeeze=False, sharey="row")
    colors = {Topology.WITH_AFFORDANCES.value: "#4a78b5", Topology.WITHOUT_AFFORDANCES.value: "#e08a2c"}
    width = 0.8 / len(topologies)
    for j, d in enumerate(datasets):
        for i, measure in enumerate(("soft", "hard")):
            ax = axes[i][j]
            for k, t in enumerate(topologies):
                pos = [x + (k - (len(topologies) - 1) / 2) * width for x in range(len(sizes))]
                data = [result.scores(d, t, s, measure) for s in sizes]
                bp = ax.boxplot(data, positions=pos, widths=width * 0.85, patch_artist=True,
                                flierprops={"markersize": 3}, medianprops={"color": "black"})
                for box in bp["boxes"]:
                    box.set_facecolor(colors.get(t, "#999999"))
                    box.set_alpha(0.75)
            ax.set_xticks(range(len(sizes)), [str(s) for s in sizes])
            ax.set_title(f"{d}: {measure} accuracy", fontsize=10)
            ax.set_ylim(-0.02, 1.02)
            ax.grid(axis="y", alpha=0.3)
            if i == 1:
                ax.set_xlabel("training examples")
            if j == 0:
                ax.set_ylabel(f"{measure} accuracy")
    if len(topologies) > 1:
        from matplotlib.patches import Patch

        fig.legend(handles=[Patch(facecolor=colors.get(t, "#999"), label=t.replace("_", " ")) for t in topologies],
                   loc="outside lower center", ncols=len(topologies))
    fig.suptitle(f"Staged learning: {result.repetitions} random samples per size (seed {result.seed})")
    return _save(fig, path_stem, formats)
