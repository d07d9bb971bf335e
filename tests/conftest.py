"""Shared fixtures: the authors' data from ../shared and small hand-made datasets."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers import require_shared


@pytest.fixture(scope="session")
def shared_data() -> Path:
    return require_shared()


@pytest.fixture(scope="session")
def corpus(shared_data):
    from langboot.data import read_corpus

    return read_corpus(shared_data)


@pytest.fixture(scope="session")
def labeled_model(conditions):
    """The network with affordances learned on the labeled descriptions."""
    return conditions.model("labeled", "with_affordances")


@pytest.fixture(scope="session")
def conditions(corpus):
    """The paper's four networks on the authors' data, fitted once per session."""
    from langboot.experiments import paper_conditions

    return paper_conditions(corpus)


@pytest.fixture(scope="session")
def models(conditions):
    """The networks with affordances learned on labeled and on recognized descriptions."""
    return {d: conditions.model(d, "with_affordances") for d in ("labeled", "recognized")}


@pytest.fixture(scope="session")
def demo_results():
    """``run_demo(seed=0)`` on true symbols and with perception, each run once per session."""
    from langboot.experiments.demo import run_demo

    cache: dict[bool, object] = {}

    def get(perception: bool):
        if perception not in cache:
            cache[perception] = run_demo(seed=0, perception=perception)
        return cache[perception]

    return get


@pytest.fixture(scope="session")
def simulation():
    """254 simulated experiments (seed 0), with continuous descriptors."""
    from langboot.world import simulate

    return simulate(254, seed=0, descriptors=True)


@pytest.fixture(scope="session")
def descriptions(simulation):
    """Five descriptions of each simulated experiment (seed 0)."""
    from langboot.language.describer import describe_experiments

    return describe_experiments(simulation.records, 5, seed=0)


@pytest.fixture(scope="session")
def postgres_url():
    """A throwaway PostgreSQL server (Debian's postgresql) for the session: the URL of its
    ``postgres`` database. Skips without PostgreSQL, fails under CI=true (tests/postgres.py)."""
    from tests import postgres

    server = postgres.start()
    try:
        yield server.url
    finally:
        server.stop()


@pytest.fixture
def postgres_database(postgres_url):
    """The URL of a new, empty database on the session's PostgreSQL server."""
    from tests.postgres import fresh_database

    return fresh_database(postgres_url)
