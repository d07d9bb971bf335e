"""Shared fixtures: the authors' data from ../shared and small hand-made datasets."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from langboot.data import Dataset, Schema, Variable

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "AffordancesAndSpeech" / "bayesian_net"
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


def require_shared() -> Path:
    """The authors' data folder; skip (or fail in CI) when ../shared is absent."""
    if not SHARED_DATA.is_dir():
        if IN_CI:
            pytest.fail(f"CI needs the authors' data at {SHARED_DATA}")
        pytest.skip(f"the authors' data is not at {SHARED_DATA}")
    return SHARED_DATA


@pytest.fixture(scope="session")
def shared_data() -> Path:
    return require_shared()


@pytest.fixture(scope="session")
def corpus(shared_data):
    from langboot.data import read_corpus

    return read_corpus(shared_data)


@pytest.fixture(scope="session")
def labeled_model(corpus):
    from langboot.bn import WordAffordanceModel

    return WordAffordanceModel().fit(corpus.labeled)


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
