"""The langboot error hierarchy: every error names what was wrong and where."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path


class LangbootError(Exception):
    """Base class of every error langboot raises on purpose."""


class DataFormatError(LangbootError, ValueError):
    """A data file does not follow the expected layout.

    Parameters
    ----------
    message : str
        What is wrong.
    path : path-like, optional
        The file.
    line : int, optional
        1-based line number.
    column : int or str, optional
        1-based column number or column name.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | Path | None = None,
        line: int | None = None,
        column: int | str | None = None,
    ) -> None:
        self.path = None if path is None else Path(path)
        self.line = line
        self.column = column
        where = []
        if path is not None:
            where.append(str(path))
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column {column}")
        prefix = ", ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class UnknownValueError(LangbootError, ValueError):
    """A node name or node value that the schema does not know."""

    def __init__(self, kind: str, value: str, known: Iterable[str], *, context: str = "") -> None:
        known = list(known)
        self.kind = kind
        self.value = value
        self.known = known
        close = difflib.get_close_matches(value, known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        ctx = f" {context}" if context else ""
        shown = ", ".join(map(repr, known[:12])) + (", ..." if len(known) > 12 else "")
        super().__init__(f"unknown {kind} {value!r}{ctx} (known: {shown}){hint}")


class NotFittedError(LangbootError, ValueError, AttributeError):
    """An estimator was used before ``fit``."""


class ModelFormatError(LangbootError, ValueError):
    """A model file is not a valid langboot model."""


class ExternalToolError(LangbootError, RuntimeError):
    """An external program (espeak-ng, pocketsphinx, graphviz, chromium) is missing or failed."""


class ImpossibleRequestError(LangbootError, ValueError):
    """The evidence has probability zero under the model."""


class OutputPathError(LangbootError, ValueError):
    """An output path that langboot refuses to write: it would lose or overwrite someone's files."""


class LimitExceededError(LangbootError, ValueError):
    """An input asks for more time or memory than a documented limit allows.

    Attributes
    ----------
    limit : str
        Name of the limit (a field of :class:`langboot.limits.Limits`).
    value, maximum
        What the input asked for, and the limit.
    """

    def __init__(
        self,
        message: str,
        *,
        limit: str,
        value: object,
        maximum: object,
        path: str | Path | None = None,
        below: bool = False,
    ) -> None:
        from langboot.limits import env_name

        self.what = message
        self.below = below
        self.limit = limit
        self.value = value
        self.maximum = maximum
        self.path = None if path is None else Path(path)
        where = f"{path}: " if path is not None else ""
        super().__init__(
            f"{where}{message}: {value} {'is below' if below else 'exceeds'} the limit {limit} = {maximum} "
            f"({'lower' if below else 'raise'} it with the environment variable {env_name(limit)}=N, "
            f"or langboot.limits.override({limit}=N))"
        )

    def at(self, path: str | Path) -> LimitExceededError:
        """The same error, naming the file it came from."""
        return LimitExceededError(
            self.what, limit=self.limit, value=self.value, maximum=self.maximum, path=path, below=self.below
        )
