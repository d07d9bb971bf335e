"""Variables and schemas: the only place where value names are encoded to indices."""

from __future__ import annotations

import functools
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Literal

from langboot.errors import UnknownValueError

Kind = Literal["affordance", "word"]

#: Value name of an absent word in the authors' layout.
ABSENT = "-"

#: The affordance nodes of the paper, in K2 order (docs/method.md#k2-order).
AFFORDANCE_NODES: tuple[str, ...] = (
    "Action",
    "Color",
    "Shape",
    "Size",
    "ObjVel",
    "ObjHandVel",
    "HandVel",
    "Contact",
)
#: The nodes chosen by the robot or the experimenter (no parents, docs/method.md#candidates).
NON_STOCHASTIC_NODES: tuple[str, ...] = ("Action", "Color", "Shape", "Size")
#: Object features F_o (docs/method.md#eq2).
OBJECT_FEATURES: tuple[str, ...] = ("Color", "Shape", "Size")
#: Nodes over which instructions are scored (docs/method.md#evaluation).
QUERY_NODES: tuple[str, ...] = ("Action", "Color", "Shape", "Size")


@dataclass(frozen=True)
class Variable:
    """A discrete node of the network.

    Parameters
    ----------
    name : str
        Node name (for word nodes: the word).
    kind : {"affordance", "word"}
        Affordance nodes describe actions, objects and effects; word nodes are binary
        presence indicators of one vocabulary word.
    values : tuple of str
        Value names, in order; index ``i`` encodes ``values[i]``.
    """

    name: str
    kind: Kind
    values: tuple[str, ...]

    def __post_init__(self) -> None:
        if not self.name:
            raise ValueError("the parameter name of Variable must be a non-empty string; got ''")
        if self.kind not in ("affordance", "word"):
            raise ValueError(f"the parameter kind of Variable must be 'affordance' or 'word'; got {self.kind!r}")
        if len(self.values) < 2:
            raise ValueError(
                f"the parameter values of Variable {self.name!r} must hold at least 2 values; got {self.values!r}"
            )
        if len(set(self.values)) != len(self.values):
            raise ValueError(f"variable {self.name!r} has repeated values: {self.values!r}")
        object.__setattr__(self, "values", tuple(self.values))

    @classmethod
    def word(cls, word: str) -> Variable:
        """A binary word node: value 0 = absent (``-``), 1 = present (the word)."""
        return cls(word, "word", (ABSENT, word))

    @property
    def cardinality(self) -> int:
        """Number of values."""
        return len(self.values)

    def encode(self, value: str) -> int:
        """Index of ``value``; raises :class:`UnknownValueError` with a suggestion."""
        try:
            return self.values.index(value)
        except ValueError:
            raise UnknownValueError("value", value, self.values, context=f"of node {self.name!r}") from None


@dataclass(frozen=True)
class Schema:
    """An ordered, immutable collection of variables: affordance nodes, then word nodes."""

    variables: tuple[Variable, ...]
    _index: dict[str, int] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "variables", tuple(self.variables))
        index: dict[str, int] = {}
        for i, v in enumerate(self.variables):
            if v.name in index:
                raise ValueError(f"schema has two variables named {v.name!r}")
            index[v.name] = i
        object.__setattr__(self, "_index", index)

    @classmethod
    def paper(cls, vocabulary: Sequence[str] | None = None) -> Schema:
        """The paper's schema (docs/method.md#variables), optionally with another vocabulary."""
        from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES, PAPER_VOCABULARY

        words = PAPER_VOCABULARY if vocabulary is None else tuple(vocabulary)
        affordances = [Variable(n, "affordance", PAPER_AFFORDANCE_VALUES[n]) for n in AFFORDANCE_NODES]
        return cls(tuple(affordances) + tuple(Variable.word(w) for w in words))

    def __len__(self) -> int:
        return len(self.variables)

    def __iter__(self) -> Iterator[Variable]:
        return iter(self.variables)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> Variable:
        return self.variables[self.index(name)]

    @functools.cached_property  # immutable: computed once (hot in training)
    def names(self) -> tuple[str, ...]:
        """Every variable's name, in order."""
        return tuple(v.name for v in self.variables)

    @functools.cached_property  # immutable: computed once (hot in training)
    def affordance_names(self) -> tuple[str, ...]:
        """The affordance nodes' names, in order (the K2 order)."""
        return tuple(v.name for v in self.variables if v.kind == "affordance")

    @functools.cached_property  # immutable: computed once (hot in training)
    def word_names(self) -> tuple[str, ...]:
        """The word nodes' names (the vocabulary), in order."""
        return tuple(v.name for v in self.variables if v.kind == "word")

    @property
    def vocabulary(self) -> tuple[str, ...]:
        """The words of the word nodes, in schema order."""
        return self.word_names

    @functools.cached_property  # immutable: computed once (hot in training)
    def cardinalities(self) -> tuple[int, ...]:
        """Number of values of each variable, in order."""
        return tuple(v.cardinality for v in self.variables)

    def index(self, name: str) -> int:
        """Column of node ``name``; raises :class:`UnknownValueError` with a suggestion."""
        try:
            return self._index[name]
        except KeyError:
            raise UnknownValueError("node", name, self._index) from None

    def indices(self, names: Iterable[str]) -> tuple[int, ...]:
        """Column indices of ``names``.

        Raises
        ------
        UnknownValueError
            For a name the schema does not have (with a close match).
        """
        return tuple(self.index(n) for n in names)

    def encode(self, name: str, value: str) -> int:
        """Index of ``value`` of variable ``name``.

        Examples
        --------
        >>> Schema.paper().encode("Color", "yellow")
        2
        """
        return self[name].encode(value)

    def subschema(self, names: Iterable[str]) -> Schema:
        """The variables ``names``, in that order."""
        return Schema(tuple(self[n] for n in names))

    def to_dict(self) -> list[dict]:
        """The variables as JSON-ready records (name, kind, values)."""
        return [{"name": v.name, "kind": v.kind, "values": list(v.values)} for v in self.variables]

    @classmethod
    def from_dict(cls, data: list[dict]) -> Schema:
        """The schema of :meth:`to_dict`.

        Raises
        ------
        TypeError, ValueError
            If a record is malformed.
        """
        if not isinstance(data, list):
            raise TypeError(f"a schema must be a list of variables; got a {type(data).__name__}")
        out = []
        for d in data:
            if not isinstance(d, dict) or not isinstance(d.get("values"), list):
                raise TypeError(f"a variable must be an object with name, kind and a list of values; got {str(d)[:60]}")
            if not isinstance(d.get("name"), str) or not all(isinstance(v, str) and v for v in d["values"]):
                raise TypeError(f"variable names and values must be non-empty strings; got {str(d)[:60]}")
            out.append(Variable(d["name"], d["kind"], tuple(d["values"])))
        return cls(tuple(out))
