"""A plain install of the core (no extras): every command works or names the extra to install.

A fresh virtual environment gets langboot (its source tree, on a .pth path) and exactly
the distributions of the core requirements and their own requirements, linked from the
test environment -- not the extras (speech, perception, report, oracles). This is what a
user gets from ``pip install langboot`` (checked by hand once with a real
``pip install .`` into a fresh venv; that takes minutes here, too long for the suite).
Each command then either works (exit 0) or prints one line naming the extra,
``pip install 'langboot[EXTRA]'``, with exit status 2 and no traceback.
"""

from __future__ import annotations

import os
import re
import subprocess
import venv
from importlib import metadata
from pathlib import Path

import pytest

from tests.helpers import ROOT

pytestmark = pytest.mark.slow


def _closure(requirements: list[str]) -> set[str]:
    seen: set[str] = set()
    todo = list(requirements)
    while todo:
        req = todo.pop()
        if ";" in req and "extra ==" in req:
            continue  # an extra of that dependency: not installed by a plain install
        name = re.split(r"[\s<>=!~\[;(]", req.strip(), maxsplit=1)[0]
        key = name.lower().replace("_", "-")
        if key in seen:
            continue
        try:
            dist = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            continue  # an environment marker excluded it
        seen.add(key)
        todo += [r for r in (dist.requires or []) if "extra ==" not in r]
    return seen


def _core_requirements() -> list[str]:
    import tomllib

    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]


@pytest.fixture(scope="module")
def core_python(tmp_path_factory) -> Path:
    env = tmp_path_factory.mktemp("core") / "venv"
    venv.EnvBuilder(with_pip=False).create(env)
    site = next((env / "lib").glob("python3.*/site-packages"))
    for key in sorted(_closure(_core_requirements())):
        dist = metadata.distribution(key)
        tops = {Path(str(f)).parts[0] for f in (dist.files or [])}
        for top in tops:
            src = Path(str(dist.locate_file(top)))
            if src.exists() and not (site / top).exists() and not top.endswith(".pth") and top != "..":
                (site / top).symlink_to(src)
    (site / "langboot-src.pth").write_text(str(ROOT / "src") + "\n")
    python = env / "bin" / "python"
    # the extras really are missing there
    for mod in ("sklearn", "matplotlib", "jinja2", "pocketsphinx", "soundfile", "statsmodels"):
        r = subprocess.run([python, "-c", f"import {mod}"], capture_output=True, text=True)
        assert r.returncode != 0, f"{mod} is importable in the core-only environment"
    return python


def _run(python: Path, *args, cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return subprocess.run([python, "-m", "langboot", "-q", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


def _commands(shared: Path, tmp: Path) -> list[list]:
    wav = tmp / "x.wav"
    wav.write_bytes(b"RIFF")  # unused when the speech extra is missing
    return [
        ["--version"],
        ["reproduce", "--data", shared, "--json"],
        ["learn", "--data", shared, "-o", tmp / "m.json"],
        ["structure", "--model", tmp / "m.json"],
        ["instruct", "--model", tmp / "m.json", "-O", "green2 small box", "rises the box"],
        ["rescore", "--model", tmp / "m.json", "-O", "green2 small box", "-H", "taps the box:0.5"],
        ["tables", "--data", shared],
        ["tables", "--data", shared, "--format", "markdown"],
        ["staged", "--data", shared, "-o", tmp / "s.csv", "--repetitions", "1", "--sizes", "100"],
        ["report", "--data", shared, "-o", tmp / "rep", "--repetitions", "1"],
        ["demo", "--experiments", "40", "-o", tmp / "demo"],
        ["demo", "--experiments", "40", "--perception", "-o", tmp / "demo2"],
        ["demo", "--experiments", "40", "--speech", "-o", tmp / "demo3"],
        ["world", "simulate", "--experiments", "10", "-o", tmp / "w"],
        ["speech", "say", "hello", "-o", wav],
        ["listen", wav],
        ["speech", "build", "--data", shared, "-o", tmp / "asr", "--limit", "2"],
        ["speech", "score", "--data", shared],
        ["speech", "evidence", "--data", shared, "--build", tmp / "asr"],
        ["instruct", "--model", tmp / "m.json", "-O", "green2 small box", "--audio", wav],
        ["act", "rolls the ball", "--model", tmp / "m.json", "-O", "small yellow ball"],
        ["demo", "--experiments", "4", "--world", "physics", "-o", tmp / "demo4"],
        ["world", "physics-stats"],
        ["serve", "--port", "0"],
    ]


def test_every_command_works_or_names_its_extra(core_python, shared_data, tmp_path):
    outcomes = {}
    for args in _commands(shared_data, tmp_path):
        r = _run(core_python, *args, cwd=tmp_path)
        what = " ".join(str(a) for a in args if not str(a).startswith("/"))
        assert "Traceback" not in r.stderr + r.stdout, (what, r.stderr[-2000:])
        if r.returncode == 0:
            outcomes[what] = "works"
            continue
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2, (what, r.returncode, r.stderr)
        assert len(lines) == 1, (what, lines)
        m = re.search(r"pip install 'langboot\[(\w+)\]'", lines[0])
        assert m, (what, lines[0])
        outcomes[what] = m.group(1)
    # what needs what: measured, and what the pyproject extras say
    assert outcomes == {
        "--version": "works", "reproduce --data --json": "works", "learn --data -o": "works",
        "structure --model": "works", "instruct --model -O green2 small box rises the box": "works",
        "rescore --model -O green2 small box -H taps the box:0.5": "works",
        "tables --data": "works", "tables --data --format markdown": "report",
        "staged --data -o --repetitions 1 --sizes 100": "works", "report --data -o --repetitions 1": "report",
        "demo --experiments 40 -o": "works",  # the demo skips its report, with a note
        "demo --experiments 40 --perception -o": "perception", "demo --experiments 40 --speech -o": "speech",
        "world simulate --experiments 10 -o": "works", "speech say hello -o": "speech", "listen": "speech",
        "speech build --data -o --limit 2": "speech", "speech score --data": "works",  # scoring needs no recognizer
        "speech evidence --data --build": "speech", "instruct --model -O green2 small box --audio": "speech",
        "act rolls the ball --model -O small yellow ball": "physics",
        "demo --experiments 4 --world physics -o": "physics", "world physics-stats": "works",
        "serve --port 0": "web",
    }, outcomes
