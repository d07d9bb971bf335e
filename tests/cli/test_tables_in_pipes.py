"""Tables keep every figure whole in a pipe or a file.

Output that is not a terminal is laid out for 80 columns; rich would shrink a table that
does not fit by cutting its cells (``89.…``). Each results table the CLI prints is
rendered here at 80 columns into a pipe (typer's runner: stdout is not a terminal), and
every number of every cell must appear intact in what was printed.
"""

from __future__ import annotations

import io
import re

import pytest
from rich.table import Table
from typer.testing import CliRunner

from langboot.cli import _common, app
from tests.helpers import require_shared

NUMBER = re.compile(r"[-+]?\d[\d.,:/%e+-]*")


@pytest.fixture
def tables(monkeypatch):
    """The tables printed through the CLI's console, at 80 columns."""
    printed: list[Table] = []
    real = _common._Console.print

    def print_and_keep(self, *objects, **kwargs):
        printed.extend(o for o in objects if isinstance(o, Table))
        return real(self, *objects, **kwargs)

    monkeypatch.setattr(_common._Console, "print", print_and_keep)
    monkeypatch.setattr(_common.console, "_width", 80)
    return printed


def cells(table: Table) -> list[str]:
    return [str(c) for col in table.columns for c in col.cells]


def assert_figures_whole(printed: list[Table], out: str) -> None:
    assert printed, "the command printed no table"
    for table in printed:
        for cell in cells(table):
            for figure in NUMBER.findall(cell):
                assert figure in out, f"{figure!r} of the cell {cell!r} (table {table.title!r}) is not whole"
    assert out.count("…") == sum(c.count("…") for t in printed for c in cells(t)), "a cell was truncated"


def run(*args) -> str:
    r = CliRunner().invoke(app, [str(a) for a in args])
    assert r.exit_code == 0, r.output
    return r.stdout


def test_a_table_wider_than_the_console_is_printed_whole_in_a_pipe():
    from langboot.cli._common import _Console

    out = io.StringIO()  # not a terminal
    c = _Console(file=out, width=80)
    t = Table(title="transcripts")
    for col in ("round", "lambda", "word acc", "bag ok", "FR", "FA", "exact", "bag err", "changed", "fixed",
                "broken", "locked", "note"):
        t.add_column(col, justify="right")
    t.add_row("N-best oracle", "0.5", "89.3%", "55.1%", "12.3%", "4.5%", "33.3%", "1172", "123", "45", "12", "3",
              "1234.5678")
    c.print(t)
    assert_figures_whole([t], out.getvalue())
    assert max(map(len, out.getvalue().splitlines())) > 80  # wider than the console, not cut
    assert c.width == 80  # only that table was printed wider

    narrow = Table()
    narrow.add_column("soft")
    narrow.add_row("0.901")
    out.seek(0), out.truncate()
    c.print(narrow)
    assert max(map(len, out.getvalue().splitlines())) < 20  # a table that fits is left as it is


def test_a_terminal_keeps_rich_layout():
    from langboot.cli._common import _Console

    out = io.StringIO()
    c = _Console(file=out, width=40, force_terminal=True, color_system=None)
    t = Table()
    for col in ("a long header", "another long header", "a third one"):
        t.add_column(col)
    t.add_row("123456789012", "123456789012", "123456789012")
    c.print(t)
    assert max(map(len, out.getvalue().splitlines())) <= 40


def test_the_demos_tables(tables, tmp_path):
    assert_figures_whole(tables, run("demo", "--experiments", 40, "--no-report", "-o", tmp_path / "out"))


@pytest.mark.shared
@pytest.mark.parametrize("args", [
    ("reproduce",),
    ("staged", "--repetitions", 2, "--sizes", "100,400", "-j", 1, "--baseline", "-o", "{tmp}/runs.csv"),
    ("speech", "score"),
], ids=["reproduce", "staged", "speech-score"])
def test_the_tables_on_the_authors_data(tables, tmp_path, args):
    args = [str(a).format(tmp=tmp_path) for a in args]
    assert_figures_whole(tables, run(*args, "--data", require_shared()))


@pytest.mark.shared
def test_the_model_commands_tables(tables, tmp_path):
    model = tmp_path / "model.json"
    run("learn", "--data", require_shared(), "-o", model)
    for args in (("structure",), ("instruct", "--object", "green2 small box", "--object", "yellow medium circle",
                                  "rises yellow"),
                 ("rescore", "--object", "green2 small box", "--object", "blue big box",
                  "--hypothesis", "tapping small sliding:0.1", "--hypothesis", "tapped ball rolls:0.01")):
        tables.clear()
        assert_figures_whole(tables, run(args[0], "--model", model, *args[1:]))


@pytest.mark.slow
def test_the_iterative_learning_tables(tables, tmp_path):
    """The widest tables: ``speech iterate``'s rounds (12 columns), on a tiny spoken demo world."""
    import importlib.util
    import shutil

    from tests.speech.conftest import _require  # the same install check as the speech tests

    _require(shutil.which("espeak-ng") is not None, "espeak-ng", "apt-get install espeak-ng")
    _require(importlib.util.find_spec("pocketsphinx") is not None, "pocketsphinx", "pip install pocketsphinx")
    world, build = tmp_path / "world", tmp_path / "build"
    run("demo", "-o", world, "--experiments", 6, "--descriptions-per-experiment", 2, "--no-report")
    run("speech", "build", "--data", world / "data", "-o", build, "--lattice", "--lattice-wbeam", "1e-20", "-j", 1)
    tables.clear()
    out = run("speech", "iterate", "--build", build, "-o", tmp_path / "iterated", "--rounds", 2, "--folds", 2)
    assert any("transcripts" in str(t.title) for t in tables)
    assert_figures_whole(tables, out)
