"""The documentation in docs/: anchors that the code points to exist, and nothing points outside.

The source code cites the method as ``docs/method.md#anchor``; a renamed or deleted
section must fail here rather than leave a dangling reference.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
ANCHOR = re.compile(r'<a id="([a-z0-9-]+)"></a>')
REFERENCE = re.compile(r"docs/([a-z-]+\.md)#([a-z0-9-]+)")


def anchors(name: str) -> list[str]:
    return ANCHOR.findall((DOCS / name).read_text(encoding="utf-8"))


def test_anchors_are_unique():
    for page in DOCS.glob("*.md"):
        found = anchors(page.name)
        assert len(found) == len(set(found)), page.name


def test_every_reference_in_the_code_resolves():
    refs = []
    for path in (p for p in (ROOT / "src" / "langboot").rglob("*") if p.suffix in (".py", ".j2")):
        for m in REFERENCE.finditer(path.read_text(encoding="utf-8")):
            refs.append((path.relative_to(ROOT), m.group(1), m.group(2)))
    for path, page, anchor in refs:
        assert (DOCS / page).is_file(), f"{path}: no docs/{page}"
        assert anchor in anchors(page), f"{path}: docs/{page} has no anchor #{anchor}"


def test_internal_links_resolve():
    for page in DOCS.glob("*.md"):
        text = page.read_text(encoding="utf-8")
        for target, anchor in re.findall(r"\]\(([a-z-]*\.md)?#([a-z0-9-]+)\)", text):
            assert anchor in anchors(target or page.name), f"{page.name}: link to {target}#{anchor}"
        for target in re.findall(r"\]\(([a-z-]+\.md)\)", text):
            assert (DOCS / target).is_file(), f"{page.name}: link to {target}"



def test_no_reference_to_the_outside_method_document():
    """The method lives in docs/method.md; "METHOD §N" pointed to a file outside the repository."""
    files = [p for p in (ROOT / "src" / "langboot").rglob("*") if p.suffix in (".py", ".j2", ".toml")]
    stale = [str(p.relative_to(ROOT)) for p in files if re.search(r"METHOD (§|section)", p.read_text(encoding="utf-8"))]
    assert stale == []


def test_no_docstring_example_is_skipped():
    """`make test` runs the examples with --doctest-modules; none may opt out."""
    skipping = [str(p.relative_to(ROOT)) for p in (ROOT / "src" / "langboot").rglob("*.py")
                if re.search(r"doctest:.*\+SKIP", p.read_text(encoding="utf-8"))]
    assert skipping == []


def test_every_public_function_and_class_has_a_docstring():
    """Public = not under a name starting with "_" (module, class or function)."""
    import ast

    missing = []
    for path in sorted((ROOT / "src" / "langboot").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        rel = path.relative_to(ROOT / "src")
        if not ast.get_docstring(tree):
            missing.append(f"{rel}: module")
        private_module = any(part.startswith("_") and part != "__init__.py" for part in rel.parts)

        def visit(node, prefix: str, private: bool, where=rel) -> None:
            for n in ast.iter_child_nodes(node):
                if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                    hidden = private or n.name.startswith("_")
                    if not hidden and not ast.get_docstring(n):
                        missing.append(f"{where}:{n.lineno} {prefix}{n.name}")
                    if isinstance(n, ast.ClassDef):
                        visit(n, f"{prefix}{n.name}.", hidden, where)

        visit(tree, "", private_module)
    assert missing == []
