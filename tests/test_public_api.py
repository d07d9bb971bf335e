"""The public API: what ``langboot.__all__`` exports, loaded lazily (PEP 562).

Only the names in ``__all__`` are API (CONTRIBUTING.md); the run-time table
(``langboot._EXPORTS``), ``__all__`` and the type stub ``__init__.pyi`` must agree, every
name must resolve to the object it names, and ``import langboot`` must load nothing
heavy: not even numpy, and none of the optional extras when the names are used.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import langboot

PACKAGE = Path(langboot.__file__).parent
HEAVY = ("numpy", "scipy", "pandas", "sklearn", "matplotlib", "mujoco", "statsmodels", "fastapi", "pocketsphinx",
         "typer", "rich", "jinja2", "dask", "gymnasium")


def stub() -> tuple[list[str], dict[str, tuple[str, str]]]:
    """``__all__`` of ``__init__.pyi`` and its imports: exported name -> (module, attribute)."""
    tree = ast.parse((PACKAGE / "__init__.pyi").read_text(encoding="utf-8"))
    names: list[str] = []
    imports: dict[str, tuple[str, str]] = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                imports[alias.asname or alias.name] = (node.module or "", alias.name)
        elif isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in node.targets):
            names = list(ast.literal_eval(node.value))
    return names, imports


def test_all_the_table_and_the_stub_agree():
    names, imports = stub()
    assert langboot.__all__ == sorted(langboot.__all__)
    assert set(langboot.__all__) == set(langboot._EXPORTS) == set(names) == set(imports)
    for name, (module, attribute) in langboot._EXPORTS.items():
        if attribute is None:  # a module: the stub imports it from its package
            parent, _, leaf = module.rpartition(".")
            assert imports[name] == (parent, leaf), name
        else:
            stub_module, stub_attribute = imports[name]
            assert stub_attribute == attribute, name
            assert getattr(__import__(stub_module, fromlist=["_"]), attribute) is getattr(
                __import__(module, fromlist=["_"]), attribute), name


@pytest.mark.parametrize("name", langboot.__all__)
def test_every_exported_name_resolves_to_what_it_names(name):
    module, attribute = langboot._EXPORTS[name]
    target = __import__(module, fromlist=["_"])
    if attribute is not None:
        target = getattr(target, attribute)
    assert getattr(langboot, name) is target
    assert name in dir(langboot)
    assert getattr(target, "__doc__", None), f"langboot.{name} has no docstring"


def test_the_paper_pipeline_imports_from_the_top():
    from langboot import WordAffordanceModel, follow_instruction, read_corpus

    assert WordAffordanceModel.__name__ == "WordAffordanceModel"
    assert callable(read_corpus) and callable(follow_instruction)


def test_an_unknown_name_is_an_attribute_error_naming_it():
    with pytest.raises(AttributeError, match="no attribute 'WordModel'"):
        langboot.WordModel  # noqa: B018
    with pytest.raises(ImportError):
        from langboot import WordModel  # noqa: F401


def test_submodules_still_import():
    from langboot import errors

    assert errors.LangbootError.__module__ == "langboot.errors"


def loaded_after(code: str) -> set[str]:
    """Top-level packages of HEAVY that a fresh interpreter has loaded after running ``code``."""
    probe = f"{code}\nimport sys\nprint(' '.join(sorted({{m.split('.')[0] for m in sys.modules}})))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True,
                         env={"PYTHONPATH": str(PACKAGE.parent), "PATH": "/usr/bin:/bin"})
    return set(out.stdout.split()) & set(HEAVY)


def test_import_langboot_loads_nothing_heavy():
    assert loaded_after("import langboot") == set()


def test_using_every_name_loads_no_optional_extra():
    """numpy and scipy are the core; the extras (scikit-learn, matplotlib, MuJoCo, ...) load only where needed."""
    loaded = loaded_after("import langboot\nfor n in langboot.__all__: getattr(langboot, n)")
    assert loaded <= {"numpy", "scipy", "pandas"}, loaded
    assert "numpy" in loaded  # the probe sees real imports: the names did load their modules
