"""Shared CLI helpers: error reporting and output."""

from __future__ import annotations

import functools
import json
import sys
from collections.abc import Callable
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape

from langboot.errors import LangbootError

console = Console()
err_console = Console(stderr=True, soft_wrap=True)


def fail(exc: BaseException) -> typer.Exit:
    """Print ``exc`` as one error line (markup escaped) and return the exit to raise (code 2)."""
    err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False)
    return typer.Exit(2)


def handle_errors(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Turn langboot's errors (and ValueError, OSError) into a one-line message and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (LangbootError, ValueError, OSError) as exc:
            raise fail(exc) from None

    return wrapper


def print_json(obj: Any) -> None:
    """Exactly one JSON object on stdout (full-precision floats)."""
    sys.stdout.write(json.dumps(obj) + "\n")
