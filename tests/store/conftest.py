"""The store fixture: every store test runs on SQLite and on a real PostgreSQL server."""

from __future__ import annotations

import pytest

RECORD = {"Action": "grasp", "Color": "blue", "Shape": "box", "Size": "small", "ObjVel": "slow",
          "ObjHandVel": "slow", "HandVel": "fast", "Contact": "long"}


@pytest.fixture(params=["sqlite", "postgres"])
def store_url(request, tmp_path):
    """The URL of an empty database: a SQLite file, or a new database on the test PostgreSQL server."""
    if request.param == "sqlite":
        return str(tmp_path / "teach.sqlite")
    return request.getfixturevalue("postgres_database")


@pytest.fixture
def store(store_url):
    from langboot.store import TeachStore

    s = TeachStore.open(store_url)
    yield s
    s.close()
