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


class InvalidParameterError(LangbootError, ValueError, TypeError):
    """A hyperparameter of an estimator is not one of the values it may take.

    As scikit-learn's ``InvalidParameterError``, both a :class:`ValueError` and a
    :class:`TypeError`. The message has one format, whatever the parameter::

        the parameter NAME of OWNER must be WHAT; got VALUE instead

    Parameters
    ----------
    owner : str
        The estimator (class name).
    parameter : str
    allowed : sequence of str
        The descriptions of the constraints, any one of which would do.
    value : object
        The offending value (shown by its ``repr``, shortened).
    reason : str, optional
        Why a near miss failed (e.g. the parser's message for ``"dirichlet:-1"``).
    """

    def __init__(self, owner: str, parameter: str, allowed: Iterable[str], value: object, reason: str = "") -> None:
        self.owner = owner
        self.parameter = parameter
        self.allowed = tuple(allowed)
        self.value = value
        self.reason = reason
        shown = repr(value)
        if len(shown) > 60:
            shown = shown[:57] + "..."
        what = " or ".join(self.allowed)
        super().__init__(f"the parameter {parameter} of {owner} must be {what}; got {shown} instead"
                         + (f" ({reason})" if reason else ""))

    def __reduce__(self):  # noqa: ANN204 - pickled whole, e.g. from a worker process
        return type(self), (self.owner, self.parameter, self.allowed, self.value, self.reason)


class ModelFormatError(LangbootError, ValueError):
    """A model file is not a valid langboot model."""


class ExternalToolError(LangbootError, RuntimeError):
    """An external program (espeak-ng, pocketsphinx, graphviz, chromium) is missing or failed."""


class InvalidRequestError(LangbootError, ValueError):
    """A request that cannot be acted on as given: no objects on the table, an empty instruction."""


class MissingExtraError(LangbootError, ImportError):
    """An optional part of langboot is not installed; the message names the pip extra.

    Parameters
    ----------
    extra : str
        The extra of ``pip install 'langboot[EXTRA]'`` that provides the missing module.
    module : str
        The module that could not be imported.
    """

    def __init__(self, extra: str, module: str, *, needed_by: str = "this", hint: str = "") -> None:
        self.extra = extra
        self.module = module
        super().__init__(f"{needed_by} needs {module!r}, which is not installed: pip install 'langboot[{extra}]'"
                         + (f" ({hint})" if hint else ""))


#: Top-level module -> the langboot extra that installs it (pyproject's optional dependencies).
EXTRA_OF_MODULE: dict[str, str] = {
    "pocketsphinx": "speech", "soundfile": "speech", "jiwer": "speech",
    "sklearn": "perception", "threadpoolctl": "perception",
    "matplotlib": "report", "graphviz": "report", "statsmodels": "report", "jinja2": "report",
    "markupsafe": "report", "tabulate": "report",
    "pgmpy": "oracles", "pyagrum": "oracles",
    "fastapi": "web", "uvicorn": "web", "multipart": "web", "httpx": "web",
    "sqlalchemy": "teach", "alembic": "teach", "psycopg": "postgres",
    "mujoco": "physics", "gymnasium": "physics", "imageio": "physics", "PIL": "physics", "skimage": "physics",
}


def missing_extra(exc: ImportError) -> MissingExtraError | None:
    """The :class:`MissingExtraError` an import error of an optional dependency means, or None."""
    name = (getattr(exc, "name", None) or "").split(".")[0]
    if not name:  # pandas' optional dependencies: "Missing optional dependency 'tabulate'. ..."
        import re

        m = re.search(r"optional dependency '([\w.]+)'|`Import ([\w.]+)` failed", str(exc))
        name = (m.group(1) or m.group(2)).split(".")[0].lower() if m else ""
    extra = EXTRA_OF_MODULE.get(name)
    return None if extra is None else MissingExtraError(extra, name)


def require_extra(extra: str, *modules: str, needed_by: str = "this") -> None:
    """Raise :class:`MissingExtraError` unless every module of ``extra`` is importable."""
    import importlib.util

    for m in modules:
        if importlib.util.find_spec(m) is None:
            raise MissingExtraError(extra, m, needed_by=needed_by)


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
        # LANGBOOT_<NAME>: langboot.limits.env_name, spelled here so that errors imports nothing
        env_name = f"LANGBOOT_{limit.upper()}"
        self.what = message
        self.below = below
        self.limit = limit
        self.value = value
        self.maximum = maximum
        self.path = None if path is None else Path(path)
        where = f"{path}: " if path is not None else ""
        super().__init__(
            f"{where}{message}: {value} {'is below' if below else 'exceeds'} the limit {limit} = {maximum} "
            f"({'lower' if below else 'raise'} it with the environment variable {env_name}=N, "
            f"or langboot.limits.override({limit}=N))"
        )

    def at(self, path: str | Path) -> LimitExceededError:
        """The same error, naming the file it came from."""
        return LimitExceededError(
            self.what, limit=self.limit, value=self.value, maximum=self.maximum, path=path, below=self.below
        )
