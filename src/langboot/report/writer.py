"""One HTML report of everything the paper's Results section shows.

:func:`write_report` computes the report's numbers (:func:`langboot.experiments.report.
compute_report`), then renders them: the figures (graphviz structures, matplotlib plots),
the tables (pandas), and one small Jinja2 template per section (package data in
``langboot/report/templates``). It writes ``OUT/index.html`` with its figures and data
files beside it (``figures/``, ``data/``). The whole folder is built in a temporary
sibling and swapped in at the end (:func:`langboot._io.atomic_directory`): a failed run
never replaces a good report.
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path
from typing import Any

import pandas as pd
from jinja2 import Environment, PackageLoader, StrictUndefined
from markupsafe import Markup

from langboot._io import atomic_directory
from langboot._json import to_jsonable
from langboot.data.io import Corpus
from langboot.errors import LangbootError
from langboot.experiments.examples import PAPER_NBEST
from langboot.experiments.report import ReportData, ReportProgress, compute_report
from langboot.report import figures as F
from langboot.report import tables as T

#: Section ids of the report, in order (tests check that each is present).
SECTIONS: dict[str, str] = {
    "summary": "Dataset",
    "histogram": "Word occurrences",
    "affordance-network": "Affordance network",
    "networks": "Full networks",
    "word-groups": "Words grouped by parent set",
    "table4": "Action-object selection (Table IV)",
    "table5": "ASR rescoring with context (Table V)",
    "accuracy": "Prediction accuracy",
    "staged": "Staged learning",
    "statistics": "Statistics",
    "recognizer": "Recognizer scoring",
    "iterate": "Iterative learning: hearing the teachers better (beyond the paper)",
    "refusals": "Refusing what cannot be done (beyond the paper)",
}

Progress = ReportProgress

CSS = """
body{font-family:system-ui,Helvetica,Arial,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
nav ul{columns:2;font-size:.95em}
table{border-collapse:collapse;margin:1em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th:first-child,caption{text-align:left}
caption{font-size:.95em;margin-bottom:.3em;caption-side:top}
td.best,tr.best td,tr.best th{background:#ffe08a;font-weight:bold}
figure{margin:1em 0}figcaption{font-size:.9em;color:#555}
img{max-width:100%;height:auto;border:1px solid #eee}
.groups{display:flex;flex-wrap:wrap;gap:1em}.groups figure{flex:0 1 auto;max-width:48%}
.note{color:#8a5a00;background:#fff6e0;padding:.4em .8em;border-left:3px solid #e0a020}
code,pre{background:#f5f5f5}pre{padding:.6em;overflow-x:auto}
.files a{margin-right:1em}
.paper{border-left:3px solid #7a9cc6;padding:.1em 1em;margin:1em 0;background:#f6f9fd}
.paper h3{margin:.4em 0;font-size:1.05em}.paper tr.differs td{color:#a33}.paper li.differs{color:#a33}
.paper .source{color:#777;font-size:.85em}.paper-summary{font-size:.9em;color:#555}
.paper-note{font-size:.9em;color:#555;border-left:2px solid #bbb;padding-left:.6em}
"""


_ENV = Environment(loader=PackageLoader("langboot.report", "templates"), autoescape=True,
                   undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True)


def _html(frame: pd.DataFrame, *, classes: str = "", caption: str | None = None, index: bool = False,
          digits: int = 3) -> Markup:
    """A pandas table as HTML (escaped cells, fixed digits)."""
    html = frame.to_html(classes=classes or None, index=index, float_format=lambda x: f"{x:.{digits}f}",
                         na_rep="", border=0, escape=True)
    if caption is not None:
        html = html.replace(">", f"><caption>{Markup.escape(caption)}</caption>", 1)
    return Markup(html)


def _paper_difference(c) -> str:
    from langboot.experiments.paper import format_difference

    return format_difference(c.difference, percent=c.paper_text.endswith("%"))


def _pval(p: float) -> str:
    if not p == p:  # NaN: undefined test
        return "n/a"
    return f"{p:.3g}" if p >= 1e-4 else f"{p:.2e}"


class _Files:
    """The files the page links to (each must exist before the report is swapped in)."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.links: list[str] = []

    def rel(self, p: Path) -> str:
        r = p.relative_to(self.root).as_posix()
        self.links.append(r)
        return r

    def figure(self, paths: dict, main: str, caption: str, **files: str) -> dict[str, Any]:
        return {"src": self.rel(paths[main]), "caption": caption,
                "files": {label: self.rel(paths[fmt]) for label, fmt in files.items()}}


def write_report(
    corpus: Corpus,
    out_dir: str | Path,
    *,
    seed: int = 0,
    n_jobs: int = -1,
    repetitions: int = 50,
    progress: Progress | None = None,
    without_affordances_staged: bool = False,
    renderer: F.GraphRenderer | None = None,
    title: str | None = None,
    force: bool = False,
    iterated: str | Path | None = None,
) -> Path:
    """Compute and write the results report of ``corpus`` to ``out_dir/index.html``.

    Parameters are those of :func:`langboot.experiments.report.compute_report`, plus
    ``out_dir`` (replaced atomically when the report is complete), ``renderer`` (graph
    renderer; default Graphviz's ``dot``), ``title``, ``force`` and ``iterated`` (an output folder of
    ``langboot speech iterate --study``: the iterative-learning section) (move a folder at
    ``out_dir`` that is not an earlier report aside, to ``NAME.orig``, instead of
    refusing; nothing but an earlier report is deleted).

    Returns
    -------
    Path
        ``out_dir/index.html``.
    """
    from langboot._io import check_output

    renderer = renderer or F.GraphvizRenderer()
    if isinstance(renderer, F.GraphvizRenderer):
        renderer.check()
    t_start = time.perf_counter()
    # Refuses, before any work, an output that is or holds the data folder, or a folder
    # holding anything but an earlier report (see langboot._io.check_output).
    inputs = (corpus.root,) if iterated is None else (corpus.root, Path(iterated))
    plan = check_output(out_dir, kind="dir", inputs=inputs, force=force, marker_kind="report")
    data = compute_report(corpus, seed=seed, n_jobs=n_jobs, repetitions=repetitions,
                          without_affordances_staged=without_affordances_staged, progress=progress,
                          iterated=iterated)
    return render_report(data, out_dir, renderer=renderer, title=title, t_start=t_start, plan=plan)


def render_report(
    data: ReportData,
    out_dir: str | Path,
    *,
    renderer: F.GraphRenderer | None = None,
    title: str | None = None,
    t_start: float | None = None,
    force: bool = False,
    plan=None,
) -> Path:
    """Render computed :class:`ReportData` into ``out_dir`` (figures, tables, templates, data files)."""
    out_dir = Path(out_dir)
    renderer = renderer or F.GraphvizRenderer()
    t_start = time.perf_counter() if t_start is None else t_start
    with atomic_directory(out_dir, kind="report", inputs=(data.data,), force=force, plan=plan) as tmp:
        figs, data_dir = tmp / "figures", tmp / "data"
        figs.mkdir()
        data_dir.mkdir()
        files = _Files(tmp)
        figures = _figures(data, figs, renderer, files)
        tables = _tables(data)
        for name, m in data.models.items():
            m.save(data_dir / f"model-{name}.json")
        _data_files(data, data_dir)
        files.links.append("data/report.json")
        bodies = {}
        beside = _ENV.get_template("_paper.html.j2")
        for sid in SECTIONS:
            tpl = _ENV.get_template(f"{sid}.html.j2")
            paper = None if data.paper is None else data.paper.sections.get(sid)
            bodies[sid] = Markup(tpl.render(r=data, figures=figures, tables=tables, nbest=PAPER_NBEST)
                                 + beside.render(c=paper, diff=_paper_difference))
        files.links += [r for r in _linked_data_files(data)]
        seconds = time.perf_counter() - t_start
        page = _ENV.get_template("page.html.j2").render(
            title=title or "langboot results", css=Markup(CSS), r=data, python=platform.python_version(),
            seconds=seconds, sections=SECTIONS, bodies=bodies)
        (tmp / "index.html").write_text(page, encoding="utf-8")
        missing = [r for r in files.links if not (tmp / r).is_file()]
        if missing:  # a broken link is a bug: refuse to replace a good report with it
            raise LangbootError(f"report links to missing files: {', '.join(missing[:5])}")
    return out_dir / "index.html"


def _figures(data: ReportData, figs: Path, renderer: F.GraphRenderer, files: _Files) -> dict[str, Any]:
    out: dict[str, Any] = {"histograms": [], "affordances": [], "networks": [], "groups": {}, "comparison": None,
                           "staged": None}
    for ds in data.datasets:
        p = F.word_histogram(ds.word_counts, figs / f"histogram-{ds.name}", n_examples=ds.n_examples,
                             title=f"Word occurrences, {ds.name} descriptions")
        out["histograms"].append(files.figure(p, "svg", f"How many {ds.name} descriptions contain each word.",
                                              PNG="png"))
    for name, m in data.models.items():
        p = F.write_graph(F.affordance_graph(m, title=f"affordance network ({name})"),
                          figs / f"affordances-{name}", renderer, ("svg",))
        out["affordances"].append(files.figure(p, "svg", f"Affordance subnetwork learned on {name} data.", DOT="dot"))
    for name, m in data.models.items():
        p = F.write_graph(F.network_graph(m, title=f"network learned on {name} data"),
                          figs / f"network-{name}", renderer, ("svg", "png"))
        out["networks"].append(files.figure(
            p, "svg", f"Full network learned on {name} data ({len(m.structure_.arcs)} arcs).", PNG="png", DOT="dot"))
    if data.arc_differences is not None:
        a, b = list(data.models.values())[:2]
        p = F.write_graph(F.comparison_graph(a, b, a.schema_), figs / "comparison", renderer, ("svg", "png"))
        out["comparison"] = files.figure(
            p, "svg", "Labeled vs recognized: arcs in both networks (solid black), only in the labeled one "
            "(dashed blue), only in the recognized one (dotted red).", PNG="png", DOT="dot")
    for name, st in data.structures.items():
        out["groups"][name] = []
        for g in st.groups:
            p = F.write_graph(F.group_graph(g.parents, g.words), figs / f"group-{name}-{F.group_slug(g.parents)}",
                              renderer, ("svg",))
            out["groups"][name].append(files.figure(p, "svg", "{" + ", ".join(g.parents) + "}: " + " ".join(g.words)))
    if data.staged is not None:
        p = F.staged_boxplots(data.staged, figs / "staged")
        out["staged"] = files.figure(p, "svg", "Soft and hard accuracy per training size (boxes: quartiles; "
                                     "whiskers: 1.5 IQR).", PNG="png")
    return out


def _tables(data: ReportData) -> dict[str, Markup]:
    t: dict[str, Markup] = {}
    t["datasets"] = _html(pd.DataFrame([{"descriptions": d.name, "file": d.file, "examples": d.n_examples,
                                         "words per description": d.words_per_description,
                                         "words used": d.words_used} for d in data.datasets]), digits=2)
    t["affordance_nodes"] = _html(pd.DataFrame([{"node": n, "values": ", ".join(v)} for n, v in data.affordance_nodes]),
                                  caption="Affordance nodes (K2 order)")
    if data.tables is not None:
        t["table4"] = Markup(T.render_html(data.tables, "table4"))
        t["table5"] = Markup(T.render_html(data.tables, "table5"))
    if data.conditions is not None:
        wide = data.conditions.table()
        wide.index = [t_.replace("_", " ") for t_ in wide.index]
        wide.columns = [f"{d} {m}" for d, m in wide.columns]
        t["accuracy"] = _html(wide, index=True, digits=2)
    if data.staged_summary is not None:
        f = data.staged_summary.copy()
        f["topology"] = f["topology"].str.replace("_", " ")
        for m in ("soft", "hard"):
            f[f"{m} IQR"] = [f"{a:.3f}–{b:.3f}" for a, b in zip(f[f"{m}_q1"], f[f"{m}_q3"], strict=True)]
        f = f.rename(columns={"dataset": "data", "soft_median": "soft median", "hard_median": "hard median"})
        t["staged"] = _html(f[["data", "topology", "size", "soft median", "soft IQR", "hard median", "hard IQR"]])
    if data.statistics is not None:
        for key, res, cap, stat_name, test_name in (
            ("anova", data.statistics.soft, "Soft accuracy: linear model, two-way ANOVA (type II sums of squares)",
             "sum of squares", "F"),
            ("deviance", data.statistics.hard, "Hard accuracy: logistic model, analysis of deviance (chi-square "
             "tests, terms added in order)", "deviance drop", "chi-square"),
        ):
            rows = [{"term": x.term, "df": f"{x.df:g}", stat_name: x.statistic, test_name: x.test,
                     "p-value": _pval(x.p_value)} for x in res.terms]
            rows.append({"term": "residual", "df": f"{res.residual_df:g}", stat_name: res.residual})
            t[key] = _html(pd.DataFrame(rows), classes=f"stats {res.kind}", caption=f"{cap}; n = {res.n}", digits=4)
    if data.recognizer is not None:
        f = data.recognizer.frame()
        for c in ("this data", "paper"):
            f[c] = [f"{100 * x:.1f}%" for x in f[c]]
        f = f.rename(columns={"measure": f"{data.recognizer.n_utterances} utterances"})
        t["recognizer"] = _html(f)
    if data.iterate is not None:
        for key, frame in data.iterate.tables.items():
            t[f"iterate_{key.removeprefix('rounds_')}"] = _html(frame, digits=3)
    return t


def _data_files(data: ReportData, data_dir: Path) -> None:
    doc = to_jsonable(data)
    (data_dir / "report.json").write_text(json.dumps(doc, indent=1), encoding="utf-8")
    groups_text = []
    for name, st in data.structures.items():
        groups_text.append(f"# {name}\n" + "".join("{" + ", ".join(g.parents) + "}: " + " ".join(g.words) + "\n"
                                                  for g in st.groups))
    (data_dir / "groups.txt").write_text("\n".join(groups_text), encoding="utf-8")
    if data.tables is not None:
        (data_dir / "tables.json").write_text(json.dumps(to_jsonable(data.tables), indent=1), encoding="utf-8")
        (data_dir / "tables.md").write_text(T.render_markdown(data.tables), encoding="utf-8")
        (data_dir / "tables.tex").write_text(T.render_latex(data.tables), encoding="utf-8")
        (data_dir / "tables.txt").write_text(T.render_text(data.tables), encoding="utf-8")
    if data.conditions is not None:
        per = {f"{n}/{c}": {"soft": e.soft_scores.tolist(), "hard": e.hard_scores.tolist(),
                            "impossible": e.impossible.tolist()} for (n, c), e in data.conditions.evaluations.items()}
        (data_dir / "accuracy.json").write_text(json.dumps({
            "conditions": to_jsonable(data.conditions), "per_instruction": per}, indent=1), encoding="utf-8")
    if data.staged is not None:
        data.staged.write_csv(data_dir / "staged.csv")
    if data.statistics is not None:
        (data_dir / "statistics.json").write_text(json.dumps(to_jsonable(data.statistics), indent=1),
                                                   encoding="utf-8")


def _linked_data_files(data: ReportData) -> list[str]:
    out = ["data/groups.txt"]
    if data.tables is not None:
        out += ["data/tables.json", "data/tables.md", "data/tables.tex", "data/tables.txt"]
    if data.conditions is not None:
        out.append("data/accuracy.json")
    if data.staged is not None:
        out.append("data/staged.csv")
    if data.statistics is not None:
        out.append("data/statistics.json")
    return out
