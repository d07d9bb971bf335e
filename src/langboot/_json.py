"""Results as JSON: one conversion for every result dataclass (no hand-written ``to_dict``).

:func:`to_jsonable` turns dataclasses (fields in order; a field whose metadata says
``{"json": False}`` is left out: fitted models, per-instruction arrays), enums, numpy
scalars and arrays, pandas frames (a list of row records), mappings (tuple keys joined
with ``"/"``), sequences and paths into plain JSON data. Non-finite floats become
``null`` so that the output is strict JSON.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from pathlib import PurePath
from typing import Any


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
        return {
            f.name: to_jsonable(getattr(obj, f.name))
            for f in dataclasses.fields(obj)
            if f.metadata.get("json", True)
        }
    if isinstance(obj, PurePath):
        return str(obj)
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
        return to_jsonable(obj.tolist())
    raise TypeError(f"cannot convert {type(obj).__name__} to JSON")


def _key(k: Any) -> str:
    if isinstance(k, tuple):
        return "/".join(str(_key(x)) for x in k)
    if isinstance(k, enum.Enum):
        return str(k.value)
    return str(k)
