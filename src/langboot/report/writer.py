"""One HTML report of everything the paper's Results section shows.

:func:`write_report` learns the networks, draws the figures, computes the example
tables, the accuracy table, the staged-learning experiment and the statistics, and
writes ``OUT/index.html`` with its figures and data files beside it (``figures/``,
``data/``). The whole folder is built in a temporary sibling and swapped in at the end
(:func:`langboot._io.atomic_directory`): a failed run never replaces a good report.
"""

from __future__ import annotations

import html
import json
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import langboot
from langboot._io import atomic_directory
from langboot.bn.model import WordAffordanceModel
from langboot.data.conditions import Topology
from langboot.data.dataset import Dataset
from langboot.data.io import Corpus
from langboot.errors import LangbootError
from langboot.evaluation.accuracy import Evaluation
from langboot.experiments.conditions import ConditionsResult, corpus_datasets, run_conditions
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
}

Progress = Callable[[str, int, int], None]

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
"""


@dataclass
class _Doc:
    """The HTML body being assembled, and the files it links to."""

    parts: list[str] = field(default_factory=list)
    links: list[str] = field(default_factory=list)

    def add(self, s: str) -> None:
        self.parts.append(s)

    def section(self, sid: str) -> None:
        self.add(f'<section id="{sid}"><h2>{html.escape(SECTIONS[sid])}</h2>')

    def end(self) -> None:
        self.add("</section>")

    def note(self, text: str) -> None:
        self.add(f'<p class="note">{html.escape(text)}</p>')

    def figure(self, rel: str, caption: str, files: dict | None = None) -> None:
        self.links.append(rel)
        extra = ""
        if files:
            links = " ".join(f'<a href="{html.escape(r)}">{html.escape(k)}</a>' for k, r in files.items())
            self.links.extend(files.values())
            extra = f" <span class=\"files\">{links}</span>"
        self.add(f'<figure><img src="{html.escape(rel)}" alt="{html.escape(caption)}">'
                 f"<figcaption>{html.escape(caption)}{extra}</figcaption></figure>")

    def files(self, items: dict[str, str]) -> None:
        self.links.extend(items.values())
        self.add('<p class="files">' + " ".join(
            f'<a href="{html.escape(r)}">{html.escape(k)}</a>' for k, r in items.items()) + "</p>")


def _fmt(x: float, digits: int = 3) -> str:
    return "nan" if not np.isfinite(x) else f"{x:.{digits}f}"


def _pval(p: float) -> str:
    if not np.isfinite(p):
        return "n/a"
    return f"{p:.3g}" if p >= 1e-4 else f"{p:.2e}"


def _rel(out: Path, p: Path) -> str:
    return p.relative_to(out).as_posix()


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
) -> Path:
    """Write the results report of ``corpus`` to ``out_dir/index.html``.

    Parameters
    ----------
    corpus : Corpus
        The authors' ``bayesian_net/`` folder (:func:`langboot.data.read_corpus`) or the
        project's own (demo) data in the same layout. Recognized descriptions, judged
        instructions and experiments are used when present; sections that need a missing
        part say so.
    out_dir : path
        The report folder; replaced atomically when the report is complete.
    seed : int
        Seed of the staged-learning samples.
    n_jobs : int
        Worker processes of the staged-learning experiment (``-1`` = all cores); the
        numbers do not depend on it.
    repetitions : int
        Random samples per training size (the paper: 50).
    progress : callable (step, done, total) -> None, optional
        Called as the report advances: ``step`` names the current step, ``done`` and
        ``total`` count its units (training runs for the staged experiment, else 1/1).
    without_affordances_staged : bool
        Also run the staged experiment without affordances (twice the time).
    renderer : GraphRenderer, optional
        Graph renderer (default: Graphviz's ``dot``).
    force : bool
        Move a folder at ``out_dir`` that is not an earlier report aside (to
        ``NAME.orig``) instead of refusing; nothing but an earlier report is deleted.

    Returns
    -------
    Path
        ``out_dir/index.html``.
    """
    out_dir = Path(out_dir)
    renderer = renderer or F.GraphvizRenderer()
    if isinstance(renderer, F.GraphvizRenderer):
        renderer.check()
    timings: dict[str, float] = {}
    t_start = time.perf_counter()

    def step(name: str, done: int = 1, total: int = 1) -> None:
        if progress is not None:
            progress(name, done, total)

    # Refuses, before any work, an output that is or holds the data folder, or a folder
    # holding anything but an earlier report (see langboot._io.check_output).
    with atomic_directory(out_dir, kind="report", inputs=(corpus.root,), force=force) as tmp:
        figs = tmp / "figures"
        data_dir = tmp / "data"
        figs.mkdir()
        data_dir.mkdir()
        doc = _Doc()
        summary: dict = {"langboot_version": langboot.__version__, "data": str(corpus.root), "seed": seed,
                         "sources": corpus.sources()}

        # -- models -------------------------------------------------------------------
        step("learning the networks", 0, 1)
        t0 = time.perf_counter()
        sets: dict[str, Dataset] = corpus_datasets(corpus)
        has_recognized = corpus.recognized_name is not None
        conditions: ConditionsResult | None = None
        if corpus.instructions is not None:
            conditions = run_conditions(sets, corpus.instructions)
            full = {name: conditions.model(name, Topology.WITH_AFFORDANCES) for name in sets}
        else:
            full = {name: WordAffordanceModel().fit(ds) for name, ds in sets.items()}
        for name, m in full.items():
            m.save(data_dir / f"model-{name}.json")
        timings["learning"] = time.perf_counter() - t0
        step("learning the networks")

        # -- dataset summary and histogram ----------------------------------------------
        t0 = time.perf_counter()
        doc.section("summary")
        schema = corpus.schema
        rows: list[str] = []
        for name, ds in sets.items():
            counts = ds.word_counts()
            mean_words = float(ds.word_matrix.sum(axis=1).mean()) if len(ds) else 0.0
            file = corpus.labeled_name if name == "labeled" else corpus.recognized_name
            rows.append(f"<tr><th>{name}</th><td>{html.escape(str(file))}</td><td>{len(ds)}</td>"
                        f"<td>{mean_words:.2f}</td><td>{sum(1 for c in counts.values() if c)}</td></tr>")
        doc.add(f"<p>Data folder: <code>{html.escape(str(corpus.root))}</code>. "
                f"{len(schema.affordance_names)} affordance nodes, {len(schema.word_names)} word nodes; "
                f"{len(corpus.experiments.ids) if corpus.experiments else 'no'} experiments recorded; "
                f"{len(corpus.instructions) if corpus.instructions else 'no'} judged instructions.</p>")
        doc.add("<table><thead><tr><th>descriptions</th><th>file</th><th>examples</th>"
                "<th>words per description</th><th>words used</th></tr></thead><tbody>"
                + "".join(rows) + "</tbody></table>")
        aff_rows = "".join(
            f"<tr><th>{html.escape(v.name)}</th>"
            f"<td style='text-align:left'>{html.escape(', '.join(v.values))}</td></tr>"
            for v in schema if v.kind == "affordance")
        doc.add(f"<table><caption>Affordance nodes (K2 order)</caption><tbody>{aff_rows}</tbody></table>")
        doc.end()
        summary["datasets"] = {n: len(ds) for n, ds in sets.items()}

        doc.section("histogram")
        for name, ds in sets.items():
            paths = F.word_histogram(ds.word_counts(), figs / f"histogram-{name}", n_examples=len(ds),
                                     title=f"Word occurrences, {name} descriptions")
            doc.figure(_rel(tmp, paths["svg"]),
                       f"How many {name} descriptions contain each word.", {"PNG": _rel(tmp, paths["png"])})
        doc.end()
        timings["histograms"] = time.perf_counter() - t0
        step("word histograms")

        # -- structures ---------------------------------------------------------------
        t0 = time.perf_counter()
        doc.section("affordance-network")
        doc.add("<p>Arcs among the affordance nodes learned by K2/BIC (Action, Color, Shape and Size "
                "are chosen by the robot or the experimenter and get no parents).</p>")
        doc.add('<div class="groups">')
        for name, m in full.items():
            p = F.write_graph(F.affordance_graph(m, title=f"affordance network ({name})"),
                              figs / f"affordances-{name}", renderer, ("svg",))
            doc.figure(_rel(tmp, p["svg"]), f"Affordance subnetwork learned on {name} data.",
                       {"DOT": _rel(tmp, p["dot"])})
        doc.add("</div>")
        doc.end()

        doc.section("networks")
        doc.add("<p>Affordance nodes are filled, word nodes white.</p>")
        doc.add('<div class="groups">')
        for name, m in full.items():
            p = F.write_graph(F.network_graph(m, title=f"network learned on {name} data"),
                              figs / f"network-{name}", renderer, ("svg", "png"))
            doc.figure(_rel(tmp, p["svg"]), f"Full network learned on {name} data "
                       f"({len(m.structure_.arcs)} arcs).", {"PNG": _rel(tmp, p["png"]), "DOT": _rel(tmp, p["dot"])})
        doc.add("</div>")
        if has_recognized:
            a, b = full["labeled"], full["recognized"]
            p = F.write_graph(F.comparison_graph(a, b, schema), figs / "comparison", renderer, ("svg", "png"))
            diff = F.arc_differences(a, b)
            doc.figure(_rel(tmp, p["svg"]), "Labeled vs recognized: arcs in both networks (solid black), "
                       "only in the labeled one (dashed blue), only in the recognized one (dotted red).",
                       {"PNG": _rel(tmp, p["png"]), "DOT": _rel(tmp, p["dot"])})
            doc.add(f"<p>{len(diff['both'])} arcs in both, {len(diff['first'])} only labeled "
                    f"({html.escape(', '.join(f'{x}→{y}' for x, y in diff['first']))}), "
                    f"{len(diff['second'])} only recognized "
                    f"({html.escape(', '.join(f'{x}→{y}' for x, y in diff['second']))}).</p>")
            summary["arc_differences"] = {k: [list(x) for x in v] for k, v in diff.items()}
        doc.end()

        doc.section("word-groups")
        doc.add("<p>Each word with its parents; words sharing a parent set are drawn together "
                "(every word appears in exactly one group).</p>")
        groups_text = []
        summary["groups"] = {}
        for name, m in full.items():
            groups = F.word_groups(m)
            groups_text.append(f"# {name}\n" + F.format_groups(m))
            summary["groups"][name] = [{"parents": list(k), "words": v} for k, v in groups.items()]
            doc.add(f"<h3>Network learned on {html.escape(name)} data: {len(groups)} groups</h3>")
            group_rows = "".join(
                f"<tr><th>{{{html.escape(', '.join(ps))}}}</th><td style='text-align:left'>"
                f"{html.escape(' '.join(ws))}</td></tr>" for ps, ws in groups.items())
            doc.add(f"<table><thead><tr><th>parents</th><th>words</th></tr></thead><tbody>{group_rows}</tbody></table>")
            doc.add('<div class="groups">')
            for ps, ws in groups.items():
                p = F.write_graph(F.group_graph(ps, ws), figs / f"group-{name}-{F.group_slug(ps)}", renderer, ("svg",))
                doc.figure(_rel(tmp, p["svg"]), "{" + ", ".join(ps) + "}: " + " ".join(ws))
            doc.add("</div>")
        (data_dir / "groups.txt").write_text("\n".join(groups_text), encoding="utf-8")
        doc.files({"groups (text)": "data/groups.txt"})
        doc.end()
        timings["structures"] = time.perf_counter() - t0
        step("structure figures")

        # -- example tables -----------------------------------------------------------
        t0 = time.perf_counter()
        tables = None
        try:
            tables = T.example_tables(full)
        except (LangbootError, ValueError) as exc:
            table_error = str(exc)
        for sid in ("table4", "table5"):
            doc.section(sid)
            if tables is None:
                doc.note(f"The paper's example objects cannot be placed with this dataset's values: {table_error}")
            else:
                if sid == "table4":
                    doc.add("<p>For each verbal input (columns) and object (rows): the most probable action and "
                            "p(a, F<sub>o</sub> | W<sub>s</sub>), normalised over all actions and feature "
                            "configurations (paper eq. 2).</p>")
                    imp = [(n, e["input"]) for n, es in tables["table4"].items() for e in es if e["best"] is None]
                    for n, text in imp:
                        doc.note(f"{n}: '{text}' is impossible in this context (every pair has probability 0).")
                else:
                    doc.add("<p>N-best list "
                            + html.escape("; ".join(f"'{w}' p={p:.3f}" for w, p in T.PAPER_NBEST))
                            + " rescored with the objects on the table (paper eq. 3).</p>")
                doc.add(T.render_html(tables, sid))
                if sid == "table5":
                    (data_dir / "tables.json").write_text(json.dumps(tables, indent=1), encoding="utf-8")
                    (data_dir / "tables.md").write_text(T.render_markdown(tables), encoding="utf-8")
                    (data_dir / "tables.tex").write_text(T.render_latex(tables), encoding="utf-8")
                    (data_dir / "tables.txt").write_text(T.render_text(tables), encoding="utf-8")
                    doc.files({"JSON": "data/tables.json", "Markdown": "data/tables.md",
                               "LaTeX": "data/tables.tex", "text": "data/tables.txt"})
            doc.end()
        if tables is not None:
            summary["tables"] = tables
        timings["tables"] = time.perf_counter() - t0
        step("example tables")

        # -- accuracy table -------------------------------------------------------------
        t0 = time.perf_counter()
        evaluations: dict[tuple[str, str], Evaluation] = {}
        doc.section("accuracy")
        if conditions is None or corpus.instructions is None:
            doc.note("No judged instructions in this data folder (data/instructions_judgement.txt).")
        else:
            evaluations = dict(conditions.evaluations)
            table6 = {n: {t.value: {"soft": conditions.get(n, t).soft, "hard": conditions.get(n, t).hard}
                          for t in Topology} for n in sets}
            summary["table6"] = table6
            heads = "".join(f"<th>{n} soft</th><th>{n} hard</th>" for n in sets)
            body = ""
            for c in Topology:
                cells = "".join(f"<td>{table6[n][c]['soft']:.2f}</td><td>{table6[n][c]['hard']:.2f}</td>"
                                for n in sets)
                body += f"<tr><th>{c.replace('_', ' ')}</th>{cells}</tr>"
            doc.add(f"<p>Soft and hard prediction accuracy on the {len(corpus.instructions)} judged "
                    "instructions (METHOD §7), networks learned on all descriptions.</p>")
            doc.add(f"<table><thead><tr><th></th>{heads}</tr></thead><tbody>{body}</tbody></table>")
            per = {f"{n}/{c}": {"soft": e.soft_scores.tolist(), "hard": e.hard_scores.tolist(),
                                "impossible": e.impossible.tolist()} for (n, c), e in evaluations.items()}
            (data_dir / "accuracy.json").write_text(
                json.dumps({"table6": table6, "instructions": list(corpus.instructions.texts),
                            "per_instruction": per}, indent=1), encoding="utf-8")
            doc.files({"per-instruction scores (JSON)": "data/accuracy.json"})
        doc.end()
        timings["accuracy"] = time.perf_counter() - t0
        step("accuracy table")

        # -- staged learning ------------------------------------------------------------
        t0 = time.perf_counter()
        doc.section("staged")
        if corpus.instructions is None:
            doc.note("Staged learning needs judged instructions.")
        else:
            from langboot.evaluation.staged import staged_learning

            topologies = ("with_affordances", "without_affordances") if without_affordances_staged else (
                "with_affordances",)
            staged = staged_learning(
                sets, corpus.instructions, repetitions=repetitions, topologies=topologies, seed=seed,
                n_jobs=n_jobs, progress=lambda d, t: step("staged learning", d, t),
            )
            staged.write_csv(data_dir / "staged.csv")
            p = F.staged_boxplots(staged, figs / "staged")
            timings["staged"] = time.perf_counter() - t0
            doc.add(f"<p>Training sizes {', '.join(map(str, staged.sizes))}; {repetitions} random samples "
                    f"(without replacement) per size and dataset, seed {seed}; each sample: K2/BIC "
                    f"structure and parameters, scored on the judged instructions. "
                    f"{len(staged.runs)} trainings in {timings['staged']:.1f} s.</p>")
            doc.figure(_rel(tmp, p["svg"]), "Soft and hard accuracy per training size (boxes: quartiles; "
                       "whiskers: 1.5 IQR).", {"PNG": _rel(tmp, p["png"])})
            summ = staged.summary()
            staged_rows = "".join(
                f"<tr><th>{html.escape(r['dataset'])}</th><td style='text-align:left'>"
                f"{r['topology'].replace('_', ' ')}</td><td>{r['size']}</td>"
                f"<td>{r['soft']['median']:.3f}</td><td>{r['soft']['q1']:.3f}–{r['soft']['q3']:.3f}</td>"
                f"<td>{r['hard']['median']:.3f}</td><td>{r['hard']['q1']:.3f}–{r['hard']['q3']:.3f}</td></tr>"
                for r in summ)
            doc.add("<table><thead><tr><th>data</th><th>topology</th><th>size</th><th>soft median</th>"
                    "<th>soft IQR</th><th>hard median</th><th>hard IQR</th></tr></thead>"
                    f"<tbody>{staged_rows}</tbody></table>")
            doc.files({"per-run numbers (CSV)": "data/staged.csv"})
            summary["staged"] = {"sizes": list(staged.sizes), "repetitions": repetitions, "summary": summ}
        doc.end()
        timings.setdefault("staged", time.perf_counter() - t0)

        # -- statistics -----------------------------------------------------------------
        t0 = time.perf_counter()
        doc.section("statistics")
        if len(sets) < 2 or not evaluations:
            doc.note("The two-way analysis needs judged instructions and two training sets "
                     "(labeled and recognized descriptions).")
        else:
            from langboot.evaluation.statistics import analyse_scores

            stats = analyse_scores(evaluations)
            doc.add("<p>Per-instruction scores of the four networks above, two factors: training data "
                    "(labeled / recognized) and topology (with / without affordances).</p>")
            for res, cap, stat_name, test_name in (
                (stats.soft, "Soft accuracy: linear model, two-way ANOVA (type II sums of squares)",
                 "sum of squares", "F"),
                (stats.hard, "Hard accuracy: logistic model, analysis of deviance (chi-square tests, "
                 "terms added in order)", "deviance drop", "chi-square"),
            ):
                stat_rows = "".join(
                    f"<tr><th>{html.escape(t.term)}</th><td>{t.df:g}</td><td>{_fmt(t.statistic, 4)}</td>"
                    f"<td>{_fmt(t.test, 3)}</td><td class='p'>{_pval(t.p_value)}</td></tr>" for t in res.terms)
                stat_rows += (f"<tr><th>residual</th><td>{res.residual_df:g}</td><td>{_fmt(res.residual, 4)}</td>"
                         "<td></td><td></td></tr>")
                doc.add(f"<table class='stats {res.kind}'><caption>{html.escape(cap)}; n = {res.n}</caption>"
                        f"<thead><tr><th>term</th><th>df</th><th>{stat_name}</th><th>{test_name}</th>"
                        f"<th>p-value</th></tr></thead><tbody>{stat_rows}</tbody></table>")
                if res.note:
                    doc.note(res.note)
            (data_dir / "statistics.json").write_text(json.dumps(stats.to_dict(), indent=1), encoding="utf-8")
            doc.files({"statistics (JSON)": "data/statistics.json"})
            summary["statistics"] = stats.to_dict()
        doc.end()
        timings["statistics"] = time.perf_counter() - t0
        step("statistics")

        # -- recognizer -----------------------------------------------------------------
        doc.section("recognizer")
        if not has_recognized:
            doc.note("No recognized descriptions in this data folder.")
        else:
            _recognizer_section(doc, corpus, summary)
        doc.end()
        step("recognizer scoring")

        timings["total"] = time.perf_counter() - t_start
        summary["timings_s"] = timings
        (data_dir / "report.json").write_text(json.dumps(summary, indent=1, default=float), encoding="utf-8")
        doc.links.append("data/report.json")
        page = _page(doc, title or "langboot results", corpus, seed, timings)
        (tmp / "index.html").write_text(page, encoding="utf-8")
        missing = [r for r in doc.links if not (tmp / r).is_file()]
        if missing:  # a broken link is a bug: refuse to replace a good report with it
            raise LangbootError(f"report links to missing files: {', '.join(missing[:5])}")
    return out_dir / "index.html"


def _recognizer_section(doc: _Doc, corpus: Corpus, summary: dict) -> None:
    try:
        from langboot.speech.scoring import (
            PAPER_BAG_CORRECT,
            PAPER_BAG_FALSE_ACCEPTANCE,
            PAPER_BAG_FALSE_REJECTION,
            PAPER_VOCABULARY_ACCURACY,
            bag_scores,
            pair_rows,
        )
    except ImportError as exc:  # the speech part is optional
        doc.note(f"Recognizer scoring needs langboot.speech ({exc}).")
        return
    lab, rec = corpus.labeled, corpus.recognized
    try:
        pairing = pair_rows(lab, rec)
    except ValueError as exc:
        doc.note(f"The labeled and recognized descriptions cannot be paired: {exc}")
        return
    rec_bags = rec.bags()
    s = bag_scores(lab.bags(), [rec_bags[j] for j in pairing], vocabulary_size=len(lab.schema.word_names))
    doc.add("<p>Recognized bags of words against the transcriptions, rows paired within each affordance "
            "configuration (METHOD §8). Rates per utterance are normalised by the number of unique words in "
            "the union of the reference and recognized bags, pooled over utterances; the vocabulary column "
            f"normalises by the vocabulary size ({s.vocabulary_size}).</p>")
    rows = [
        ("correct", s.correct, PAPER_BAG_CORRECT),
        ("false rejections", s.false_rejection, PAPER_BAG_FALSE_REJECTION),
        ("false acceptances", s.false_acceptance, PAPER_BAG_FALSE_ACCEPTANCE),
        ("accuracy over the vocabulary", s.vocabulary_accuracy, PAPER_VOCABULARY_ACCURACY),
    ]
    body = "".join(f"<tr><th>{k}</th><td>{100 * v:.1f}%</td><td>{100 * p:.1f}%</td></tr>" for k, v, p in rows)
    doc.add(f"<table><thead><tr><th>{s.n_utterances} utterances</th><th>this data</th><th>paper</th></tr>"
            f"</thead><tbody>{body}</tbody></table>")
    summary["recognizer"] = {k: v for k, v, _ in rows}


def _page(doc: _Doc, title: str, corpus: Corpus, seed: int, timings: dict) -> str:
    nav = "".join(f'<li><a href="#{sid}">{html.escape(name)}</a></li>' for sid, name in SECTIONS.items())
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        f"<title>{html.escape(title)}</title><style>{CSS}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>"
        f"<p>Language bootstrapping (Salvi et al., IEEE TSMC-B 2012), reproduced by langboot "
        f"{html.escape(langboot.__version__)} on <code>{html.escape(str(corpus.root))}</code>; seed {seed}; "
        f"Python {platform.python_version()}; written in {timings['total']:.1f} s. "
        '<a href="data/report.json">all numbers (JSON)</a></p>'
        f"<nav><ul>{nav}</ul></nav>" + "\n".join(doc.parts) + "</body></html>\n"
    )
