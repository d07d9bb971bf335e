"""The README is the front door: short, its Python runs, its commands and extras exist.

It must stay at 200 lines or fewer, start with the two ``make`` commands, run every
``python`` block as shown (on the simulated world: no data needed), name only real CLI
commands in its table of commands, list exactly the extras that pyproject.toml
declares, and link only to files that exist.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TEXT = README.read_text(encoding="utf-8")


def blocks(language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```$", TEXT, re.S | re.M)


def section(title: str) -> str:
    match = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", TEXT, re.S | re.M)
    assert match, f"README.md has no section '## {title}'"
    return match.group(1)


def table_column(title: str) -> list[str]:
    """The first cell of every body row of the section's table."""
    rows = [line for line in section(title).splitlines() if line.startswith("|")]
    return [row.split("|")[1].strip() for row in rows[2:]]


def test_it_is_short_and_starts_with_the_two_make_commands():
    assert len(TEXT.splitlines()) <= 200
    first = re.search(r"```sh\n(.*?)```", TEXT, re.S)
    assert TEXT.index("```") < TEXT.index("\n## "), "the make commands come before any section"
    assert [line.split()[:2] for line in first.group(1).splitlines()] == [["make", "demo"], ["make", "test"]]


def test_it_has_the_sections_a_newcomer_looks_for():
    titles = re.findall(r"^## (.+)$", TEXT, re.M)
    for title in ("Install", "Quick start in Python", "Quick start on the command line", "Commands",
                  "Documentation", "Limits"):
        assert title in titles
    assert "10.1109/TSMCB.2011.2172420" in TEXT  # the citation


def test_its_python_blocks_run(tmp_path, monkeypatch, capsys):
    code = blocks("python")
    assert code, "the README has a Python quick start"
    monkeypatch.chdir(tmp_path)
    for block in code:
        exec(compile(block, str(README), "exec"), {"__name__": "__readme__"})
    printed = capsys.readouterr().out.splitlines()
    # the comments say what the quick start prints; hold them to it
    assert printed[0] == "('Action', 'Shape')"
    assert 0.8 < float(printed[1]) <= 1
    assert printed[2:] == ["grasp yellow small circle", "True"]
    assert (tmp_path / "model.json").is_file()


def cli_commands() -> set[str]:
    """Every command path of the CLI: ``demo``, ``world simulate``, ..."""
    import typer

    from langboot.cli import app

    found: set[str] = set()

    def walk(command, prefix: str) -> None:
        # typer may ship its own copy of click: a group is whatever has subcommands
        for name, sub in getattr(command, "commands", {}).items():
            found.add(f"{prefix}{name}")
            walk(sub, f"{prefix}{name} ")

    walk(typer.main.get_command(app), "")
    return found


def test_the_commands_table_names_real_commands():
    named = [cell.strip("`") for cell in table_column("Commands")]
    assert len(named) >= 15
    assert all(n.startswith("langboot ") for n in named), named
    real = cli_commands()
    unknown = [n for n in named if n.removeprefix("langboot ") not in real]
    assert unknown == []
    assert len(set(named)) == len(named)
    top = {c for c in real if " " not in c}
    groups = {c.split()[0] for c in real if " " in c}
    listed = {n.split()[1] for n in named}
    assert listed >= top - groups, "every top-level command is in the table"
    assert {n.split()[1] for n in named if len(n.split()) > 2} == groups


def test_the_extras_table_lists_the_extras_of_pyproject():
    extras = set(tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
                 ["optional-dependencies"])
    listed = {cell.strip("`") for cell in table_column("Install")}
    assert listed == extras - {"dev"}


@pytest.mark.parametrize("target", sorted(set(re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", TEXT))))
def test_every_local_link_resolves(target):
    assert (ROOT / target).exists(), f"README.md links to {target}, which does not exist"
