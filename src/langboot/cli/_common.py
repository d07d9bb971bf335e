"""What every command shares: options, the error policy, output (text within 100
columns, or exactly one JSON document), progress bars and logging."""

from __future__ import annotations

import contextlib
import enum
import functools
import json
import logging
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape

import langboot
from langboot.errors import LangbootError, missing_extra

#: Text output is kept within this many columns.
MAX_WIDTH = 100


class _Console(Console):
    """A console that never cuts a figure short in a pipe or a file.

    Output that is not a terminal (a pipe, a redirect, ``-o FILE``) is laid out for 80
    columns by default, and rich shrinks a table that does not fit by truncating its
    cells (``89.…``). Here such a table is printed wider instead: at the narrowest width
    where rich cuts no cell (the longest word of each column, then the table's natural
    width). Figures stay whole, and everything that fits keeps within the console's
    width. A terminal keeps rich's layout (it shows what fits on the screen); ``--json``
    is the machine format either way.
    """

    #: Set while :func:`recording` writes what is printed to a file as well.
    keep_whole: bool = False

    def print(self, *objects: Any, **kwargs: Any) -> None:
        """rich's ``print``; tables that would be cut short get the width they need."""
        need = 0
        if kwargs.get("width") is None and (self.keep_whole or not self.is_terminal):
            need = max((self._whole_width(o) for o in objects), default=0)
        if need <= self.width:
            super().print(*objects, **kwargs)
            return
        saved = self._width
        self.width = need
        try:
            super().print(*objects, **kwargs)
        finally:
            self._width = saved

    def _whole_width(self, renderable: Any) -> int:
        """The width at which rich cuts no cell of a table (0 for anything else: text wraps)."""
        from rich.measure import Measurement
        from rich.table import Table

        if not isinstance(renderable, Table):
            return 0
        fits = Measurement.get(self, self.options.update_width(1 << 16), renderable)
        for width in (self.width, fits.minimum, fits.maximum):
            if width >= self.width and not self._cuts(renderable, width):
                return width
        return fits.maximum

    def _cuts(self, table: Any, width: int) -> bool:
        """Whether rendering ``table`` at ``width`` truncates a cell (more ellipses than its text has)."""
        rendered = "".join(s.text for s in self.render(table, self.options.update_width(width)))
        own = [table.title, table.caption, *(c for col in table.columns for c in (col.header, *col.cells))]
        return rendered.count("…") > sum(str(c).count("…") for c in own if c is not None)


def _console(stderr: bool = False) -> Console:
    c = _Console(stderr=stderr, soft_wrap=stderr)
    if c.width > MAX_WIDTH:
        c.width = MAX_WIDTH
    return c


console = _console()
err_console = _console(stderr=True)


class State:
    """Global options (set by the app callback)."""

    verbose: int = 0
    quiet: bool = False
    #: Set while a command writes its data to standard output (see :func:`take_stdout`).
    stdout_is_data: bool = False


# -- options shared by the commands ------------------------------------------------------

class Score(enum.StrEnum):
    bic = "bic"
    bdeu = "bdeu"
    k2 = "k2"


DataOpt = Annotated[
    Path, typer.Option("--data", help="A bayesian_net/ folder in the authors' layout (config/, data/).")
]
ModelOpt = Annotated[Path, typer.Option("--model", "-m", help="A model file written by 'langboot learn'.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print exactly one JSON document instead of text.")]
class _Printed:
    """Marks the shared "also write what is printed" option: :func:`handle_errors` checks
    its file before the command runs (:func:`langboot.cli._outputs.printed_output`)."""


PRINTED = _Printed()
OutputOpt = Annotated[
    Path | None,
    typer.Option("--output", "-o", help="Also write what is printed (text or JSON) to this file (- : print only)."),
    PRINTED,
]
def _nonzero_jobs(value: int) -> int:
    if value == 0:
        raise typer.BadParameter("--jobs must not be 0 (-1 = all cores, 1 = no worker processes)")
    return value


#: One --jobs convention everywhere: -1 = all cores (joblib's).
JobsOpt = Annotated[
    int, typer.Option("--jobs", "-j", callback=_nonzero_jobs, help="Worker processes (-1 = all cores).")
]
DEFAULT_JOBS = -1
ForceOpt = Annotated[
    bool, typer.Option("--force", help="Move an existing file or folder that langboot did not write aside "
                                       "(to NAME.orig) instead of refusing; nothing is ever deleted.")
]
SeedOpt = Annotated[int, typer.Option("--seed", min=0, help="Seed of every random choice.")]
ScoreOpt = Annotated[Score, typer.Option("--score", help="Structure score of K2 (the model's structure_score).")]
PriorOpt = Annotated[str, typer.Option("--word-prior", help="Word CPT prior: ml (paper), dirichlet:A or bdeu:ESS.")]


def n_jobs(jobs: int) -> int:
    """The number of worker processes ``--jobs`` means (-1 = all cores, -2 = all but one, ...)."""
    if jobs == 0:
        raise ValueError("--jobs must not be 0 (-1 = all cores, 1 = no worker processes)")
    import joblib

    return int(joblib.effective_n_jobs(jobs))


# -- errors ------------------------------------------------------------------------------

def fail(exc: BaseException) -> typer.Exit:
    """Print ``exc`` as one error line (markup escaped) and return the exit to raise (code 2)."""
    err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False)
    return typer.Exit(2)


def handle_errors(fn: Callable[..., Any]) -> Callable[..., Any]:
    """The one error policy: langboot's errors, bad values, missing files and missing
    optional extras become one line on stderr and exit status 2 (no traceback)."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            _check_printed_outputs(fn, kwargs)
            return fn(*args, **kwargs)
        except ImportError as exc:
            extra = exc if isinstance(exc, LangbootError) else missing_extra(exc)
            if extra is None:
                raise
            raise fail(extra) from None
        except (LangbootError, ValueError, OSError, KeyError) as exc:
            if isinstance(exc, KeyError) and not isinstance(exc, LangbootError):
                exc = LangbootError(f"missing entry {exc}")
            raise fail(exc) from None
        finally:
            _release_stdout()

    return wrapper


@functools.cache
def _printed_parameters(fn: Callable[..., Any]) -> tuple[str, ...]:
    """The parameters of a command that are the shared "also write what is printed" option."""
    import typing

    try:
        hints = typing.get_type_hints(fn, include_extras=True)
    except (NameError, TypeError):  # pragma: no cover - annotations that cannot be resolved
        return ()
    return tuple(name for name, h in hints.items()
                 if typing.get_origin(h) is Annotated and any(m is PRINTED for m in h.__metadata__))


def _paths_in(value: Any) -> list[Path]:
    """The paths an argument names (``--extra NAME=FILE`` included)."""
    if isinstance(value, Path):
        return [value]
    if isinstance(value, list | tuple):
        out: list[Path] = []
        for v in value:
            if isinstance(v, Path):
                out.append(v)
            elif isinstance(v, str) and v:
                out.append(Path(v.partition("=")[2] or v))
        return out
    return []


def _check_printed_outputs(fn: Callable[..., Any], kwargs: dict[str, Any]) -> None:
    """Check the file of each "also write what is printed" option before the work: every
    other path argument of the command is an input it may not overwrite."""
    names = _printed_parameters(fn)
    if not names:
        return
    from langboot.cli._outputs import printed_output

    inputs = [p for k, v in kwargs.items() if k not in names for p in _paths_in(v)]
    for name in names:
        if kwargs.get(name) is not None:
            printed_output(kwargs[name], inputs=inputs)


def take_stdout() -> None:
    """A command's data goes to standard output (``-o -``): its messages and ``--json``
    summary go to stderr instead, so the data stays whole."""
    State.stdout_is_data = True
    console.file = sys.stderr


def _release_stdout() -> None:
    if State.stdout_is_data:
        State.stdout_is_data = False
        console.file = None  # type: ignore[assignment]  # rich: back to sys.stdout


# -- output ------------------------------------------------------------------------------

def json_document(command: str, result: Any, paper: Any = None) -> str:
    """The one JSON shape of every command: ``{"command", "langboot_version", "result"}``,
    plus ``"paper"`` (the published figures beside ours, with the citation) where the
    command compares with the paper."""
    from langboot._json import to_jsonable

    doc = {"command": command, "langboot_version": langboot.__version__, "result": to_jsonable(result)}
    if paper is not None:
        doc["paper"] = to_jsonable(paper)
    return json.dumps(doc)


def emit_json(command: str, result: Any, output: Path | None = None, paper: Any = None) -> None:
    """Print exactly one JSON document (and write it to ``output``)."""
    from langboot._io import is_stdout, write_text_atomic
    from langboot.cli._outputs import PRINTED_TAG

    doc = json_document(command, result, paper)
    if output is not None and not is_stdout(output):
        write_text_atomic(output, doc + "\n", tag=PRINTED_TAG)
    (sys.stderr if State.stdout_is_data else sys.stdout).write(doc + "\n")


def paper_table(comparison: Any, title: str = "Beside the paper") -> Any:
    """A rich table of a :class:`langboot.experiments.paper.PaperComparison`: each figure,
    ours, the paper's, the difference; a mark on the figures whose difference is documented
    (the notes follow the table, see :func:`print_paper`)."""
    from rich.table import Table

    from langboot.experiments.paper import format_difference

    t = Table(title=title, title_justify="left")
    t.add_column("figure")
    t.add_column("ours", justify="right")
    t.add_column("paper", justify="right")
    t.add_column("difference", justify="right")
    t.add_column("")
    notes: dict[str, int] = {}
    for c in comparison.figures:
        delta = format_difference(c.difference, percent=c.paper_text.endswith("%"))
        mark = "" if c.agrees else "≠"
        if c.note:
            mark += f" [{notes.setdefault(c.note, len(notes) + 1)}]"
        t.add_row(escape(c.label), escape(c.ours_text), escape(c.paper_text), delta, mark)
    return t, notes


def print_paper(comparison: Any, title: str = "Beside the paper") -> None:
    """Print the comparison table, the documented reasons, and the citation."""
    table, notes = paper_table(comparison, title)
    if comparison.figures:
        console.print(table)
    for f in comparison.findings:
        if not f.applicable:
            console.print(f"[bold]{escape(f.id)}[/] ({f.data}): {escape(f.note)}", soft_wrap=False)
            continue
        verdict = "holds" if f.holds else f"differs (ours: {' '.join(f.held) or 'none'})"
        console.print(f"[bold]{escape(f.id)}[/] ({f.data}): {verdict}", soft_wrap=False)
        if f.note:
            notes.setdefault(f.note, len(notes) + 1)
    for note, k in notes.items():
        console.print(f"[dim][{k}] {escape(note)}[/]")
    console.print(f"[dim]{comparison.n_agree} of {comparison.n_compared} agree with the paper: "
                  f"{escape(comparison.short)}, doi:{comparison.doi}[/]")


@contextlib.contextmanager
def recording(output: Path | None) -> Iterator[None]:
    """Write what ``console`` prints inside the block to ``output`` as well (plain text).

    ``-`` and ``/dev/stdout`` print only. The file was checked before the work (see
    :func:`handle_errors`); it is tagged as a printed output, so a later run may replace it.
    """
    from langboot._io import is_stdout, write_text_atomic
    from langboot.cli._outputs import PRINTED_TAG

    if output is None or is_stdout(output):
        yield
        return
    console.begin_capture()
    console.keep_whole = True
    try:
        yield
    finally:
        console.keep_whole = False
        text = console.end_capture()
        sys.stdout.write(text)
    write_text_atomic(output, text, tag=PRINTED_TAG)


# -- progress and logging ----------------------------------------------------------------

@contextlib.contextmanager
def progress_bar() -> Iterator[Callable[[str, int, int], None]]:
    """A rich progress bar on stderr (none with --quiet); yields ``update(step, done, total)``."""
    if State.quiet:
        yield lambda step, done, total: None
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(TextColumn("{task.description:<28}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=err_console, transient=True) as bar:
        tasks: dict[str, Any] = {}

        def update(step: str, done: int, total: int) -> None:
            if step not in tasks:
                tasks[step] = bar.add_task(step, total=total)
            bar.update(tasks[step], completed=done, total=total)

        yield update


def setup_logging(verbose: int) -> None:
    """``-v``: langboot's INFO messages on stderr; ``-vv``: DEBUG."""
    if verbose <= 0:
        return
    from rich.logging import RichHandler

    logger = logging.getLogger("langboot")
    logger.setLevel(logging.DEBUG if verbose > 1 else logging.INFO)
    if not any(isinstance(h, RichHandler) for h in logger.handlers):
        logger.addHandler(RichHandler(console=err_console, show_path=False))
