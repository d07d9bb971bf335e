"""Helpers shared by the test modules (import them from here, never from another test module)."""

from __future__ import annotations

import json
import os
import socket
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from langboot.data import Dataset, Schema, Variable

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "AffordancesAndSpeech" / "bayesian_net"
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


def free_port() -> int:
    """A TCP port free on the loopback interface now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
GOLDEN = Path(__file__).parent / "golden"


def require_shared() -> Path:
    """The authors' data folder; skip (or fail in CI) when ../shared is absent."""
    if not SHARED_DATA.is_dir():
        if IN_CI:
            pytest.fail(f"CI needs the authors' data at {SHARED_DATA}")
        pytest.skip(f"the authors' data is not at {SHARED_DATA}")
    return SHARED_DATA


def golden(name: str = "before_refactor") -> dict[str, Any]:
    """Numbers recorded from an earlier version of the code (tests/golden/NAME.json)."""
    return json.loads((GOLDEN / f"{name}.json").read_text(encoding="utf-8"))


def run_cli(*args: Any):
    """Run ``langboot ARGS`` through typer's runner (stdout and stderr kept apart)."""
    from typer.testing import CliRunner

    from langboot.cli import app

    return CliRunner().invoke(app, [str(a) for a in args])


def cli_document(*args: Any) -> dict[str, Any]:
    """Run ``langboot ARGS --json``; check it printed exactly one JSON document of the
    common shape (``command``, ``langboot_version``, ``result``, and ``paper`` where the
    command compares with the paper) and return it."""
    r = run_cli(*args, "--json")
    assert r.exit_code == 0, r.output
    doc, end = json.JSONDecoder().raw_decode(r.stdout)
    assert r.stdout[end:].strip() == "", f"more than one JSON document: {r.stdout[end:][:200]!r}"
    assert set(doc) - {"paper"} == {"command", "langboot_version", "result"}, sorted(doc)
    return doc


def cli_json(*args: Any) -> Any:
    """The ``result`` of :func:`cli_document`."""
    return cli_document(*args)["result"]


def tiny_schema() -> Schema:
    """Two affordance nodes and three words, for hand-checked answers."""
    return Schema(
        (
            Variable("Action", "affordance", ("grasp", "tap")),
            Variable("ObjVel", "affordance", ("slow", "fast")),
            Variable.word("grasps"),
            Variable.word("rolls"),
            Variable.word("the"),
        )
    )


def tiny_dataset(seed: int = 0, n: int = 400) -> Dataset:
    """Tap makes the object fast 80% of the time; words follow their concepts."""
    rng = np.random.default_rng(seed)
    action = rng.integers(0, 2, n)
    fast = np.where(action == 1, rng.random(n) < 0.8, rng.random(n) < 0.1).astype(int)
    grasps = ((action == 0) & (rng.random(n) < 0.9)).astype(int)
    rolls = ((fast == 1) & (rng.random(n) < 0.7)).astype(int)
    the = np.ones(n, dtype=int)
    return Dataset(tiny_schema(), np.stack([action, fast, grasps, rolls, the], axis=1))
