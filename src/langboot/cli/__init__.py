"""The ``langboot`` command line: converts arguments, calls the library, prints.

Every command follows one policy (:mod:`langboot.cli._common`): ``--json`` prints
exactly one JSON document ``{"command", "langboot_version", "result"}``; ``-o/--output``
names the file a command writes; ``-j/--jobs`` counts worker processes (-1 = all
cores); errors are one line on stderr and exit status 2; text stays within 100 columns.

The command modules do without ``from __future__ import annotations``: typer reads the
annotations of every registered command at each start, and as strings they would each
be compiled and evaluated first (about 50 ms of every command's start-up, measured with
``benchmarks/bench_startup.py``).
"""

from typing import Annotated

import typer

import langboot
from langboot.cli._common import State, console, setup_logging

app = typer.Typer(
    name="langboot",
    help="A robot learns what words mean from its own manipulation experience.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        console.print(f"langboot {langboot.__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _options(
    ctx: typer.Context,
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
    verbose: Annotated[int, typer.Option("--verbose", "-v", count=True, help="Log what langboot does (-vv: more).")]
    = 0,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bars.")] = False,
) -> None:
    """A robot learns what words mean from its own manipulation experience."""
    State.verbose, State.quiet = verbose, quiet
    setup_logging(verbose)
    # The command's limits are the environment's as the command starts (LANGBOOT_<NAME>),
    # also when the command line runs inside a process that read its limits earlier.
    from langboot import limits

    try:
        ctx.with_resource(limits.override(limits.from_environment()))
    except ValueError:
        pass  # a variable that is not a number: the first limit checked names it (and --help still works)


# Each module registers its commands on ``app`` when imported.
from langboot.cli import core as _core  # noqa: E402,F401
from langboot.cli import explore as _explore  # noqa: E402,F401
from langboot.cli import physics as _physics  # noqa: E402,F401
from langboot.cli import report as _report  # noqa: E402,F401
from langboot.cli import serve as _serve  # noqa: E402,F401
from langboot.cli import speech as _speech  # noqa: E402,F401
from langboot.cli import sweep as _sweep  # noqa: E402,F401
from langboot.cli import teach as _teach  # noqa: E402,F401
from langboot.cli import world as _world  # noqa: E402,F401


def main() -> None:
    """Entry point of the ``langboot`` script (and of ``python -m langboot``).

    Usage errors (an unknown option, a bad value) follow the one error policy too:
    one line naming the option, exit status 2. SIGTERM (and SIGHUP) clean up exactly
    like Ctrl-C: temporary outputs are removed, worker processes are stopped, and the
    old output stays as it was.
    """
    import sys

    from rich.markup import escape

    from langboot._process import terminate_on_sigterm

    try:  # typer >= 0.25 ships its own copy of click
        from typer._click.exceptions import UsageError
    except ImportError:  # pragma: no cover - older typer uses click itself
        from click import UsageError

    from langboot.cli._common import err_console

    try:
        with terminate_on_sigterm():
            code = app(standalone_mode=False)
    except UsageError as exc:
        if not exc.format_message().strip():  # no arguments: the help was printed
            sys.exit(2)
        where = f" (see: {exc.ctx.command_path} --help)" if exc.ctx is not None else ""
        err_console.print(f"[bold red]error:[/] {escape(exc.format_message())}{where}", highlight=False)
        sys.exit(2)
    except typer.Abort:
        err_console.print("[bold red]interrupted[/]")
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)
