"""Generate the site's navigation and its API reference (run by mkdocs-gen-files).

The API reference has one page per name of ``langboot.__all__``: the public API and
nothing else (CONTRIBUTING.md). Each page documents the object where it is defined,
since the package exports it lazily (PEP 562) and static analysis cannot follow that.

The navigation (``SUMMARY.md``, read by mkdocs-literate-nav) lists the pages below in
this order when they exist, then every other page under "More", so no page is left out
and none is listed before it exists.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mkdocs_gen_files

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT / "src"))  # document this tree's langboot, whatever is installed

import langboot  # noqa: E402

#: (section, [(title, page)]): the order of the navigation.
NAV: list[tuple[str | None, list[tuple[str, str]]]] = [
    (None, [("Home", "README.md"), ("Tutorial", "tutorial.md")]),
    ("Guides", [
        ("The demo", "demo.md"),
        ("The command line", "cli.md"),
        ("From Python", "python.md"),
        ("Iterative learning", "iterative.md"),
        ("Language", "language.md"),
        ("Refusing impossible requests", "refusal.md"),
        ("Exploring", "explore.md"),
        ("The web app", "web.md"),
        ("Teach mode", "teach.md"),
        ("The teaching store", "store.md"),
        ("Sweeps and Dask", "sweeps.md"),
        ("Limits and safety", "limits.md"),
    ]),
    ("How it works", [
        ("The method", "method.md"),
        ("The paper's figures beside ours", "paper.md"),
        ("The physics world", "physics.md"),
    ]),
    ("Results", [
        ("The paper", "results/paper.md"),
        ("The physics world", "results/physics.md"),
        ("Speech", "results/speech.md"),
        ("Iterative learning", "results/iterative-learning.md"),
        ("Benchmarks", "results/benchmarks.md"),
    ]),
]
#: Files of the repository's root that the site shows too (links into docs/ rewritten).
PROJECT = [("Contributing", "CONTRIBUTING.md"), ("Changelog", "CHANGELOG.md")]


def api_pages() -> list[tuple[str, str]]:
    """Write ``api/NAME.md`` for each exported name; return their (title, page)."""
    pages = []
    with mkdocs_gen_files.open("api/index.md", "w") as f:
        f.write("# API reference\n\nWhat `import langboot` exports (`langboot.__all__`); only these names are API.\n\n")
        for name in langboot.__all__:
            obj = getattr(langboot, name)
            where = obj.__name__ if isinstance(obj, type(langboot)) else f"{obj.__module__}.{obj.__qualname__}"
            f.write(f"- [`langboot.{name}`]({name}.md): defined in `{where}`\n")
    for name in langboot.__all__:
        obj = getattr(langboot, name)
        page = f"api/{name}.md"
        with mkdocs_gen_files.open(page, "w") as f:
            f.write(f"# `langboot.{name}`\n\n")
            if isinstance(obj, type(langboot)):  # a module (langboot.limits): its whole public surface
                f.write(f"::: {obj.__name__}\n")
            else:
                f.write(f"Defined in `{obj.__module__}`.\n\n::: {obj.__module__}.{obj.__qualname__}\n")
        pages.append((f"langboot.{name}", page))
    return pages


def project_pages() -> list[tuple[str, str]]:
    pages = []
    for title, name in PROJECT:
        text = (ROOT / name).read_text(encoding="utf-8").replace("](docs/", "](")
        with mkdocs_gen_files.open(name, "w") as f:
            f.write(text)
        pages.append((title, name))
    return pages


def summary() -> str:
    existing = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")}
    listed = {page for _, pages in NAV for _, page in pages}
    lines = []
    for section, pages in NAV:
        present = [(t, p) for t, p in pages if p in existing]
        if section is None:
            lines += [f"* [{t}]({p})" for t, p in present]
        elif present:
            lines.append(f"* {section}")
            lines += [f"    * [{t}]({p})" for t, p in present]
    lines.append("* API reference")
    lines.append("    * [Overview](api/index.md)")
    lines += [f"    * [{t}]({p})" for t, p in api_pages()]
    more = sorted(existing - listed - {"SUMMARY.md"})
    if more:
        lines.append("* More")
        lines += [f"    * [{Path(p).stem.replace('-', ' ').capitalize()}]({p})" for p in more]
    lines.append("* Project")
    lines += [f"    * [{t}]({p})" for t, p in project_pages()]
    return "\n".join(lines) + "\n"


with mkdocs_gen_files.open("SUMMARY.md", "w") as nav:
    nav.write(summary())
