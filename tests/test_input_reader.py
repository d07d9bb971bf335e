"""Every file langboot reads goes through the hardened reader of :mod:`langboot._io`.

The reader refuses anything but a regular file (a FIFO would hang, ``/dev/zero`` would
exhaust memory), files over ``max_file_bytes``, and JSON nested deeper than
``max_json_depth`` (never a ``RecursionError``). A walk over the source finds every call
that reads a file some other way; each exception is listed below with the reason.
"""

from __future__ import annotations

import ast
import contextlib
import json
import os
import signal
from pathlib import Path

import pytest

import langboot
from langboot._io import parse_json, read_input_json, read_input_jsonl
from langboot.errors import DataFormatError, LimitExceededError

SRC = Path(langboot.__file__).parent

#: Calls that read a file without the hardened reader, and why each is fine.
ALLOWED = {
    ("langboot/_process.py", "child_pids", "read_text"):
        "the kernel's list of a process's children under /proc, not a user's file",
    ("langboot/data/paper.py", "_packaged", "read_text"):
        "the paper.toml packaged with langboot, through importlib.resources (it may live in a zip)",
    ("langboot/service/routes/instructions.py", "objects_field", "json.loads"):
        "a form field of a request, not a file (the service's own limits apply to it)",
    ("langboot/cli/serve.py", "_teach", "open"): "TeachStore.open connects to the teaching database, reads no file",
    ("langboot/cli/teach.py", "_open", "open"): "TeachStore.open connects to the teaching database, reads no file",
}


def _reads(tree: ast.AST):
    """(enclosing function, kind, line) of every call that reads a file directly."""
    found = []

    def visit(node: ast.AST, fn: str) -> None:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            fn = node.name
        if isinstance(node, ast.Call):
            f, kind = node.func, None
            if isinstance(f, ast.Attribute) and f.attr in ("read_text", "read_bytes"):
                kind = f.attr
            elif isinstance(f, ast.Name) and f.id == "open":
                kind = "open"
            elif isinstance(f, ast.Attribute) and f.attr == "open" and not (
                    isinstance(f.value, ast.Name) and f.value.id == "os"):
                kind = "open"  # Path.open, io.open, gzip.open, ...
            elif (isinstance(f, ast.Attribute) and f.attr in ("load", "loads")
                  and isinstance(f.value, ast.Name) and f.value.id == "json"):
                kind = f"json.{f.attr}"
            if kind is not None:
                found.append((fn, kind, node.lineno))
        for child in ast.iter_child_nodes(node):
            visit(child, fn)

    visit(tree, "<module>")
    return found


def test_every_file_is_read_through_the_hardened_reader():
    seen, unexpected = set(), []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC.parent).as_posix()
        if rel == "langboot/_io.py":  # the reader itself
            continue
        for fn, kind, line in _reads(ast.parse(path.read_text(encoding="utf-8"))):
            key = (rel, fn, kind)
            if key in ALLOWED:
                seen.add(key)
            else:
                unexpected.append(f"{rel}:{line} {fn}: {kind}")
    assert not unexpected, "read through langboot._io.read_input_* instead (or allow it here, saying why):\n" + \
        "\n".join(unexpected)
    assert seen == set(ALLOWED), f"allowed but no longer there: {sorted(set(ALLOWED) - seen)}"


def test_the_walk_finds_each_kind_of_read():
    code = "import json\ndef f(p):\n    p.read_text(); p.read_bytes(); open(p); p.open(); json.load(p); json.loads(p)\n"
    assert [k for _, k, _ in _reads(ast.parse(code))] == ["read_text", "read_bytes", "open", "open", "json.load",
                                                         "json.loads"]


# -- the readers that went around it -------------------------------------
@contextlib.contextmanager
def no_hang(seconds: int = 5):
    """Fail (instead of hanging the suite) when the block blocks, e.g. opening a FIFO."""
    def fail(*_):
        raise AssertionError(f"blocked for {seconds} s (a FIFO was opened)")

    old = signal.signal(signal.SIGALRM, fail)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _study(tmp_path):
    from langboot.experiments.report import read_study

    (tmp_path / "iterate").mkdir(exist_ok=True)
    return tmp_path / "iterate" / "study.json", lambda: read_study(tmp_path)


def _utterances(tmp_path):
    from langboot.speech.corpus import read_utterances

    (tmp_path / "speech").mkdir(exist_ok=True)
    return tmp_path / "speech" / "utterances.jsonl", lambda: read_utterances(tmp_path)


def _settings(tmp_path):
    from langboot.speech.corpus import read_build_settings

    (tmp_path / "speech").mkdir(exist_ok=True)
    return tmp_path / "speech" / "settings.json", lambda: read_build_settings(tmp_path)


READERS = {"study.json": _study, "utterances.jsonl": _utterances, "settings.json": _settings}


@pytest.mark.parametrize("reader", sorted(READERS))
@pytest.mark.parametrize("hostile", ["fifo", "dev-zero", "deep"])
def test_hostile_files_are_refused_naming_them(tmp_path, reader, hostile):
    path, read = READERS[reader](tmp_path)
    if hostile == "fifo":
        os.mkfifo(path)
    elif hostile == "dev-zero":
        path.symlink_to("/dev/zero")
    else:
        path.write_text("[" * 100_000 + "]" * 100_000)
    with no_hang(), pytest.raises((DataFormatError, LimitExceededError)) as info:
        read()
    assert str(path) in str(info.value)
    if hostile == "deep":
        assert isinstance(info.value, LimitExceededError) and "max_json_depth" in str(info.value)


def test_malformed_build_settings_name_the_file(tmp_path):
    path, read = _settings(tmp_path)
    path.write_text(json.dumps({"settings": {"voices": ["en"], "wpm": "fast"}}))
    with pytest.raises(DataFormatError, match="settings.json.*not the settings of a speech build"):
        read()


def test_the_json_caches_treat_hostile_entries_as_missing(tmp_path):
    from langboot.speech.corpus import Cache

    cache = Cache(tmp_path)
    key = "ab" + "0" * 30
    cache._path(key).parent.mkdir(parents=True)
    os.mkfifo(cache._path(key))
    with no_hang():
        assert cache.get(key) is None
    os.unlink(cache._path(key))
    cache._path(key).write_text("[" * 100_000)
    assert cache.get(key) is None
    cache.put(key, {"x": 1})
    assert cache.get(key) == {"x": 1}


@pytest.mark.slow
def test_the_physics_cache_entry_is_simulated_again_when_hostile(tmp_path):
    pytest.importorskip("mujoco")
    from langboot.experiments.physics import PhysicsSettings, simulate_physics

    settings = PhysicsSettings(n_experiments=1, seed=0, camera=False)
    entry = tmp_path / f"physics-{settings.key()}.json"
    os.mkfifo(entry)
    with no_hang(60), pytest.raises(Exception, match="FIFO|physics-"):
        # the FIFO is not read (no hang); writing the fresh entry over it is refused
        simulate_physics(settings, cache_dir=tmp_path, n_jobs=1)
    assert entry.is_fifo()


def test_parse_json_limits_depth_and_names_the_line(tmp_path):
    assert parse_json('{"a": [1, 2]}', "x.json") == {"a": [1, 2]}
    with pytest.raises(LimitExceededError, match="max_json_depth"):
        parse_json("[" * 65 + "]" * 65, "x.json")
    p = tmp_path / "u.jsonl"
    p.write_text('{"a": 1}\n\n{"a": \n')
    with pytest.raises(DataFormatError, match="u.jsonl.*line 3"):
        read_input_jsonl(p)
    p.write_text('{"a": 1}\n')
    assert read_input_jsonl(p) == [(1, {"a": 1})]
    assert read_input_json(p) == {"a": 1}
