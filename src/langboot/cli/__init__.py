"""The ``langboot`` command line: converts arguments and calls the library."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="langboot",
    help="A robot learns what words mean from its own manipulation experience.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

# Each module registers its commands on ``app`` when imported.
from langboot.cli import core as _core  # noqa: E402,F401
from langboot.cli import report as _report  # noqa: E402,F401
from langboot.cli import speech as _speech  # noqa: E402,F401
from langboot.cli import sweep as _sweep  # noqa: E402,F401
from langboot.cli import world as _world  # noqa: E402,F401


def main() -> None:
    """Entry point of the ``langboot`` script."""
    app()
