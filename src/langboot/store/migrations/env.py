"""Alembic's environment for the teaching store, run only programmatically.

:meth:`langboot.store.TeachStore.open` builds the Alembic ``Config`` in code and passes
its open connection (inside a transaction that holds the database's write lock) in
``config.attributes["connection"]``; there is no ``alembic.ini`` and no logging
configuration here (a library configures no logging).
"""

from __future__ import annotations


def run() -> None:
    """Run the migrations on the connection the store passed in."""
    from alembic import context

    from langboot.store.models import Base

    connection = context.config.attributes["connection"]
    context.configure(
        connection=connection,
        target_metadata=Base.metadata,
        render_as_batch=connection.dialect.name == "sqlite",  # SQLite alters a table by copying it
        compare_type=True,
    )
    with context.begin_transaction():
        context.run_migrations()


# Alembic runs this file under a module name of its own; imported as a module (the API
# reference, doctests), it does nothing.
if __name__ != "langboot.store.migrations.env":
    run()
