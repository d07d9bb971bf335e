"""CLI commands of the speech part (registered on import)."""

from langboot.cli import app  # noqa: F401
