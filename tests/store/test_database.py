"""Opening databases: URLs, SQLite's settings, masked passwords, migrations that match the models."""

from __future__ import annotations

import pytest

from langboot.store import DatabaseError, TeachStore, database_url, default_database, mask_url


def test_paths_and_urls(tmp_path, monkeypatch):
    monkeypatch.delenv("LANGBOOT_DATABASE", raising=False)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert default_database() == tmp_path / "xdg" / "langboot" / "teach.sqlite"
    assert database_url(None).database == str(tmp_path / "xdg" / "langboot" / "teach.sqlite")
    assert database_url("rel.sqlite").database.endswith("/rel.sqlite")
    assert database_url("postgresql://u:pw@h/db").drivername == "postgresql+psycopg"
    monkeypatch.setenv("LANGBOOT_DATABASE", str(tmp_path / "env.sqlite"))
    with TeachStore.open() as s:
        assert s.url == f"sqlite:///{tmp_path / 'env.sqlite'}"
    assert (tmp_path / "env.sqlite").is_file()


def test_sqlite_is_opened_for_durability(tmp_path):
    with TeachStore.open(tmp_path / "t.sqlite") as s, s._engine.connect() as conn:
        got = {p: conn.exec_driver_sql(f"PRAGMA {p}").scalar()
               for p in ("journal_mode", "synchronous", "foreign_keys", "busy_timeout")}
    assert got == {"journal_mode": "wal", "synchronous": 2, "foreign_keys": 1, "busy_timeout": 30000}


def test_passwords_never_show(tmp_path):
    assert mask_url("postgresql://lab:s3cr3t@db.example/teach") == "postgresql://lab:***@db.example/teach"
    # a server that is not there: the error names the database, never the password
    url = "postgresql://lab:s3cr3t-pw@127.0.0.1:1/teach?connect_timeout=2"
    with pytest.raises(DatabaseError) as err:
        TeachStore.open(url)
    assert "s3cr3t-pw" not in str(err.value) and "***" in str(err.value)
    with pytest.raises(Exception) as err:
        TeachStore.open("postgresql://lab:s3cr3t-pw@[bad")
    assert "s3cr3t-pw" not in str(err.value)


def test_a_missing_driver_names_the_extra():
    from langboot.errors import MissingExtraError

    with pytest.raises(MissingExtraError, match=r"pip install 'langboot\[postgres\]'"):
        TeachStore.open("postgresql+nosuchdriver://u@h/db")


def test_the_migrations_match_the_models(store):
    """Alembic's autogenerate finds no difference between the migrated database and the models."""
    from alembic.autogenerate import compare_metadata
    from alembic.migration import MigrationContext

    from langboot.store.models import Base

    with store._engine.connect() as conn:
        ctx = MigrationContext.configure(conn, opts={"compare_type": True})
        diff = compare_metadata(ctx, Base.metadata)
        assert ctx.get_current_revision() == "0001"
    assert diff == []


def test_opening_twice_at_once_upgrades_once(store_url):
    import threading

    errors: list[BaseException] = []

    def open_it() -> None:
        try:
            TeachStore.open(store_url).close()
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=open_it) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
