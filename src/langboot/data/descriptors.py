"""Continuous sensory descriptors of experiments: the data the perception stage clusters.

One matrix per perceived node (the paper's section IV-A; the columns are
:data:`COLUMNS`), and a tab-separated file format for them. The simulator
(:mod:`langboot.world.sensors`) makes them; :mod:`langboot.perception` clusters them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from langboot._io import atomic_write
from langboot.errors import DataFormatError

#: The perceived nodes, in schema order (Action is a motor command, not perceived).
PERCEIVED_NODES: tuple[str, ...] = ("Color", "Shape", "Size", "ObjVel", "ObjHandVel", "HandVel", "Contact")

N_HUE_BINS = 16
SHAPE_DESCRIPTORS: tuple[str, ...] = ("convexity", "eccentricity", "compactness", "roundness", "squareness")

COLUMNS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "Color": tuple(f"hue{i:02d}" for i in range(N_HUE_BINS)),
    "Shape": SHAPE_DESCRIPTORS,
    "Size": ("major_axis", "minor_axis"),
    "ObjVel": ("object_slope",),
    "ObjHandVel": ("object_hand_slope",),
    "HandVel": ("hand_slope",),
    "Contact": ("contact_duration",),
})

#: The embodied robot's layout (the physics world's vision, with depth frames): the
#: paper's columns first, then what a depth camera and touch sensors add. ObjVel: the
#: object's net displacement over the table (m) and its greatest height above where it
#: rested (m);
#: Contact: the seconds of contact while the object was off the table (the hand bore
#: its weight). The other nodes are the paper's.
EMBODIED_COLUMNS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    **COLUMNS,
    "ObjVel": ("object_slope", "object_displacement", "object_height_gain"),
    "Contact": ("contact_duration", "load_duration"),
})

#: The known layouts, by name.
LAYOUTS: Mapping[str, Mapping[str, tuple[str, ...]]] = MappingProxyType({"paper": COLUMNS,
                                                                          "embodied": EMBODIED_COLUMNS})


def layout_of(node: str, n_columns: int) -> tuple[str, ...]:
    """The columns of ``node`` in the known layout with ``n_columns`` columns.

    Raises
    ------
    ValueError
        When no layout has that many columns for ``node``.
    """
    for columns in LAYOUTS.values():
        if len(columns[node]) == n_columns:
            return columns[node]
    sizes = sorted({len(c[node]) for c in LAYOUTS.values()})
    raise ValueError(f"descriptors of node {node!r} must have {' or '.join(map(str, sizes))} columns; "
                     f"got {n_columns}")


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Descriptors:
    """Continuous descriptors of experiments, one matrix per perceived node.

    Parameters
    ----------
    features : mapping of node -> ndarray of shape (n_experiments, n_columns)
        For the columns of each node see :data:`COLUMNS` (the paper's layout) or
        :data:`EMBODIED_COLUMNS` (the physics robot's); each node's columns follow from
        its number of columns (:func:`layout_of`).
    """

    features: Mapping[str, np.ndarray]

    def __post_init__(self) -> None:
        feats = {}
        n = None
        for node in PERCEIVED_NODES:
            if node not in self.features:
                raise ValueError(f"descriptors of node {node!r} are missing")
            a = _readonly(self.features[node])
            if a.ndim != 2:
                raise ValueError(
                    f"descriptors of node {node!r} must have shape (n, {len(COLUMNS[node])}); got {a.shape}"
                )
            layout_of(node, a.shape[1])
            if n is not None and a.shape[0] != n:
                raise ValueError(f"descriptors of node {node!r} have {a.shape[0]} rows, others {n}")
            n = a.shape[0]
            feats[node] = a
        object.__setattr__(self, "features", MappingProxyType(feats))

    def __len__(self) -> int:
        return self.features[PERCEIVED_NODES[0]].shape[0]

    def __getitem__(self, node: str) -> np.ndarray:
        return self.features[node]

    def in_layout(self, layout: str) -> Descriptors:
        """These descriptors in another layout of :data:`LAYOUTS` whose columns of each
        node begin this one's (the paper's layout of embodied descriptors: their first
        columns).

        Raises
        ------
        ValueError
            For an unknown layout, or one whose columns are not a prefix of these.
        """
        if layout not in LAYOUTS:
            raise ValueError(f"unknown descriptor layout {layout!r} (known: {', '.join(LAYOUTS)})")
        feats = {}
        for node in PERCEIVED_NODES:
            want, have = LAYOUTS[layout][node], self.columns(node)
            if have[:len(want)] != want:
                raise ValueError(f"the {node} columns {', '.join(have)} do not begin with those of the {layout} "
                                 f"layout ({', '.join(want)})")
            feats[node] = self.features[node][:, :len(want)]
        return Descriptors(feats)

    def columns(self, node: str) -> tuple[str, ...]:
        """The names of ``node``'s columns."""
        return layout_of(node, self.features[node].shape[1])

    @property
    def header(self) -> tuple[str, ...]:
        """Column names of :meth:`matrix`: ``"<node>.<descriptor>"`` for every perceived node."""
        return tuple(f"{node}.{c}" for node in PERCEIVED_NODES for c in self.columns(node))

    def matrix(self) -> np.ndarray:
        """All descriptors side by side (27 columns in the paper's layout), columns :attr:`header`."""
        return np.hstack([self.features[node] for node in PERCEIVED_NODES])


def write_descriptors(descriptors: Descriptors, ids: Sequence[str], path: str | Path) -> None:
    """Write descriptors as a tab-separated table: ``Exp`` then one column per descriptor."""
    if len(ids) != len(descriptors):
        raise ValueError(f"got {len(ids)} ids for {len(descriptors)} experiments")
    m = descriptors.matrix()
    with atomic_write(path) as fh:
        fh.write("\t".join(("Exp",) + descriptors.header) + "\n")
        for eid, row in zip(ids, m, strict=True):
            fh.write("\t".join([eid] + [f"{x:.6g}" for x in row]) + "\n")


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_descriptors(path: str | Path) -> tuple[tuple[str, ...], Descriptors]:
    """Read a table written by :func:`write_descriptors`; returns (ids, descriptors)."""
    from langboot import limits
    from langboot._io import read_input_text

    path = Path(path)
    lines = read_input_text(path, what="descriptors file").splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise DataFormatError("file is empty", path=path)
    header = tuple(lines[0].split("\t"))
    layouts = [("Exp",) + tuple(f"{n}.{c}" for n in PERCEIVED_NODES for c in cols[n]) for cols in LAYOUTS.values()]
    matching = [h for h in layouts if h == header]
    if not matching:
        expected = layouts[0]
        raise DataFormatError(f"header must be {' '.join(expected[:3])} ... (the paper's or the embodied layout); "
                              f"got {' '.join(header[:3])} ...", path=path, line=1)
    expected = matching[0]
    columns = LAYOUTS[list(LAYOUTS)[layouts.index(expected)]]
    limits.check("max_table_size", (len(lines) - 1) * len(expected), "cells of the table (rows x columns)", path=path)
    ids, rows = [], []
    for n, line in enumerate(lines[1:], start=2):
        f = line.split("\t")
        if len(f) != len(expected):
            raise DataFormatError(f"{len(f)} columns, expected {len(expected)}", path=path, line=n)
        try:  # a row at a time; the cell at fault is looked for only when there is one
            row = list(map(float, f[1:]))
        except ValueError:
            j, x = next((j, x) for j, x in enumerate(f[1:], start=2) if not _is_float(x))
            shown = repr(x) if len(x) <= 40 else repr(x[:40]) + f"... ({len(x)} characters)"
            raise DataFormatError(f"not a number: {shown}", path=path, line=n, column=j) from None
        if not all(map(math.isfinite, row)):
            j, x = next((j, x) for j, (x, v) in enumerate(zip(f[1:], row, strict=True), start=2)
                        if not math.isfinite(v))
            raise DataFormatError(f"not a finite number: {x!r}", path=path, line=n, column=j)
        rows.append(row)
        ids.append(f[0])
    m = np.asarray(rows, dtype=float).reshape(len(rows), len(expected) - 1)
    feats, j = {}, 0
    for node in PERCEIVED_NODES:
        d = len(columns[node])
        feats[node] = m[:, j:j + d]
        j += d
    return tuple(ids), Descriptors(feats)
