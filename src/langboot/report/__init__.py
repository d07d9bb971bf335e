"""The results report: structure figures, the paper's example tables, staged learning,
statistics, all in one HTML page (:func:`write_report`).

Submodules load on first use, so that ``langboot.report.tables`` (pandas only) works
without the report extra (Jinja2, matplotlib, graphviz) that the page needs.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "PAPER_INPUTS": "tables", "PAPER_NBEST": "tables", "PAPER_OBJECTS": "tables", "example_tables": "tables",
    "render_html": "tables", "render_latex": "tables", "render_markdown": "tables", "render_text": "tables",
    "table4": "tables", "table5": "tables", "SECTIONS": "writer", "write_report": "writer",
    "render_report": "writer",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"langboot.report.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'langboot.report' has no attribute {name!r}")
