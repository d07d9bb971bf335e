"""Our figures beside the paper's (docs/paper.md).

Each ``compare_*`` function takes one of our results and returns, per published figure,
a :class:`FigureComparison`: ours, printed at the paper's precision, the paper's figure,
the difference, whether the two agree as printed, and the documented reason when they
do not (``langboot.data.paper``). :func:`comparison_frame` is the pandas view the CLI
and the report render; ``to_jsonable`` of each comparison goes into the JSON documents.

Examples
--------
>>> from langboot.experiments.paper import compare_figure
>>> c = compare_figure("table6.labeled.with_affordances.soft", 0.9008580263514055)
>>> c.ours_text, c.paper_text, round(c.difference, 4), c.agrees
('0.90', '0.90', 0.0009, True)
>>> compare_figure("table6.labeled.without_affordances.hard", 38 / 53).note[:32]
'38 of the 53 judged instructions'
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from langboot.data.paper import Paper, Printed, StructureFinding, load_paper

if TYPE_CHECKING:
    import pandas as pd

    from langboot.evaluation.staged import StagedResult
    from langboot.evaluation.statistics import ScoreStatistics
    from langboot.experiments.conditions import ConditionsResult
    from langboot.experiments.examples import ExampleTables
    from langboot.speech.scoring import BagScores

__all__ = [
    "FLAT_SHARE", "FigureComparison", "FindingComparison", "PaperComparison", "ReportPaper", "beside_paper",
    "compare_accuracy", "compare_dataset", "compare_figure", "compare_recognizer", "compare_staged",
    "compare_statistics", "compare_structure", "compare_table4", "compare_table5", "comparison_frame",
    "format_difference", "paper_table4_frame", "paper_table5_frame", "report_comparisons",
]


@dataclass(frozen=True)
class FigureComparison:
    """One published figure and ours.

    Attributes
    ----------
    key : str
        Dotted name, e.g. ``"table6.labeled.with_affordances.soft"`` (the keys of
        ``Paper.differences``).
    label : str
        For people, e.g. ``"labeled, with affordances, soft"``.
    ours : float or None
        Our figure (``None``: not computable from this input).
    ours_text, paper_text : str
        Both printed the way the paper prints its figure.
    paper : float
    difference : float or None
        ``ours - paper``.
    agrees : bool
        Whether the two print the same.
    note : str
        Why they differ, when the difference is documented (else empty).
    source : str
        Where in the paper the figure is.
    """

    key: str
    label: str
    ours: float | None
    ours_text: str
    paper: float
    paper_text: str
    difference: float | None
    agrees: bool
    note: str
    source: str


def compare_figure(key: str, ours: float | None, *, printed: Printed | None = None, label: str = "",
                   source: str = "", paper: Paper | None = None) -> FigureComparison:
    """Compare one of our figures with the paper's figure ``key``.

    ``printed`` is the paper's figure; by default it is looked up by ``key`` in Table VI
    (``table6.<data>.<topology>.<measure>``) or the recognizer figures
    (``recognizer.<name>``).
    """
    paper = paper or load_paper()
    if printed is None:
        section, _, rest = key.partition(".")
        if section == "table6":
            printed = paper.accuracy(*rest.split("."))
            source = source or paper.table6_source
        elif section == "recognizer":
            printed = paper.recognizer.figures()[rest]
            source = source or paper.recognizer.source
        else:
            raise KeyError(f"no printed figure {key!r}: pass printed=")
    diff = paper.difference(key)
    if ours is None or not np.isfinite(ours):
        text, delta, agrees = "n/a", None, False
    else:
        text, delta = printed.format(ours), printed.difference(ours)
        agrees = text == printed.text
    note = diff.why if diff is not None and not agrees else ""
    return FigureComparison(key, label or key, None if ours is None else float(ours), text, printed.value,
                            printed.text, delta, agrees, note, source)


def compare_accuracy(result: ConditionsResult, paper: Paper | None = None) -> tuple[FigureComparison, ...]:
    """Table VI: each of our (descriptions, topology, soft/hard) cells that the paper has."""
    paper = paper or load_paper()
    out = []
    for s in result.scores:
        for measure in ("soft", "hard"):
            cell = (s.descriptions, s.topology.value, measure)
            if cell not in paper.table6:
                continue  # e.g. an extra training set of our own
            out.append(compare_figure(
                "table6." + ".".join(cell), getattr(s, measure), printed=paper.table6[cell],
                label=f"{s.descriptions}, {s.topology.label}, {measure}", source=paper.table6_source, paper=paper))
    return tuple(out)


def compare_statistics(stats: ScoreStatistics, paper: Paper | None = None) -> tuple[FigureComparison, ...]:
    """The paper's p-values (and the verdict where it prints none) beside ours.

    Where the paper gives only a verdict ("not significant"), the comparison's
    ``paper_text`` is the verdict and ``agrees`` says whether ours reaches the same one.
    """
    paper = paper or load_paper()
    out = []
    for t in paper.statistics:
        ours = getattr(stats, t.response).p_value(t.term)
        key = f"statistics.{t.response}.{t.term}"
        label = f"{t.response} accuracy: {t.term}"
        if t.p is not None:
            c = compare_figure(key, ours, printed=t.p, label=label, source=t.source, paper=paper)
            out.append(FigureComparison(**{**asdict(c), "agrees": t.agrees(ours)}))
        else:
            verdict = "not significant" if not t.significant else f"p < {t.alpha:g}"
            ours_verdict = f"{ours:.3g}"
            out.append(FigureComparison(key, label, float(ours), ours_verdict, float("nan"), verdict, None,
                                        t.agrees(ours), "", t.source))
    return tuple(out)


def compare_recognizer(bags: BagScores | Mapping[str, float | None], word_accuracy: float | None = None, *,
                       label: str = "", documented: bool = True, vocabulary_size: int | None = None,
                       paper: Paper | None = None) -> tuple[FigureComparison, ...]:
    """The recognizer's scores (Sec. V-C) beside ours.

    Parameters
    ----------
    bags : BagScores or mapping
        Our bag-of-words rates (``langboot.speech.scoring.bag_scores``), or a row of
        ``langboot.experiments.speech_scores.score_recognizers`` (keys ``bag_correct``,
        ``false_rejection``, ``false_acceptance``, ``vocabulary_accuracy``,
        ``vocabulary_false_rejection``, ``vocabulary_false_acceptance``, ``word_accuracy``).
    word_accuracy : float, optional
        Our alignment word accuracy; ``None`` where the recognized data has no word order
        (the authors' bag files). Taken from the row when ``bags`` is one.
    label : str
        Prefix of the labels (e.g. ``"langboot build"``).
    documented : bool
        Attach the documented reasons of ``paper.toml``; they are about the authors' files,
        so pass ``False`` for another recognizer.
    vocabulary_size : int, optional
        For a row: the vocabulary size its "over the vocabulary" rates divide by (default:
        the paper's 49).
    """
    paper = paper or load_paper()
    if isinstance(bags, Mapping):
        row = bags
        fr, fa = row.get("vocabulary_false_rejection"), row.get("vocabulary_false_acceptance")
        ours = {"word_accuracy": row.get("word_accuracy", word_accuracy), "bag_correct": row.get("bag_correct"),
                "bag_false_rejection": row.get("false_rejection"),
                "bag_false_acceptance": row.get("false_acceptance"),
                "vocabulary_correct": row.get("vocabulary_accuracy"),
                "vocabulary_false_rejection": fr, "vocabulary_false_acceptance": fa}
        v = vocabulary_size or paper.dataset.vocabulary_size
    else:
        fr, fa, v = bags.vocabulary_false_rejection, bags.vocabulary_false_acceptance, bags.vocabulary_size
        ours = {"word_accuracy": word_accuracy, "bag_correct": bags.correct,
                "bag_false_rejection": bags.false_rejection, "bag_false_acceptance": bags.false_acceptance,
                "vocabulary_correct": bags.vocabulary_accuracy, "vocabulary_false_rejection": fr,
                "vocabulary_false_acceptance": fa}
    ours["utterances_per_false_acceptance"] = None if not fa else 1 / (float(fa) * v)
    ours["utterances_per_false_rejection"] = None if not fr else 1 / (float(fr) * v)
    out = []
    for k in paper.recognizer.figures():
        name = _RECOGNIZER_LABELS.get(k, k.replace("_", " "))
        value = ours[k]
        c = compare_figure(f"recognizer.{k}", None if value is None else float(value),
                           label=f"{label}: {name}" if label else name, paper=paper)
        out.append(c if documented else FigureComparison(**{**asdict(c), "note": ""}))
    return tuple(out)


_RECOGNIZER_LABELS = {
    "bag_correct": "bags: correct", "bag_false_rejection": "bags: false rejections",
    "bag_false_acceptance": "bags: false acceptances", "vocabulary_correct": "vocabulary: correct",
    "vocabulary_false_rejection": "vocabulary: false rejections",
    "vocabulary_false_acceptance": "vocabulary: false acceptances",
    "utterances_per_false_acceptance": "utterances per false acceptance",
    "utterances_per_false_rejection": "utterances per false rejection",
}


@dataclass(frozen=True)
class FindingComparison:
    """One structure finding of the paper (Sec. VI-A) held against one of our networks.

    ``data`` is the network (``labeled``/``recognized``; a finding the paper makes about
    both gives one comparison per network; ``both`` for findings about the data of both);
    ``expected`` are the words the finding names, ``held`` those for which it holds in
    ours (for data findings: the finding's words when it holds, else none).
    ``applicable`` is False when our network (or data) has no node the finding names,
    e.g. a custom vocabulary without "falling": the finding is then not held against
    it (``holds`` is False and ``note`` says which nodes are absent), and it is not
    counted among the comparisons.
    """

    id: str
    data: str
    quote: str
    expected: tuple[str, ...]
    held: tuple[str, ...]
    holds: bool
    note: str
    source: str
    applicable: bool = True


def compare_structure(parents: Mapping[str, Mapping[str, Sequence[str]]], datasets: Mapping | None = None,
                      paper: Paper | None = None) -> tuple[FindingComparison, ...]:
    """The paper's structure findings held against our networks.

    Parameters
    ----------
    parents : mapping name -> (mapping node -> parents)
        Our networks, by training set (``"labeled"``, ``"recognized"``); findings about
        a network that is absent are left out.
    datasets : mapping name -> Dataset, optional
        For the findings about the data (word counts, HandVel only when grasping).
    """
    paper = paper or load_paper()
    out = []

    def absent(f: StructureFinding, nodes: Iterable[str]) -> FindingComparison | None:
        """The finding as not applicable when a node it names is missing from ``nodes``."""
        have = set(nodes)
        named = (*f.words, *f.nodes, *(n for n in (f.node, f.given) if n))
        missing = list(dict.fromkeys(n for n in named if n not in have))
        if not missing:
            return None
        note = f"not applicable: this network has no {'node' if len(missing) == 1 else 'nodes'} " + ", ".join(
            map(repr, missing))
        return FindingComparison(f.id, f.data, f.quote, f.expected(), (), False, note, f.source, applicable=False)

    for f in paper.structure:
        names = ("labeled", "recognized") if f.data == "both" else (f.data,)
        if f.about_data:
            if datasets is None or any(n not in datasets for n in names):
                continue
            na = next((a for n in names if (a := absent(f, datasets[n].schema.names)) is not None), None)
            if na is not None:
                out.append(na)
                continue
            ok = all(f.holds_in(datasets[n]) for n in names)
            out.append(FindingComparison(f.id, f.data, f.quote, f.words, f.words if ok else (), ok, "", f.source))
            continue
        if f.check in ("same_in_both", "swapped"):
            if "labeled" not in parents or "recognized" not in parents:
                continue
            names = ("recognized",)  # held against the labeled network
        # A finding about both networks is held against each of them separately.
        diff = paper.difference(f"structure.{f.id}")
        for n in names:
            if n not in parents:
                continue
            keys = set(parents[n]) & (set(parents["labeled"]) if f.check in ("same_in_both", "swapped") else
                                      set(parents[n]))
            if (na := absent(f, keys)) is not None:
                out.append(replace(na, data=f.data if f.data != "both" else n))
                continue
            held = f.holds_for(parents[n], labeled=parents.get("labeled"))
            ok = held == f.expected()
            out.append(FindingComparison(f.id, f.data if f.data != "both" else n, f.quote, f.expected(), held, ok,
                                         diff.why if diff is not None and not ok else "", f.source))
    return tuple(out)


#: The paper calls the staged curves "relatively flat" above 300 examples without a
#: number. We call a curve flat there when the median at 300 has reached at least this
#: share of the gain from 100 examples to the full set (seed 0 on the authors' data:
#: labeled 74% soft and 100% hard, recognized 40% and 54%).
FLAT_SHARE = 2 / 3


def compare_staged(result: StagedResult, paper: Paper | None = None) -> tuple[FigureComparison, ...]:
    """The staged-learning setup and the medians behind the paper's "flat above 300".

    Besides the sizes and repetitions, one comparison per (data set, measure) when the
    sizes 100 and 300 were run: ours is the share of the median's gain from 100 examples
    to the largest size that is reached at 300 (see :data:`FLAT_SHARE`).
    """
    paper = paper or load_paper()
    src = paper.staged.source
    out = [
        FigureComparison("staged.sizes", "training sizes", None, " ".join(map(str, result.sizes)), float("nan"),
                         " ".join(map(str, paper.staged.sizes)), None, tuple(result.sizes) == paper.staged.sizes,
                         "", src),
        FigureComparison("staged.repetitions", "repetitions per size", float(result.repetitions),
                         str(result.repetitions), float(paper.staged.repetitions), str(paper.staged.repetitions),
                         float(result.repetitions - paper.staged.repetitions),
                         result.repetitions == paper.staged.repetitions, "", src),
    ]
    full = max(result.sizes)
    if not {100, 300} <= set(result.sizes) or full <= 300:
        return tuple(out)
    diff = paper.difference("staged.flat-above-300")
    for d in result.datasets:
        for measure in ("soft", "hard"):
            m100, m300, end = (float(np.median(result.scores(d, "with_affordances", n, measure)))
                               for n in (100, 300, full))
            share = 1.0 if end == m100 else (m300 - m100) / (end - m100)
            flat = share >= FLAT_SHARE
            out.append(FigureComparison(
                f"staged.flat-above-300.{d}.{measure}", f"{d} {measure}: medians at 100 / 300 / {full}",
                share, f"{m100:.2f} / {m300:.2f} / {end:.2f}", FLAT_SHARE, "relatively flat above 300", None, flat,
                diff.why if diff is not None and not flat else "", src))
    return tuple(out)


def compare_table4(tables: ExampleTables, paper: Paper | None = None) -> tuple[FigureComparison, ...]:
    """Table IV cell by cell: our best action and probability per (input, object) beside the paper's.

    Only the networks the paper has (``labeled``, ``recognized``) and its own objects and
    inputs are compared; ``ours`` is our probability, printed the paper's way (a dash when
    it prints as 0.00). A bold (best) cell that differs counts as a difference too.
    """
    paper = paper or load_paper()
    out = []
    for name, entries in tables.table4.items():
        if name not in paper.table4:
            continue
        t = paper.table4[name]
        for e in entries:
            if e.input not in t.inputs:
                continue
            best = None if e.best is None else e.best.object
            for r in e.rows:
                if r.object not in t.objects:
                    continue
                cell = t.cell(r.object, e.input)
                ours_best = best == r.object
                ours_text = cell.format(r.action, r.p) + ("*" if ours_best else "")
                paper_text = ("-" if cell.p is None else f"{cell.action} {cell.p.text}") + ("*" if cell.best else "")
                agrees = ours_text == paper_text
                out.append(FigureComparison(
                    f"table4.{name}.{e.input}.{r.object}", f"{name}: {e.input!r}, {r.object}", float(r.p), ours_text,
                    0.0 if cell.p is None else cell.p.value, paper_text,
                    None if cell.p is None else cell.p.difference(r.p), agrees, "", t.source))
    return tuple(out)


def compare_table5(tables: ExampleTables, paper: Paper | None = None) -> tuple[FigureComparison, ...]:
    """Table V: each product prod_w p(w | X_o) and each final score beside the paper's."""
    paper = paper or load_paper()
    out = []
    for name, table in tables.table5.items():
        if name not in paper.table5:
            continue
        t = paper.table5[name]
        for h in table.hypotheses:
            if h.words not in t.hypotheses:
                continue
            j = t.hypotheses.index(h.words)
            for o in h.per_object:
                if o.object not in t.objects:
                    continue
                printed = t.cells[t.objects.index(o.object)][j]
                out.append(compare_figure(f"table5.{name}.{h.words}.{o.object}", o.p, printed=printed,
                                          label=f"{name}: {h.words!r}, {o.object}", source=t.source, paper=paper))
            c = compare_figure(f"table5.{name}.{h.words}.score", h.score, printed=t.scores[j],
                               label=f"{name}: {h.words!r}, score", source=t.source, paper=paper)
            won, paper_won = table.best == h.words, t.best == h.words
            out.append(FigureComparison(**{**asdict(c), "ours_text": c.ours_text + ("*" if won else ""),
                                           "paper_text": c.paper_text + ("*" if paper_won else ""),
                                           "agrees": c.agrees and won == paper_won}))
    return tuple(out)


def paper_table4_frame(name: str, paper: Paper | None = None) -> pd.DataFrame:
    """The paper's Table IV (a) or (b) in the layout of ``ExampleTables.table4_frame``.

    Objects (data names) as rows, inputs as columns, cells as printed; ``attrs["best"]``
    lists the (object, input) cells printed in bold.
    """
    import pandas as pd

    t = (paper or load_paper()).table4[name]
    def cell(c) -> str:
        return "-" if c.p is None else f"{c.action} {c.p.text}"

    cells = {text: [cell(row[j]) for row in t.cells] for j, text in enumerate(t.inputs)}
    frame = pd.DataFrame(cells, index=pd.Index(t.objects, name="object"))
    frame.attrs["best"] = [(o, text) for text in t.inputs if (o := t.best(text)) is not None]
    return frame


def paper_table5_frame(name: str, paper: Paper | None = None) -> pd.DataFrame:
    """The paper's Table V (a) or (b) in the layout of ``ExampleTables.table5_frame`` (values)."""
    import pandas as pd

    t = (paper or load_paper()).table5[name]
    rows = {h: {"p(W)": t.recognizer_p[j].value,
                **{o: t.cells[i][j].value for i, o in enumerate(t.objects)}, "score": t.scores[j].value}
            for j, h in enumerate(t.hypotheses)}
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.name = "hypothesis"
    frame.attrs["best"] = t.best
    return frame


@dataclass(frozen=True)
class PaperComparison:
    """Comparisons with the paper and its citation: the ``"paper"`` part of a JSON document.

    Attributes
    ----------
    citation : str
        The full reference.
    short : str
        First author, journal and year.
    doi : str
    figures : tuple of FigureComparison
    findings : tuple of FindingComparison
        Structure findings, where the command compares them.
    """

    citation: str
    short: str
    doi: str
    figures: tuple[FigureComparison, ...] = ()
    findings: tuple[FindingComparison, ...] = ()

    @property
    def n_agree(self) -> int:
        """How many figures and findings agree with the paper."""
        return sum(c.agrees for c in self.figures) + sum(f.holds for f in self.findings)

    @property
    def n_compared(self) -> int:
        """How many figures and findings were compared (findings that are not applicable are not)."""
        return len(self.figures) + sum(f.applicable for f in self.findings)


def beside_paper(figures: Iterable[FigureComparison] = (), findings: Iterable[FindingComparison] = (),
                 paper: Paper | None = None) -> PaperComparison:
    """Bundle comparisons with the citation (see :class:`PaperComparison`).

    Examples
    --------
    >>> b = beside_paper([compare_figure("table6.labeled.with_affordances.soft", 0.9009)])
    >>> b.doi, b.n_agree, b.n_compared
    ('10.1109/TSMCB.2011.2172420', 1, 1)
    """
    paper = paper or load_paper()
    return PaperComparison(str(paper.citation), paper.citation.short, paper.citation.doi, tuple(figures),
                           tuple(findings))


def compare_dataset(*, experiments: int | None, descriptions: int | None, vocabulary_size: int | None,
                    instructions: int | None, paper: Paper | None = None) -> tuple[FigureComparison, ...]:
    """The sizes of the data set (Sec. V) beside ours; ``None`` leaves a figure out."""
    paper = paper or load_paper()
    d = paper.dataset
    ours = {"experiments": experiments, "descriptions": descriptions, "vocabulary_size": vocabulary_size,
            "instructions": instructions}
    out = []
    for key, value in ours.items():
        if value is None:
            continue
        published = getattr(d, key)
        diff = paper.difference(f"dataset.{key}")
        agrees = value == published
        out.append(FigureComparison(f"dataset.{key}", key.replace("_", " "), float(value), str(value),
                                    float(published), str(published), float(value - published), agrees,
                                    diff.why if diff is not None and not agrees else "", d.source))
    return tuple(out)


@dataclass(frozen=True)
class ReportPaper:
    """The paper's figures beside ours, per section of the report (section id -> comparison)."""

    sections: Mapping[str, PaperComparison]


#: Report section of each kind of structure finding.
_FINDING_SECTION = {"word_counts": "histogram", "no_affordance_arcs": "affordance-network",
                    "no_parents": "networks"}


def report_comparisons(*, dataset: Sequence[FigureComparison] = (), findings: Sequence[FindingComparison] = (),
                       tables: Sequence[FigureComparison] = (), accuracy: Sequence[FigureComparison] = (),
                       staged: Sequence[FigureComparison] = (), statistics: Sequence[FigureComparison] = (),
                       recognizer: Sequence[FigureComparison] = (), paper: Paper | None = None) -> ReportPaper:
    """Sort comparisons into the report's sections (``summary``, ``histogram``, ...)."""
    paper = paper or load_paper()
    kind = {f.id: f.check for f in paper.structure}
    by_section: dict[str, list[FindingComparison]] = {}
    for f in findings:
        by_section.setdefault(_FINDING_SECTION.get(kind[f.id], "word-groups"), []).append(f)
    parts: dict[str, tuple[Sequence[FigureComparison], Sequence[FindingComparison]]] = {
        "summary": (dataset, ()),
        "histogram": ((), by_section.get("histogram", [])),
        "affordance-network": ((), by_section.get("affordance-network", [])),
        "networks": ((), by_section.get("networks", [])),
        "word-groups": ((), by_section.get("word-groups", [])),
        "table4": ([c for c in tables if c.key.startswith("table4.")], ()),
        "table5": ([c for c in tables if c.key.startswith("table5.")], ()),
        "accuracy": (accuracy, ()),
        "staged": (staged, ()),
        "statistics": (statistics, ()),
        "recognizer": (recognizer, ()),
    }
    return ReportPaper({sid: beside_paper(figs, finds, paper=paper) for sid, (figs, finds) in parts.items()
                        if figs or finds})


def format_difference(d: float | None, *, percent: bool = False) -> str:
    """A difference for display: 4 decimals, scientific notation when tiny, or percentage points.

    >>> format_difference(0.00698), format_difference(-1.2e-9), format_difference(None)
    ('+0.0070', '-1.20e-09', '')
    >>> format_difference(-0.0037, percent=True)
    '-0.37 pt'
    """
    if d is None or not np.isfinite(d):
        return ""
    if percent:
        return f"{100 * d:+.2f} pt"
    return f"{d:+.4f}" if d == 0 or abs(d) >= 1e-3 else f"{d:+.2e}"


def comparison_frame(items: Iterable[FigureComparison]) -> pd.DataFrame:
    """One row per figure: label, ours, paper, difference, agrees, note (index: key)."""
    import pandas as pd

    rows = [{"key": c.key, "label": c.label, "ours": c.ours_text, "paper": c.paper_text,
             "difference": c.difference, "agrees": c.agrees, "note": c.note} for c in items]
    return pd.DataFrame(rows, columns=["key", "label", "ours", "paper", "difference", "agrees", "note"]).set_index(
        "key")
