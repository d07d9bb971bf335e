"""CLI commands of the world part (registered on import)."""

from langboot.cli import app  # noqa: F401
