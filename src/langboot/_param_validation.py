"""Declarative hyperparameter constraints, in the manner of scikit-learn's ``_parameter_constraints``.

An estimator states once, in a class attribute ``_parameter_constraints``, what each of
its hyperparameters may be: a list of :class:`Constraint` objects, any one of which
the value must satisfy. :func:`validate_params` checks a mapping of values against such
a table and returns them in canonical form (the first constraint that accepts a value
converts it: ``"bdeu:1"`` becomes a :class:`~langboot.bn.priors.Prior`, ``7`` becomes
``7.0`` for a real interval). Every violation raises :class:`InvalidParameterError`
with one message format::

    the parameter max_fan_in of WordAffordanceModel must be an int in the range [0, inf); got -1 instead

Readers of files that store hyperparameters (``langboot.bn.persistence``) decode the
file's values and validate them against the same table, so that a constructor argument,
a model file's ``settings`` and a BIF property are held to the same rules; they add the
file and field to the message.

scikit-learn is not imported: the core has no scikit-learn (see :mod:`langboot._estimator`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from numbers import Integral, Real
from typing import Any

import numpy as np

from langboot.errors import InvalidParameterError


class Constraint:
    """One thing a hyperparameter may be. Subclasses set :attr:`description`."""

    #: How the error message names it ("an int in the range [0, inf)").
    description: str = ""

    def check(self, value: Any) -> str | None:
        """``None`` if ``value`` satisfies the constraint, else why not ("" when it is plainly another type)."""
        raise NotImplementedError

    def convert(self, value: Any) -> Any:
        """The canonical form of a value that satisfies the constraint."""
        return value

    def __str__(self) -> str:
        return self.description


@dataclass(frozen=True)
class Options(Constraint):
    """A string out of a fixed set."""

    options: tuple[str, ...]

    @property
    def description(self) -> str:  # type: ignore[override]
        return "one of " + ", ".join(map(repr, self.options))

    def check(self, value: Any) -> str | None:
        return None if isinstance(value, str) and value in self.options else ""


@dataclass(frozen=True)
class Boolean(Constraint):
    """``True`` or ``False`` (a NumPy bool too); converted to :class:`bool`."""

    description = "a bool"

    def check(self, value: Any) -> str | None:
        return None if isinstance(value, bool | np.bool_) else ""

    def convert(self, value: Any) -> bool:
        return bool(value)


@dataclass(frozen=True)
class Interval(Constraint):
    """A number in an interval: ``kind`` ``"int"`` (an integral number) or ``"real"`` (any finite real).

    ``left``/``right`` of ``None`` are -inf/inf; ``closed`` is ``"left"``, ``"right"``,
    ``"both"`` or ``"neither"``. A bool is not a number here (as in scikit-learn); NaN never
    lies in an interval. Converted to :class:`int` or :class:`float`.
    """

    kind: str
    left: float | None
    right: float | None
    closed: str = "both"

    def __post_init__(self) -> None:
        if self.kind not in ("int", "real") or self.closed not in ("left", "right", "both", "neither"):
            raise ValueError(f"invalid Interval({self.kind!r}, closed={self.closed!r})")

    @property
    def description(self) -> str:  # type: ignore[override]
        lo = "-inf" if self.left is None else f"{self.left:g}"
        hi = "inf" if self.right is None else f"{self.right:g}"
        lb = "[" if self.closed in ("left", "both") and self.left is not None else "("
        rb = "]" if self.closed in ("right", "both") and self.right is not None else ")"
        what = "an int" if self.kind == "int" else "a real number"
        return f"{what} in the range {lb}{lo}, {hi}{rb}"

    def check(self, value: Any) -> str | None:
        number = Integral if self.kind == "int" else Real
        if isinstance(value, bool | np.bool_) or not isinstance(value, number):
            return ""
        if isinstance(value, float | np.floating) and math.isnan(value):  # an int of any size is not NaN
            return ""
        if self.left is not None and (
            value < self.left or (value == self.left and self.closed in ("right", "neither"))
        ):
            return ""
        if self.right is not None and (
            value > self.right or (value == self.right and self.closed in ("left", "neither"))
        ):
            return ""
        if self.kind == "real" and math.isinf(value) and (self.left is None or self.right is None):
            return ""  # unbounded ends are open: inf is never in the range
        return None

    def convert(self, value: Any) -> int | float:
        return int(value) if self.kind == "int" else float(value)


@dataclass(frozen=True)
class InstanceOf(Constraint):
    """An instance of a type."""

    cls: type
    description: str = ""

    def check(self, value: Any) -> str | None:
        return None if isinstance(value, self.cls) else ""


@dataclass(frozen=True)
class Parsed(Constraint):
    """A string that ``parser`` accepts; converted by it. Its error message is the reason shown."""

    parser: Callable[[str], Any]
    description: str = ""

    def check(self, value: Any) -> str | None:
        if not isinstance(value, str):
            return ""
        try:
            self.parser(value)
        except (TypeError, ValueError) as exc:
            return str(exc)
        return None

    def convert(self, value: Any) -> Any:
        return self.parser(value)


@dataclass(frozen=True)
class SequenceOf(Constraint):
    """A sequence (not a string) whose items are all instances of ``item``; converted to a tuple."""

    item: type
    description: str = ""

    def check(self, value: Any) -> str | None:
        if isinstance(value, str | bytes) or not isinstance(value, Sequence):
            return ""
        return None if all(isinstance(v, self.item) for v in value) else ""

    def convert(self, value: Any) -> tuple:
        return tuple(value)


#: A table of constraints: parameter -> the constraints one of which its value must satisfy.
Constraints = Mapping[str, Sequence[Constraint]]


def validate_parameter(owner: str, name: str, constraints: Sequence[Constraint], value: Any) -> Any:
    """``value`` of parameter ``name`` of ``owner`` in canonical form, or :class:`InvalidParameterError`."""
    reasons = []
    for c in constraints:
        why = c.check(value)
        if why is None:
            return c.convert(value)
        if why:
            reasons.append(why)
    raise InvalidParameterError(owner, name, [str(c) for c in constraints], value, "; ".join(reasons))


def validate_params(owner: str, constraints: Constraints, params: Mapping[str, Any]) -> dict[str, Any]:
    """Every parameter of ``constraints`` checked and converted, in the table's order.

    Raises
    ------
    InvalidParameterError
        For the first parameter (in the table's order) that satisfies none of its constraints.
    KeyError
        If ``params`` lacks a parameter of the table.
    """
    return {name: validate_parameter(owner, name, cs, params[name]) for name, cs in constraints.items()}
