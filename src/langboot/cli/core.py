"""Core commands: reproduce, learn, structure, instruct, rescore."""

from langboot.cli import app  # noqa: F401
