"""Objects on the table: their features F_o = (Color, Shape, Size)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from langboot.data.schema import OBJECT_FEATURES, Schema
from langboot.errors import UnknownValueError


@dataclass(frozen=True)
class TableObject:
    """An object's features, as value names of the feature nodes.

    ``features`` is a tuple of ``(node, value)`` pairs in the order of
    :data:`~langboot.data.schema.OBJECT_FEATURES` (Color, Shape, Size).
    """

    features: tuple[tuple[str, str], ...]

    @classmethod
    def parse(cls, text: str, schema: Schema, nodes: Sequence[str] = OBJECT_FEATURES) -> TableObject:
        """Parse ``"green2 small box"``: one value per feature node, in any order.

        Each token must be a value of exactly one feature node; every feature node must
        get exactly one value.
        """
        tokens = text.replace(",", " ").split()
        if not tokens:
            raise ValueError("an object needs its features, e.g. 'green2 small box'; got ''")
        owner: dict[str, str] = {}
        for n in nodes:
            for v in schema[n].values:
                owner.setdefault(v, n)
        got: dict[str, str] = {}
        for t in tokens:
            node, _, value = t.partition("=")
            if value:  # explicit "Color=green2"
                if node not in nodes:
                    raise ValueError(
                        f"object {text!r}: {node!r} is not an object feature; an object is described by "
                        f"{', '.join(nodes)} (the action is what the robot chooses)"
                    )
                schema[node].encode(value)
                n = node
                t = value
            elif t in owner:
                n = owner[t]
            elif any(t in schema[a].values for a in schema.affordance_names if a not in nodes):
                other = next(a for a in schema.affordance_names if a not in nodes and t in schema[a].values)
                raise ValueError(
                    f"object {text!r}: {t!r} is a value of {other}, not an object feature "
                    f"({', '.join(nodes)})"
                )
            else:
                raise UnknownValueError("object feature", t, list(owner), context=f"in object {text!r}")
            if n in got:
                raise ValueError(f"object {text!r} gives {n} twice ({got[n]!r} and {t!r})")
            got[n] = t
        missing = [n for n in nodes if n not in got]
        if missing:
            raise ValueError(f"object {text!r} does not say its {', '.join(missing)}")
        return cls(tuple((n, got[n]) for n in nodes))

    @classmethod
    def from_mapping(cls, values: Mapping[str, str], nodes: Sequence[str] = OBJECT_FEATURES) -> TableObject:
        """An object from node -> value (e.g. one row of a dataset's records)."""
        return cls(tuple((n, values[n]) for n in nodes))

    def value(self, node: str) -> str:
        """The object's value of feature ``node``."""
        return dict(self.features)[node]

    def __str__(self) -> str:
        """``"color size shape"``, the paper's way of naming an object."""
        d = dict(self.features)
        order = [n for n in ("Color", "Size", "Shape") if n in d] + [
            n for n in d if n not in ("Color", "Size", "Shape")
        ]
        return " ".join(d[n] for n in order)
