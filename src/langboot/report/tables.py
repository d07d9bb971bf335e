"""Renderings of the paper's example tables (Tables IV and V) computed by
:mod:`langboot.experiments.examples`: text, Markdown, HTML and LaTeX."""

from __future__ import annotations

import html

from langboot.experiments.examples import (
    DASH_BELOW,
    PAPER_INPUTS,
    PAPER_NBEST,
    PAPER_OBJECTS,
    example_tables,
    table4,
    table5,
)

__all__ = [
    "PAPER_INPUTS", "PAPER_NBEST", "PAPER_OBJECTS", "example_tables", "render_html", "render_latex",
    "render_markdown", "render_text", "table4", "table5",
]


# -- renderings -----------------------------------------------------------------------

def _sci(p: float) -> str:
    return "0" if p == 0 else f"{p:.3g}"


def _is_best(row: dict, best: dict | None) -> bool:
    return best is not None and row["object"] == best["object"] and row["action"] == best["action"]


def _table4_grid(entries: list[dict]) -> tuple[list[str], list[list[tuple[str, bool]]]]:
    """Objects as rows, inputs as columns; cells ``("tap 0.35", is_best)``."""
    objects = [r["object"] for r in entries[0]["rows"]] if entries else []
    grid = []
    for k in range(len(objects)):
        cells = []
        for e in entries:
            row = e["rows"][k]
            text = "-" if row["p"] < DASH_BELOW else f"{row['action']} {row['p']:.2f}"
            cells.append((text, _is_best(row, e["best"])))
        grid.append(cells)
    return objects, grid


def render_text(tables: dict) -> str:
    """Plain-text rendering (``*`` marks the global best of each input and the winner)."""
    lines = []
    for name, entries in tables["table4"].items():
        lines.append(f"Table IV ({name}): best action and p(a, F_o | W_s); '-' below {DASH_BELOW}; * = best")
        objects, grid = _table4_grid(entries)
        heads = [e["input"] for e in entries]
        w0 = max([len(o) for o in objects] + [6])
        ws = [max(len(h), 11) for h in heads]
        lines.append("object".ljust(w0) + "  " + "  ".join(h.rjust(w) for h, w in zip(heads, ws, strict=True)))
        for obj, cells in zip(objects, grid, strict=True):
            cols = [(t + ("*" if b else " ")).rjust(w) for (t, b), w in zip(cells, ws, strict=True)]
            lines.append(obj.ljust(w0) + "  " + "  ".join(cols))
        for e in entries:
            if e["best"] is None:
                lines.append(f"  {e['input']!r}: impossible in this context (every pair has probability 0)")
        lines.append("")
    for name, t in tables["table5"].items():
        lines.append(f"Table V ({name}): prod_w p(w | X_o) per object, score = p(W) * sum over objects; * = winner")
        objects = [p["object"] for p in t["hypotheses"][0]["per_object"]] if t["hypotheses"] else []
        w0 = max([len(h["words"]) for h in t["hypotheses"]] + [10])
        lines.append("hypothesis".ljust(w0) + "  p(W)   " + "  ".join(o.rjust(max(len(o), 9)) for o in objects)
                     + "      score")
        for h in t["hypotheses"]:
            mark = "*" if h["words"] == t["best"] else " "
            row = "  ".join(_sci(p["p"]).rjust(max(len(o), 9)) for p, o in zip(h["per_object"], objects, strict=True))
            lines.append(f"{h['words'].ljust(w0)}  {h['asr_p']:.3f}  {row}  {_sci(h['score']).rjust(9)}{mark}")
        if t["best"] is None:
            lines.append("  no hypothesis fits the objects on the table")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def render_markdown(tables: dict) -> str:
    """Markdown rendering (the best cells in bold)."""
    out = []
    for name, entries in tables["table4"].items():
        objects, grid = _table4_grid(entries)
        out.append(f"**Table IV ({name})**: best action and p(a, F_o | W_s); `-` below {DASH_BELOW}; "
                   "bold = best pair for the input\n")
        out.append("| object | " + " | ".join(e["input"] for e in entries) + " |")
        out.append("|---|" + "---:|" * len(entries))
        for obj, cells in zip(objects, grid, strict=True):
            out.append(f"| {obj} | " + " | ".join(f"**{t}**" if b else t for t, b in cells) + " |")
        out.append("")
    for name, t in tables["table5"].items():
        objects = [p["object"] for p in t["hypotheses"][0]["per_object"]] if t["hypotheses"] else []
        out.append(f"**Table V ({name})**: prod p(w | X_o) per object; score = p(W) x sum; bold = winner\n")
        out.append("| hypothesis | p(W) | " + " | ".join(objects) + " | score |")
        out.append("|---|---:|" + "---:|" * len(objects) + "---:|")
        for h in t["hypotheses"]:
            win = h["words"] == t["best"]
            words = f"**{h['words']}**" if win else h["words"]
            score = f"**{_sci(h['score'])}**" if win else _sci(h["score"])
            out.append(f"| {words} | {h['asr_p']:.3f} | " + " | ".join(_sci(p["p"]) for p in h["per_object"])
                       + f" | {score} |")
        out.append("")
    return "\n".join(out)


def render_html(tables: dict, which: str | None = None) -> str:
    """HTML tables (class ``best`` on the marked cells). ``which``: "table4", "table5" or both."""
    e = html.escape
    out = []
    if which in (None, "table4"):
        for name, entries in tables["table4"].items():
            objects, grid = _table4_grid(entries)
            out.append(f'<table class="example table4" data-network="{e(name)}">')
            out.append(f"<caption>Table IV, network learned on {e(name)} data: best action and "
                       f"p(a, F<sub>o</sub> | W<sub>s</sub>); &ndash; below {DASH_BELOW}; "
                       "<span class=\"best\">marked</span> = best pair for the input</caption>")
            out.append("<thead><tr><th>object</th>" + "".join(f"<th>{e(x['input'])}</th>" for x in entries)
                       + "</tr></thead><tbody>")
            for obj, cells in zip(objects, grid, strict=True):
                tds = "".join(
                    f'<td class="best">{e(t)}</td>' if b else f"<td>{e(t)}</td>" for t, b in cells
                )
                out.append(f"<tr><th>{e(obj)}</th>{tds}</tr>")
            out.append("</tbody></table>")
    if which in (None, "table5"):
        for name, t in tables["table5"].items():
            objects = [p["object"] for p in t["hypotheses"][0]["per_object"]] if t["hypotheses"] else []
            out.append(f'<table class="example table5" data-network="{e(name)}">')
            out.append(f"<caption>Table V, network learned on {e(name)} data: "
                       "&prod;<sub>w</sub> p(w | X<sub>o</sub>) per object; score = p(W) &times; sum over "
                       "objects; <span class=\"best\">marked</span> = winner</caption>")
            out.append("<thead><tr><th>hypothesis</th><th>p(W)</th>" + "".join(f"<th>{e(o)}</th>" for o in objects)
                       + "<th>score</th></tr></thead><tbody>")
            for h in t["hypotheses"]:
                cls = ' class="best"' if h["words"] == t["best"] else ""
                tds = "".join(f"<td>{_sci(p['p'])}</td>" for p in h["per_object"])
                out.append(f"<tr{cls}><th>{e(h['words'])}</th><td>{h['asr_p']:.3f}</td>{tds}"
                           f"<td>{_sci(h['score'])}</td></tr>")
            out.append("</tbody></table>")
            if t["best"] is None:
                out.append("<p>No hypothesis fits the objects on the table.</p>")
    return "\n".join(out)


def _tex(s: str) -> str:
    return s.replace("\\", r"\textbackslash{}").replace("_", r"\_").replace("&", r"\&").replace("%", r"\%")


def render_latex(tables: dict) -> str:
    """LaTeX tabulars (booktabs), the best cells in bold."""
    out = []
    for name, entries in tables["table4"].items():
        objects, grid = _table4_grid(entries)
        out.append("% Table IV, network learned on " + _tex(name) + " data")
        out.append(r"\begin{tabular}{l" + "r" * len(entries) + "}")
        out.append(r"\toprule")
        out.append("object & " + " & ".join(_tex(x["input"]) for x in entries) + r" \\")
        out.append(r"\midrule")
        for obj, cells in zip(objects, grid, strict=True):
            tex_cells = [("--" if t == "-" else _tex(t)) for t, _ in cells]
            tex_cells = [rf"\textbf{{{c}}}" if b else c for c, (_, b) in zip(tex_cells, cells, strict=True)]
            out.append(_tex(obj) + " & " + " & ".join(tex_cells) + r" \\")
        out.append(r"\bottomrule")
        out.append(r"\end{tabular}")
        out.append("")
    for name, t in tables["table5"].items():
        objects = [p["object"] for p in t["hypotheses"][0]["per_object"]] if t["hypotheses"] else []
        out.append("% Table V, network learned on " + _tex(name) + " data")
        out.append(r"\begin{tabular}{lr" + "r" * len(objects) + "r}")
        out.append(r"\toprule")
        out.append(r"hypothesis & $p(W)$ & " + " & ".join(_tex(o) for o in objects) + r" & score \\")
        out.append(r"\midrule")
        for h in t["hypotheses"]:
            win = h["words"] == t["best"]
            tex = [_tex(h["words"]), f"{h['asr_p']:.3f}"] + [_sci(p["p"]) for p in h["per_object"]]
            tex.append(_sci(h["score"]))
            if win:
                tex = [rf"\textbf{{{c}}}" for c in tex]
            out.append(" & ".join(tex) + r" \\")
        out.append(r"\bottomrule")
        out.append(r"\end{tabular}")
        out.append("")
    return "\n".join(out)
