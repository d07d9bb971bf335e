"""Renderings of the paper's example tables (Tables IV and V) computed by
:mod:`langboot.experiments.examples`: text, Markdown, HTML and LaTeX."""

from __future__ import annotations

import html
import textwrap

import pandas as pd

from langboot.experiments.examples import (
    PAPER_INPUTS,
    PAPER_NBEST,
    PAPER_OBJECTS,
    ExampleTables,
    example_tables,
    table4,
    table5,
)

__all__ = [
    "PAPER_INPUTS", "PAPER_NBEST", "PAPER_OBJECTS", "example_tables", "render_html", "render_latex",
    "render_markdown", "render_text", "table4", "table5",
]


# -- renderings: pandas frames of ExampleTables, marked and written by pandas --------------

TABLE4_TITLE = "Table IV ({name}): best action and p(a, F_o | W_s); '-' where p rounds to 0; * = best pair"
TABLE5_TITLE = "Table V ({name}): prod_w p(w | X_o) per object; score = p(W) x sum over objects; * = winner"


def _sci(p: float) -> str:
    return "0" if p == 0 else f"{p:.3g}"


def _table5_cells(frame: pd.DataFrame) -> pd.DataFrame:
    out = frame.map(_sci)
    out["p(W)"] = frame["p(W)"].map(lambda p: f"{p:.3f}")
    return out


def _best_mask(frame: pd.DataFrame, table: str) -> pd.DataFrame:
    """True on the marked cells: Table IV's best pairs, Table V's winning row."""
    mask = pd.DataFrame(False, index=frame.index, columns=frame.columns)
    if table == "table4":
        for obj, col in frame.attrs["best"]:
            mask.loc[obj, col] = True
    elif frame.attrs["best"] is not None:
        mask.loc[frame.attrs["best"], :] = True
    return mask


def _marked(cells: pd.DataFrame, mask: pd.DataFrame, mark) -> pd.DataFrame:
    return cells.where(~mask, cells.map(mark))


def _paper_table5_cells(name: str) -> pd.DataFrame:
    """The paper's Table V as printed (its own precision), in the layout of ours."""
    from langboot.data.paper import load_paper

    t = load_paper().table5[name]
    rows = {h: {"p(W)": t.recognizer_p[j].text, **{o: t.cells[i][j].text for i, o in enumerate(t.objects)},
                "score": t.scores[j].text} for j, h in enumerate(t.hypotheses)}
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.name = "hypothesis"
    return frame


def _frames(tables: ExampleTables, paper: bool = True):
    """(kind, name, frame of display strings, mask of marked cells, source) for every table.

    With ``paper``, each of our tables is followed by the paper's (source ``"paper"``)
    when the paper has one for that network and the same objects, inputs and hypotheses.
    """
    from langboot.data.paper import load_paper
    from langboot.experiments.paper import paper_table4_frame, paper_table5_frame

    published = load_paper()
    for name in tables.table4:
        f = tables.table4_frame(name)
        yield "table4", name, f, _best_mask(f, "table4"), "langboot"
        if paper and name in published.table4:
            p = paper_table4_frame(name)
            if list(p.index) == list(f.index) and list(p.columns) == list(f.columns):
                yield "table4", name, p, _best_mask(p, "table4"), "paper"
    for name in tables.table5:
        f = tables.table5_frame(name)
        yield "table5", name, _table5_cells(f), _best_mask(f, "table5"), "langboot"
        if paper and name in published.table5:
            p = paper_table5_frame(name)
            if list(p.index) == list(f.index) and list(p.columns) == list(f.columns):
                yield "table5", name, _paper_table5_cells(name), _best_mask(p, "table5"), "paper"


def agreement_lines(tables: ExampleTables) -> list[str]:
    """Per table of the paper: how many of its figures ours reproduce, and which differ."""
    from langboot.experiments.paper import compare_table4, compare_table5

    out = []
    for kind, comparisons in (("Table IV", compare_table4(tables)), ("Table V", compare_table5(tables))):
        for name in dict.fromkeys(c.key.split(".")[1] for c in comparisons):
            mine = [c for c in comparisons if c.key.split(".")[1] == name]
            bad = [c for c in mine if not c.agrees]
            out.append(f"{kind} ({name}) beside the paper: {len(mine) - len(bad)} of {len(mine)} figures agree"
                       + ("" if not bad else "; differ: " + "; ".join(
                           f"{c.label} ours {c.ours_text}, paper {c.paper_text}" for c in bad)))
    return out


def _title(kind: str, name: str, source: str) -> str:
    if source == "paper":
        from langboot.data.paper import load_paper

        t = load_paper()
        return f"{'Table IV' if kind == 'table4' else 'Table V'} ({name}) as published ({t.citation.short})"
    return (TABLE4_TITLE.format(name=name) if kind == "table4"
            else TABLE5_TITLE.format(name=name))


def render_text(tables: ExampleTables) -> str:
    """Plain text (``*`` after the best pair of each input and after the winner's score)."""
    out = []
    for kind, name, cells, mask, source in _frames(tables):
        out.append(_title(kind, name, source))
        if kind == "table4":
            shown = cells.where(mask, cells + " ").where(~mask, cells + "*")
        else:
            shown = cells.copy()
            shown["score"] = shown["score"] + [("*" if m else " ") for m in mask["score"]]
        out.append(shown.to_string(line_width=100))  # wide tables continue below, columns intact
        if source == "paper":
            out.append("")
            continue
        if kind == "table4":
            out += [f"  {e.input!r}: impossible in this context (every pair has probability 0)"
                    for e in tables.table4[name] if e.best is None]
        elif tables.table5[name].best is None:
            out.append("  no hypothesis fits the objects on the table")
        out.append("")
    out += [textwrap.fill(line, 100, subsequent_indent="  ") for line in agreement_lines(tables)]
    return "\n".join(out).rstrip() + "\n"


def render_markdown(tables: ExampleTables) -> str:
    """Markdown (pandas ``to_markdown``; the marked cells in bold)."""
    out = []
    for kind, name, cells, mask, source in _frames(tables):
        title = _title(kind, name, source).replace("*", "bold")
        shown = _marked(cells, mask, lambda c: f"**{c}**")
        best = tables.table5[name].best if source == "langboot" else None
        if kind == "table5" and best is not None:
            shown = shown.rename(index={best: f"**{best}**"})
        out += [f"**{title}**", "", shown.to_markdown(colalign=["left"] + ["right"] * shown.shape[1]), ""]
    out += [f"- {line}" for line in agreement_lines(tables)]
    return "\n".join(out) + "\n"


def _styler(cells: pd.DataFrame, mask: pd.DataFrame, css: str):
    return cells.style.apply(lambda _: mask.replace({True: css, False: ""}), axis=None)


def render_html(tables: ExampleTables, which: str | None = None) -> str:
    """HTML tables (pandas ``Styler``; class ``best`` on the marked cells). ``which``: "table4", "table5" or both."""
    out = []
    for kind, name, cells, mask, source in _frames(tables):
        if which not in (None, kind):
            continue
        if source == "paper":
            caption = html.escape(_title(kind, name, source))
        elif kind == "table4":
            caption = (f"Table IV, network learned on {html.escape(name)} data: best action and "
                       "p(a, F<sub>o</sub> | W<sub>s</sub>); &ndash; where it rounds to 0 at two decimals; "
                       '<span class="best">marked</span> = best pair for the input')
        else:
            caption = (f"Table V, network learned on {html.escape(name)} data: &prod;<sub>w</sub> "
                       "p(w | X<sub>o</sub>) per object; score = p(W) &times; sum over objects; "
                       '<span class="best">marked</span> = winner')
        classes = mask.replace({True: "best", False: ""})
        st = (cells.style.set_td_classes(classes).set_caption(caption)
              .set_table_attributes(f'class="example {kind}{" paper" if source == "paper" else ""}" '
                                    f'data-network="{html.escape(name)}" data-source="{source}"')
              .format(escape="html").format_index(escape="html", axis=0).format_index(escape="html", axis=1))
        out.append(st.to_html(table_uuid=f"{kind}-{name}{'-paper' if source == 'paper' else ''}"))
        if source == "langboot" and kind == "table5" and tables.table5[name].best is None:
            out.append("<p>No hypothesis fits the objects on the table.</p>")
    kinds = {"table4": "Table IV", "table5": "Table V"}
    lines = [line for line in agreement_lines(tables) if which is None or line.startswith(kinds[which] + " (")]
    if lines:
        out.append('<ul class="paper-agreement">' + "".join(f"<li>{html.escape(x)}</li>" for x in lines) + "</ul>")
    return "\n".join(out)


def render_latex(tables: ExampleTables) -> str:
    """LaTeX tabulars (pandas ``Styler.to_latex``, booktabs rules), the marked cells in bold."""
    out = []
    for kind, name, cells, mask, source in _frames(tables):
        shown = cells.replace({"-": "--"}) if kind == "table4" else cells
        st = (_styler(shown, mask, "textbf: --rwrap;").format(escape="latex")
              .format_index(escape="latex", axis=0).format_index(escape="latex", axis=1))
        what = "Table IV" if kind == "table4" else "Table V"
        out.append(f"% {what}, network learned on {name} data" + (", as published" if source == "paper" else ""))
        out.append(st.to_latex(hrules=True, column_format="l" + "r" * shown.shape[1]))
    return "\n".join(out)
