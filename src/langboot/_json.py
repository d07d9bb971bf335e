"""Results as JSON: one conversion for every result dataclass (no hand-written ``to_dict``).

:func:`to_jsonable` turns dataclasses, enums, numpy scalars and arrays, pandas frames (a
list of row records), mappings (tuple keys joined with ``"/"``), sequences and paths into
plain JSON data. Non-finite floats become ``null`` so that the output is strict JSON.

A dataclass becomes an object of its fields, in order, then of its JSON properties. Its
declaration says everything else, so that no result needs a ``to_dict`` of its own:

- Field metadata (``dataclasses.field(metadata=...)``):

  ``{"json": False}``
      leaves the field out (fitted models, arrays, videos, what only the code needs);
  ``{"json": "p"}``
      writes the field under another key (the attribute ``probability`` as ``"p"``);
  ``{"json_value": f}``
      converts the value with ``f`` first (e.g. :func:`name` for an object written as
      its name, ``dict`` for ``(key, value)`` pairs written as an object);
  ``{"json_omit_none": True}``
      leaves the key out when the value is None;
  ``{"json_inline": True}``
      writes the keys of the value (a dataclass or mapping) in place of the field.

- ``__json_properties__``, a class attribute: a tuple of attribute names (properties, or
  methods that take no argument: they are called), or of ``(key, attribute)`` pairs,
  written after the fields. This is how
  derived values a reader needs (``verdict``, ``impossible``, ``achieved``) reach the
  JSON without being stored twice.

Examples
--------
>>> from dataclasses import dataclass, field
>>> @dataclass(frozen=True)
... class Choice:
...     __json_properties__ = ("likely",)
...     action: str
...     probability: float = field(metadata={"json": "p"})
...     cache: dict = field(default_factory=dict, metadata={"json": False})
...     @property
...     def likely(self) -> bool:
...         return self.probability > 0.5
>>> to_jsonable(Choice("tap", 0.75))
{'action': 'tap', 'p': 0.75, 'likely': True}
"""

from __future__ import annotations

import dataclasses
import datetime
import enum
import math
from collections.abc import Iterable, Mapping
from pathlib import PurePath
from typing import Any

__all__ = ["json_items", "name", "names", "to_jsonable"]


def to_jsonable(obj: Any) -> Any:
    """Plain JSON data (dict, list, str, int, float, bool, None) of a result object."""
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, enum.Enum):
        return to_jsonable(obj.value)
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        return float(obj) if math.isfinite(obj) else None
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {k: to_jsonable(v) for k, v in json_items(obj)}
    if isinstance(obj, PurePath):
        return str(obj)
    if isinstance(obj, datetime.date):  # datetimes too: ISO 8601, with their time zone
        return obj.isoformat()
    if isinstance(obj, Mapping):
        return {_key(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | set | frozenset):
        items = sorted(obj) if isinstance(obj, set | frozenset) else obj
        return [to_jsonable(x) for x in items]
    module = type(obj).__module__
    if module.startswith("numpy"):
        return to_jsonable(obj.tolist())
    if module.startswith("pandas"):
        if hasattr(obj, "to_dict") and hasattr(obj, "columns"):
            return to_jsonable(obj.to_dict(orient="records"))
        if hasattr(obj, "tolist"):
            return to_jsonable(obj.tolist())
        import pandas as pd

        if obj is pd.NA or obj is pd.NaT:  # a missing cell
            return None
    raise TypeError(f"cannot convert {type(obj).__name__} to JSON")


def json_items(obj: Any) -> list[tuple[str, Any]]:
    """The (key, value) pairs :func:`to_jsonable` writes for the dataclass instance ``obj``,
    values not yet converted (see the module docstring for the metadata it follows).

    Raises
    ------
    TypeError
        When an entry of ``__json_properties__`` is neither a name nor a (key, name) pair.
    """
    out: list[tuple[str, Any]] = []
    for f in dataclasses.fields(obj):
        key = f.metadata.get("json", True)
        if key is False:
            continue
        value = getattr(obj, f.name)
        if value is None and f.metadata.get("json_omit_none", False):
            continue
        convert = f.metadata.get("json_value")
        if convert is not None:
            value = convert(value)
        if f.metadata.get("json_inline", False):
            out.extend(json_items(value) if dataclasses.is_dataclass(value) else value.items())
            continue
        out.append((f.name if key is True else str(key), value))
    for entry in getattr(type(obj), "__json_properties__", ()):
        if isinstance(entry, str):
            key, attribute = entry, entry
        elif isinstance(entry, tuple) and len(entry) == 2 and all(isinstance(x, str) for x in entry):
            key, attribute = entry
        else:
            raise TypeError(f"{type(obj).__name__}.__json_properties__: {entry!r} is neither an attribute name "
                            "nor a (key, attribute) pair")
        value = getattr(obj, attribute)
        out.append((key, value() if callable(value) else value))
    return out


def name(obj: Any) -> str | None:
    """An object written as its name, ``str(obj)`` (None stays None): a ``json_value``."""
    return None if obj is None else str(obj)


def names(objs: Iterable[Any]) -> list[str]:
    """Objects written as their names: a ``json_value``."""
    return [str(o) for o in objs]


def _key(k: Any) -> str:
    if isinstance(k, tuple):
        return "/".join(str(_key(x)) for x in k)
    if isinstance(k, enum.Enum):
        return str(k.value)
    return str(k)
