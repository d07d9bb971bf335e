"""Renderings of the paper's example tables (Tables IV and V) computed by
:mod:`langboot.experiments.examples`: text, Markdown, HTML and LaTeX."""

from __future__ import annotations

import html

import pandas as pd

from langboot.experiments.examples import (
    DASH_BELOW,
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

TABLE4_TITLE = "Table IV ({name}): best action and p(a, F_o | W_s); '-' below {dash}; * = best pair for the input"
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


def _frames(tables: ExampleTables):
    """(kind, name, frame of display strings, mask of marked cells) for every table."""
    for name in tables.table4:
        f = tables.table4_frame(name)
        yield "table4", name, f, _best_mask(f, "table4")
    for name in tables.table5:
        f = tables.table5_frame(name)
        yield "table5", name, _table5_cells(f), _best_mask(f, "table5")


def render_text(tables: ExampleTables) -> str:
    """Plain text (``*`` after the best pair of each input and after the winner's score)."""
    out = []
    for kind, name, cells, mask in _frames(tables):
        if kind == "table4":
            out.append(TABLE4_TITLE.format(name=name, dash=DASH_BELOW))
            shown = cells.where(mask, cells + " ").where(~mask, cells + "*")
        else:
            out.append(TABLE5_TITLE.format(name=name))
            shown = cells.copy()
            shown["score"] = shown["score"] + [("*" if m else " ") for m in mask["score"]]
        out.append(shown.to_string(line_width=100))  # wide tables continue below, columns intact
        if kind == "table4":
            out += [f"  {e.input!r}: impossible in this context (every pair has probability 0)"
                    for e in tables.table4[name] if e.best is None]
        elif tables.table5[name].best is None:
            out.append("  no hypothesis fits the objects on the table")
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def render_markdown(tables: ExampleTables) -> str:
    """Markdown (pandas ``to_markdown``; the marked cells in bold)."""
    out = []
    for kind, name, cells, mask in _frames(tables):
        title = (TABLE4_TITLE.format(name=name, dash=DASH_BELOW) if kind == "table4"
                 else TABLE5_TITLE.format(name=name)).replace("*", "bold")
        shown = _marked(cells, mask, lambda c: f"**{c}**")
        if kind == "table5" and tables.table5[name].best is not None:
            shown = shown.rename(index={tables.table5[name].best: f"**{tables.table5[name].best}**"})
        out += [f"**{title}**", "", shown.to_markdown(colalign=["left"] + ["right"] * shown.shape[1]), ""]
    return "\n".join(out)


def _styler(cells: pd.DataFrame, mask: pd.DataFrame, css: str):
    return cells.style.apply(lambda _: mask.replace({True: css, False: ""}), axis=None)


def render_html(tables: ExampleTables, which: str | None = None) -> str:
    """HTML tables (pandas ``Styler``; class ``best`` on the marked cells). ``which``: "table4", "table5" or both."""
    out = []
    for kind, name, cells, mask in _frames(tables):
        if which not in (None, kind):
            continue
        if kind == "table4":
            caption = (f"Table IV, network learned on {html.escape(name)} data: best action and "
                       f"p(a, F<sub>o</sub> | W<sub>s</sub>); &ndash; below {DASH_BELOW}; "
                       '<span class="best">marked</span> = best pair for the input')
        else:
            caption = (f"Table V, network learned on {html.escape(name)} data: &prod;<sub>w</sub> "
                       "p(w | X<sub>o</sub>) per object; score = p(W) &times; sum over objects; "
                       '<span class="best">marked</span> = winner')
        classes = mask.replace({True: "best", False: ""})
        st = (cells.style.set_td_classes(classes).set_caption(caption)
              .set_table_attributes(f'class="example {kind}" data-network="{html.escape(name)}"')
              .format(escape="html").format_index(escape="html", axis=0).format_index(escape="html", axis=1))
        out.append(st.to_html(table_uuid=f"{kind}-{name}"))
        if kind == "table5" and tables.table5[name].best is None:
            out.append("<p>No hypothesis fits the objects on the table.</p>")
    return "\n".join(out)


def render_latex(tables: ExampleTables) -> str:
    """LaTeX tabulars (pandas ``Styler.to_latex``, booktabs rules), the marked cells in bold."""
    out = []
    for kind, name, cells, mask in _frames(tables):
        shown = cells.replace({"-": "--"}) if kind == "table4" else cells
        st = (_styler(shown, mask, "textbf: --rwrap;").format(escape="latex")
              .format_index(escape="latex", axis=0).format_index(escape="latex", axis=1))
        what = "Table IV" if kind == "table4" else "Table V"
        out.append(f"% {what}, network learned on {name} data")
        out.append(st.to_latex(hrules=True, column_format="l" + "r" * shown.shape[1]))
    return "\n".join(out)
