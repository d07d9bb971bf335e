"""The results report: structure figures, the paper's example tables, staged learning,
statistics, all in one HTML page (:func:`write_report`)."""

from langboot.report.tables import (
    PAPER_INPUTS,
    PAPER_NBEST,
    PAPER_OBJECTS,
    example_tables,
    render_html,
    render_latex,
    render_markdown,
    render_text,
    table4,
    table5,
)
from langboot.report.writer import SECTIONS, write_report

__all__ = [
    "PAPER_INPUTS", "PAPER_NBEST", "PAPER_OBJECTS", "SECTIONS", "example_tables", "render_html",
    "render_latex", "render_markdown", "render_text", "table4", "table5", "write_report",
]
