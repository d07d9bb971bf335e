"""CLI commands of the report part (registered on import)."""

from langboot.cli import app  # noqa: F401
