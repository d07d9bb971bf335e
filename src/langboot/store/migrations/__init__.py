"""The teaching store's Alembic migrations (run by :meth:`langboot.store.TeachStore.open`)."""
