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
from langboot.cli import physics as _physics  # noqa: E402,F401
from langboot.cli import report as _report  # noqa: E402,F401
from langboot.cli import serve as _serve  # noqa: E402,F401
from langboot.cli import speech as _speech  # noqa: E402,F401
from langboot.cli import sweep as _sweep  # noqa: E402,F401
from langboot.cli import world as _world  # noqa: E402,F401


def main() -> None:
    """Entry point of the ``langboot`` script.

    SIGTERM (and SIGHUP) clean up exactly like Ctrl-C: temporary outputs are removed,
    worker processes are stopped, and the old output stays as it was (issue 9).
    """
    from langboot._process import terminate_on_sigterm

    with terminate_on_sigterm():
        app()
