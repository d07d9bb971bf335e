"""CLI commands of the teaching store (registered on import): ``teach list | export | import | check``."""

from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from langboot.cli import app
from langboot.cli._common import ForceOpt, JsonOpt, console, emit_json, fail, handle_errors

teach_app = typer.Typer(
    name="teach",
    help="The teaching store: learners people taught, exported to and imported from the authors' layout.",
    no_args_is_help=True,
)
app.add_typer(teach_app, name="teach")

DatabaseOpt = Annotated[
    str | None,
    typer.Option("--database", envvar="LANGBOOT_DATABASE", show_envvar=True,
                 help="A SQLite file or a database URL (postgresql://user@host/db); default "
                      "~/.local/share/langboot/teach.sqlite."),
]


def _open(database):
    from langboot.store import TeachStore

    return TeachStore.open(database)


def _learner_row(learner) -> dict:
    return {"name": learner.name, "origin": learner.origin, "created": learner.created,
            "version": learner.version, "experiences": learner.n_experiences,
            "descriptions": learner.n_descriptions, "note": learner.note}


@teach_app.command("list")
@handle_errors
def list_learners(database: DatabaseOpt = None, json_out: JsonOpt = False) -> None:
    """List the learners: where each started, its experiences, active descriptions and version."""
    with _open(database) as store:
        learners = store.learners()
        url = store.url
    if json_out:
        emit_json("teach list", {"database": url, "learners": [_learner_row(x) for x in learners]})
        return
    t = Table(title=f"Learners in {escape(url)}")
    for col in ("name", "origin", "experiences", "descriptions", "version", "created"):
        t.add_column(col, justify="right" if col in ("experiences", "descriptions", "version") else "left")
    for x in learners:
        t.add_row(escape(x.name), x.origin, str(x.n_experiences), str(x.n_descriptions), str(x.version),
                  x.created.strftime("%Y-%m-%d %H:%M"))
    console.print(t if learners else f"no learners yet in {escape(url)}")


@teach_app.command("export")
@handle_errors
def export(
    learner: Annotated[str, typer.Argument(help="The learner to export.")],
    output: Annotated[Path, typer.Option("--output", "-o", help="Folder to write (the authors' layout).")],
    database: DatabaseOpt = None,
    force: ForceOpt = False,
    json_out: JsonOpt = False,
) -> None:
    """Write a learner in the authors' layout (+ teach.json): `langboot learn --data DIR` runs on it."""
    from langboot.store import export_learner
    from langboot.store.layout import bag_name

    with _open(database) as store:
        root = export_learner(store, learner, output, force=force)
        x = store.learner(learner)
    if json_out:
        emit_json("teach export", {"learner": _learner_row(x), "output": str(root)})
        return
    console.print(f"{x.n_experiences} experiences and {x.n_descriptions} descriptions of {escape(learner)!r} -> "
                  f"{escape(str(root))} (descriptions: data/{escape(bag_name(learner))}_aff_bag.txt)",
                  soft_wrap=True)


@teach_app.command("import")
@handle_errors
def import_(
    folder: Annotated[Path, typer.Argument(help="A folder in the authors' layout (an export, or bayesian_net/).")],
    name: Annotated[str | None, typer.Option("--name", help="The new learner's name (default: the exported "
                                                            "one, or the folder's name).")] = None,
    descriptions: Annotated[str, typer.Option(help="Without teach.json: labeled, recognized, or a bag file's "
                                                   "name in data/.")] = "labeled",
    database: DatabaseOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Read a folder in the authors' layout into a new learner (an export gives back the same learner)."""
    from langboot.store import import_learner

    with _open(database) as store:
        x = import_learner(store, folder, name=name, descriptions=descriptions)
    if json_out:
        emit_json("teach import", {"learner": _learner_row(x)})
        return
    console.print(f"imported {escape(x.name)!r}: {x.n_experiences} experiences, {x.n_descriptions} descriptions "
                  f"(version {x.version})", soft_wrap=True)


@teach_app.command("check")
@handle_errors
def check(database: DatabaseOpt = None, json_out: JsonOpt = False) -> None:
    """Check the database: SQLite's own checks, and every learner's history (exit status 2 on a problem)."""
    with _open(database) as store:
        problems = store.check_integrity()
        url, n = store.url, len(store.learners())
    if json_out:
        emit_json("teach check", {"database": url, "learners": n, "problems": problems})
    else:
        for p in problems:
            console.print(f"[red]problem:[/] {escape(p)}", soft_wrap=True)
        if not problems:
            console.print(f"{escape(url)}: sound ({n} learners)", soft_wrap=True)
    if problems:
        raise fail(ValueError(f"{len(problems)} problem(s) in {url}"))
