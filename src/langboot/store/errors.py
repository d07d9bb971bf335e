"""The errors of the teaching store; each subclasses one of :mod:`langboot.errors`' base classes."""

from __future__ import annotations

import difflib
from collections.abc import Iterable

from langboot.errors import InvalidRequestError, LangbootError


class StoreError(LangbootError):
    """Base class of the teaching store's errors."""


class UnknownLearnerError(StoreError, KeyError):
    """No learner of that name (the message suggests a close one)."""

    def __init__(self, name: str, known: Iterable[str] = ()) -> None:
        self.name = name
        known = list(known)
        close = difflib.get_close_matches(name, known, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        shown = ", ".join(map(repr, known[:12])) + (", ..." if len(known) > 12 else "")
        self.message = f"no learner named {name!r} (learners: {shown or 'none'}){hint}"
        super().__init__(self.message)

    def __str__(self) -> str:  # KeyError would quote the message
        return self.message

    def __reduce__(self):  # noqa: ANN204 - pickled whole, e.g. from a worker process
        return type(self), (self.name,)


class DuplicateLearnerError(StoreError, ValueError):
    """A learner of that name exists already."""

    def __init__(self, name: str) -> None:
        self.name = name
        super().__init__(f"a learner named {name!r} exists already: choose another name, or delete it first")

    def __reduce__(self):  # noqa: ANN204
        return type(self), (self.name,)


class UnknownExperienceError(StoreError, KeyError):
    """No experience (or description) of that id in the learner."""

    def __init__(self, learner: str, what: str, ident: int, count: int) -> None:
        self.learner, self.what, self.ident, self.count = learner, what, ident, count
        have = f"its {what}s are 1..{count}" if count else f"it has no {what}s yet"
        self.message = f"learner {learner!r} has no {what} {ident} ({have})"
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.message

    def __reduce__(self):  # noqa: ANN204
        return type(self), (self.learner, self.what, self.ident, self.count)


class StaleVersionError(StoreError, ValueError):
    """A write based on an older version of the learner (someone else wrote in between).

    Attributes
    ----------
    current : int
        The learner's version now: re-read, then retry with ``expected_version=current``.
    """

    def __init__(self, learner: str, expected: int, current: int) -> None:
        self.learner, self.expected, self.current = learner, expected, current
        super().__init__(f"learner {learner!r} is at version {current}, not {expected}: someone else taught it in "
                         "between; reload it and try again")

    def __reduce__(self):  # noqa: ANN204
        return type(self), (self.learner, self.expected, self.current)


class StoreSizeError(StoreError, ValueError):
    """A field larger than the store accepts (checked before any work).

    Attributes
    ----------
    field : str
        The parameter, e.g. ``"text"`` or ``"clip"``.
    size, maximum : int
    """

    def __init__(self, field: str, size: int, maximum: int, unit: str) -> None:
        self.field, self.size, self.maximum, self.unit = field, size, maximum, unit
        super().__init__(f"{field} is {size:,} {unit}, more than the {maximum:,} {unit} the teaching store accepts")

    def __reduce__(self):  # noqa: ANN204
        return type(self), (self.field, self.size, self.maximum, self.unit)


class InvalidFieldError(StoreError, InvalidRequestError):
    """A field that is malformed: the message names it and says what it must be."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")

    def __reduce__(self):  # noqa: ANN204
        return type(self), (self.field, str(self).partition(": ")[2])


class NothingToUndoError(StoreError, InvalidRequestError):
    """``undo_last`` on a learner with no active description."""
