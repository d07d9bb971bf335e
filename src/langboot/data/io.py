"""Readers and writers of the authors' layout (``bayesian_net/``).

The layout (docs/method.md#data-layout)::

    config/networkDefinition.txt   one line per node: name, then its value names
    config/affdata.txt             Exp id + the affordance values of each experiment
    data/*_aff_bag.txt             examples: header of node names, then value names
    data/instructions_judgement.txt  instructions and judges' votes per value

Every reader checks the column count, the values and the header, and raises
:class:`~langboot.errors.DataFormatError` naming the file, line and column.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from operator import getitem
from pathlib import Path

import numpy as np

from langboot import limits
from langboot._io import atomic_write, read_input_text
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.data.schema import ABSENT, QUERY_NODES, Kind, Schema, Variable
from langboot.data.vocabulary import word_name_problem
from langboot.errors import DataFormatError

NETWORK_DEFINITION = Path("config/networkDefinition.txt")
EXPERIMENTS = Path("config/affdata.txt")
INSTRUCTIONS = Path("data/instructions_judgement.txt")
DATA_DIR = Path("data")
BAG_SUFFIX = "_aff_bag.txt"


def _read_lines(path: Path) -> list[str]:
    """Lines of a text file (UTF-8, BOM or not); a regular file within the size limit."""
    text = read_input_text(path)
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise DataFormatError("file is empty", path=path)
    return lines


def _short(text: str, n: int = 40) -> str:
    """``repr`` of ``text``, cut to about ``n`` characters (a message must stay readable)."""
    return repr(text) if len(text) <= n else repr(text[:n]) + f"... ({len(text)} characters)"


def _fields(line: str) -> list[str]:
    # The authors' files are tab separated; fall back to any whitespace for hand-written ones.
    return line.split("\t") if "\t" in line else line.split()


def read_schema(path: str | Path) -> Schema:
    """Read ``networkDefinition.txt``.

    A node whose values are exactly ``-`` and its own name is a word node; any other
    node is an affordance node.
    """
    path = Path(path)
    variables = []
    seen: dict[str, int] = {}
    for n, line in enumerate(_read_lines(path), start=1):
        if not line.strip():
            raise DataFormatError("blank line inside the node list", path=path, line=n)
        f = [x.strip() for x in _fields(line)]
        name, values = f[0], tuple(f[1:])
        if not name:
            raise DataFormatError("empty node name", path=path, line=n, column=1)
        for j, value in enumerate(values, start=2):
            if not value:
                raise DataFormatError(f"node {_short(name)} has an empty value name", path=path, line=n, column=j)
        if len(values) < 2:
            raise DataFormatError(
                f"node {name!r} needs at least 2 values; got {len(values)}", path=path, line=n, column=2
            )
        if name in seen:
            raise DataFormatError(
                f"node {name!r} is defined twice (first on line {seen[name]})", path=path, line=n, column=1
            )
        seen[name] = n
        if len(set(values)) != len(values):
            dup = next(v for v in values if values.count(v) > 1)
            raise DataFormatError(f"node {_short(name)} repeats the value {_short(dup)}", path=path, line=n)
        kind: Kind = "word" if values == (ABSENT, name) else "affordance"
        if kind == "word" and (problem := word_name_problem(name)) is not None:
            raise DataFormatError(problem, path=path, line=n, column=1)
        variables.append(Variable(name, kind, values))
    limits.check_schema(
        {v.name: v.cardinality for v in variables}, [v.name for v in variables if v.kind == "affordance"], path=path
    )
    import difflib

    aff = [v.name for v in variables if v.kind == "affordance"]
    for node in QUERY_NODES:
        close = difflib.get_close_matches(node, [a for a in aff if a not in QUERY_NODES], n=1, cutoff=0.75)
        if node not in seen and close:
            raise DataFormatError(
                f"affordance node {close[0]!r}: did you mean {node!r}? langboot asks for the nodes "
                f"{', '.join(QUERY_NODES)} by name (instructions, objects on the table)",
                path=path, line=seen[close[0]], column=1,
            )
    words_seen = False
    for v in variables:
        if v.kind == "word":
            words_seen = True
        elif words_seen:
            raise DataFormatError(
                f"affordance node {v.name!r} follows word nodes: list affordance nodes first",
                path=path,
            )
    return Schema(tuple(variables))


def write_schema(schema: Schema, path: str | Path) -> None:
    """Write ``config/networkDefinition.txt``: one node per line, its name then its values (atomically)."""
    with atomic_write(path) as fh:
        for v in schema:
            fh.write("\t".join((v.name,) + v.values) + "\n")


def _read_table(path: Path, schema: Schema, names: Sequence[str], lead: int) -> tuple[list[str], np.ndarray]:
    """Read a header + rows table whose last columns are ``names`` (value names).

    ``lead`` leading columns (e.g. an experiment id) are returned as strings.
    """
    lines = _read_lines(path)
    header = [x.strip() for x in _fields(lines[0])]
    expected = len(names) + lead
    if len(header) != expected:
        raise DataFormatError(f"header has {len(header)} columns, the schema needs {expected}", path=path, line=1)
    for j, (got, want) in enumerate(zip(header[lead:], names, strict=True), start=lead + 1):
        if got != want:
            raise DataFormatError(
                f"header names {_short(got)} where the schema has {want!r}", path=path, line=1, column=j
            )
    limits.check("max_table_size", (len(lines) - 1) * len(names), "cells of the table (rows x columns)", path=path)
    variables = [schema[n] for n in names]
    lookup = [{value: i for i, value in enumerate(v.values)} for v in variables]
    rows: list[list[int]] = []
    leads = []
    for i, line in enumerate(lines[1:]):
        f = list(map(str.strip, _fields(line)))
        if len(f) != expected:
            what = "truncated row" if len(f) < expected else "too many columns"
            raise DataFormatError(
                f"{what}: {len(f)} columns, expected {expected}",
                path=path,
                line=i + 2,
                column=min(len(f), expected) + 1 if len(f) < expected else expected + 1,
            )
        leads.append("\t".join(f[:lead]))
        try:  # one list per row (the lengths agree), one array at the end: 3x faster than a cell at a time
            rows.append(list(map(getitem, lookup, f[lead:])))
        except KeyError:
            j, value = next((j, value) for j, (value, table) in enumerate(zip(f[lead:], lookup, strict=True))
                            if value not in table)
            v = variables[j]
            raise DataFormatError(
                f"unknown value {_short(value)} of node {v.name!r} (known: {', '.join(v.values[:12])}"
                f"{', ...' if len(v.values) > 12 else ''})",
                path=path,
                line=i + 2,
                column=lead + j + 1,
            ) from None
    data = np.array(rows, dtype=np.int64).reshape(len(rows), len(names))
    return leads, data


def read_bag_dataset(path: str | Path, schema: Schema) -> Dataset:
    """Read a ``*_aff_bag.txt`` file: affordance values then, per word, the word or ``-``."""
    path = Path(path)
    _, data = _read_table(path, schema, schema.names, lead=0)
    return Dataset(schema, data)


def write_bag_dataset(dataset: Dataset, path: str | Path) -> None:
    """Write ``dataset`` in the authors' bag layout (atomically)."""
    with atomic_write(path) as fh:
        fh.write("\t".join(dataset.schema.names) + "\n")
        for rec in dataset.records():
            fh.write("\t".join(rec) + "\n")


@dataclass(frozen=True, eq=False)
class Experiments:
    """Manipulation experiments: ids and affordance values (``affdata.txt``)."""

    ids: tuple[str, ...]
    dataset: Dataset


def read_experiments(path: str | Path, schema: Schema) -> Experiments:
    """Read ``affdata.txt`` (``Exp`` column, then the affordance nodes in schema order)."""
    path = Path(path)
    aff = schema.subschema(schema.affordance_names)
    ids, data = _read_table(path, aff, aff.names, lead=1)
    return Experiments(tuple(ids), Dataset(aff, data))


def write_experiments(experiments: Experiments, path: str | Path) -> None:
    """Write ``config/affdata.txt``: a header, then each experiment's id and affordance values (atomically)."""
    ds = experiments.dataset
    with atomic_write(path) as fh:
        fh.write("\t".join(("Exp",) + ds.schema.names) + "\n")
        for eid, rec in zip(experiments.ids, ds.records(), strict=True):
            fh.write("\t".join([eid] + rec) + "\n")


def read_instructions(
    path: str | Path, schema: Schema, n_judges: int = 5, *, nodes: Sequence[str] | None = None
) -> Instructions:
    """Read ``instructions_judgement.txt``: instruction, then vote counts per judged value.

    Judged value columns are named by value (``grasp``, ``green1``, ...) or, for a value
    two nodes share, ``Node.value``; each must be a value of an affordance node. The
    judged ``nodes`` (default: the query nodes Action, Color, Shape, Size that the schema
    has) and every other node with a column must have exactly one column per value: a
    missing, repeated or unknown column would silently change every score, so each is
    an error naming the column.
    """
    path = Path(path)
    lines = _read_lines(path)
    header = [x.strip() for x in lines[0].split("\t")]
    if len(header) < 2:
        raise DataFormatError("header needs the instruction column and value columns", path=path, line=1)
    if nodes is None:
        nodes = [n for n in QUERY_NODES if n in schema]
        if not nodes:
            raise DataFormatError(
                f"the schema has none of the judged nodes {', '.join(QUERY_NODES)} "
                f"(its affordance nodes: {', '.join(schema.affordance_names)})",
                path=path,
            )
        nodes += [n for n in schema.affordance_names if n not in nodes]
        required = [n for n in QUERY_NODES if n in schema]
    else:
        required = list(nodes)
    for node in nodes:
        if node not in schema:
            raise DataFormatError(
                f"the schema has no node {node!r}, whose values the judges voted on "
                f"(its nodes: {', '.join(schema.affordance_names)})",
                path=path,
            )
    owner: dict[str, str] = {}
    for node in nodes:
        for value in schema[node].values:
            owner.setdefault(value, node)
    words = set(schema.word_names)
    columns: list[tuple[str, str]] = []
    seen: dict[tuple[str, str], int] = {}
    for j, name in enumerate(header[1:], start=2):
        node, _, val = name.partition(".")
        if val and node in schema:  # "Node.value" spelling for values shared by two nodes
            if node not in nodes:
                what = "a word node" if node in words else "not a judged node"
                raise DataFormatError(
                    f"column {_short(name)}: {node!r} is {what} (judged nodes: {', '.join(nodes)})",
                    path=path, line=1, column=j,
                )
            if val not in schema[node].values:
                raise DataFormatError(
                    f"column {_short(name)}: {_short(val)} is not a value of {node!r} "
                    f"(its values: {', '.join(schema[node].values)})",
                    path=path, line=1, column=j,
                )
            col = (node, val)
        elif name in owner:
            col = (owner[name], name)
        else:
            if name in words:
                why = "is a word node, not a value of a judged node"
            elif any(name in schema[a].values for a in schema.affordance_names):
                why = "is a value of a node the judges do not vote on"
            else:
                why = "is not a value of any judged node"
            raise DataFormatError(
                f"column {_short(name)} {why} ({', '.join(nodes)})", path=path, line=1, column=j
            )
        if col in seen:
            raise DataFormatError(
                f"column {_short(name)} repeats {col[0]}={col[1]} (first in column {seen[col]})",
                path=path, line=1, column=j,
            )
        seen[col] = j
    used = {n for n, _ in seen}
    missing = [f"{n}={v}" for n in nodes if n in required or n in used for v in schema[n].values if (n, v) not in seen]
    if missing:
        raise DataFormatError(
            f"no column for {', '.join(missing[:6])}{', ...' if len(missing) > 6 else ''}: every value of "
            f"{', '.join(n for n in nodes if n in required or n in used)} needs the judges' votes",
            path=path, line=1,
        )
    columns = list(seen)
    if len(lines) < 2:
        raise DataFormatError("no instructions: the file holds only its header", path=path)
    texts, votes = [], []
    first_line: dict[str, int] = {}
    for i, line in enumerate(lines[1:], start=2):
        f = [x.strip() for x in line.split("\t")]
        if len(f) != len(header):
            raise DataFormatError(
                f"{len(f)} columns, expected {len(header)}",
                path=path,
                line=i,
                column=min(len(f), len(header)) + 1,
            )
        if not f[0]:
            raise DataFormatError("empty instruction", path=path, line=i, column=1)
        row = []
        for j, x in enumerate(f[1:], start=2):
            if not (x.isascii() and x.isdigit() and len(x) <= 6):
                raise DataFormatError(
                    f"vote count {_short(x)} is not a whole number 0..{n_judges}", path=path, line=i, column=j
                )
            k = int(x)
            if not 0 <= k <= n_judges:
                raise DataFormatError(f"vote count {k} is outside 0..{n_judges}", path=path, line=i, column=j)
            row.append(k)
        # A judged node none of whose values has a majority has an empty compatible set:
        # every answer would be scored wrong, without a word.
        for node in dict.fromkeys(n for n, _ in columns):
            js = [j for j, (n, _) in enumerate(columns) if n == node]
            if not any(row[j] > n_judges / 2 for j in js):
                shown = ", ".join(f"{columns[j][1]} {row[j]}" for j in js[:8]) + (", ..." if len(js) > 8 else "")
                raise DataFormatError(
                    f"no value of {node} has a majority of the {n_judges} judges (votes: {shown}), so no answer "
                    f"could be right; give the value(s) the judges found compatible more than {n_judges // 2} votes",
                    path=path, line=i, column=js[0] + 2,
                )
        key = " ".join(f[0].lower().split())  # instructions read the same once tokenised
        if key in first_line:
            raise DataFormatError(
                f"instruction {_short(f[0])!r} repeats line {first_line[key]}: it would count twice in every "
                "score; keep one row per instruction", path=path, line=i, column=1,
            )
        first_line[key] = i
        texts.append(f[0])
        votes.append(row)
    return Instructions(tuple(texts), tuple(columns), np.asarray(votes, dtype=np.int64), n_judges)


def write_instructions(instructions: Instructions, path: str | Path) -> None:
    """Write ``data/instructions_judgement.txt``: each instruction and its judges' votes per value (atomically)."""
    with atomic_write(path) as fh:
        fh.write("\t".join(["Instruction"] + [v for _, v in instructions.columns]) + "\n")
        for text, row in zip(instructions.texts, instructions.votes.tolist(), strict=True):
            fh.write("\t".join([text] + [str(x) for x in row]) + "\n")


class BagFiles(Mapping[str, Dataset]):
    """Bag files of a ``data/`` folder by name, each read only when first used.

    Reading lazily means a file nobody asked for (a stray copy, a FIFO, a link to
    ``/dev/zero``) costs nothing; a file that is used is read by
    :func:`read_bag_dataset`, which refuses anything but a regular file.
    """

    def __init__(self, paths: Mapping[str, Path], schema: Schema) -> None:
        self._paths = dict(paths)
        self._schema = schema
        self._loaded: dict[str, Dataset] = {}

    @classmethod
    def of(cls, datasets: Mapping[str, Dataset]) -> BagFiles:
        """A collection of datasets already in memory (named as if read from ``<name>_aff_bag.txt``)."""
        out = cls({}, Schema(()))
        out._loaded = dict(datasets)
        out._paths = {n: Path(f"{n}{BAG_SUFFIX}") for n in datasets}
        return out

    def path(self, name: str) -> Path:
        """The bag file of description set ``name``."""
        return self._paths[name]

    def __getitem__(self, name: str) -> Dataset:
        if name not in self._loaded:
            self._loaded[name] = read_bag_dataset(self._paths[name], self._schema)
        return self._loaded[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._paths)

    def __len__(self) -> int:
        return len(self._paths)

    def __contains__(self, name: object) -> bool:
        return name in self._paths


@dataclass(frozen=True, eq=False)
class Corpus:
    """Everything in one ``bayesian_net/`` folder.

    ``descriptions`` maps the name of each bag file (without ``_aff_bag.txt``) to its
    dataset (read when first used); :attr:`labeled` and :attr:`recognized` pick the
    transcriptions and the recognizer output by the authors' naming (``*lab*`` for
    labeled, any other name for recognized). More than one candidate for either is an
    error, never a silent choice. :meth:`sources` names the files behind each result.
    """

    root: Path
    schema: Schema
    descriptions: Mapping[str, Dataset] = field(default_factory=dict)
    experiments: Experiments | None = None
    instructions: Instructions | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.descriptions, BagFiles):
            object.__setattr__(self, "descriptions", BagFiles.of(self.descriptions))

    def _one(self, which: str, names: list[str]) -> str | None:
        if len(names) > 1:
            raise DataFormatError(
                f"{len(names)} bag files could be the {which} descriptions ("
                + ", ".join(f"{n}{BAG_SUFFIX}" for n in names)
                + "): langboot will not guess; keep one, or name the one to use",
                path=self.root / DATA_DIR,
            )
        return names[0] if names else None

    @property
    def labeled_name(self) -> str | None:
        """Name of the transcribed descriptions' bag file (the one containing ``lab``), if any.

        Raises
        ------
        DataFormatError
            If more than one bag file could be it.
        """
        return self._one("labeled", sorted(n for n in self.descriptions if "lab" in n))

    @property
    def recognized_name(self) -> str | None:
        """Name of the recognized descriptions' bag file (the one without ``lab``), if any.

        Raises
        ------
        DataFormatError
            If more than one bag file could be it.
        """
        return self._one("recognized", sorted(n for n in self.descriptions if "lab" not in n))

    @property
    def labeled(self) -> Dataset:
        """The transcribed descriptions ("labeled speech")."""
        return self.get("labeled")

    @property
    def recognized(self) -> Dataset:
        """The recognizer's descriptions ("recognized speech")."""
        return self.get("recognized")

    def get(self, which: str) -> Dataset:
        """``"labeled"``, ``"recognized"`` or the name of a bag file."""
        name = self.resolve(which)
        return self.descriptions[name]

    def resolve(self, which: str) -> str:
        """The bag-file name behind ``"labeled"``, ``"recognized"`` or a name."""
        if which == "labeled":
            name = self.labeled_name
        elif which == "recognized":
            name = self.recognized_name
        else:
            name = which
        if name is None or name not in self.descriptions:
            have = ", ".join(sorted(self.descriptions)) or "none"
            raise DataFormatError(f"no {which!r} descriptions (bag files found: {have})", path=self.root / DATA_DIR)
        return name

    def file_of(self, which: str) -> Path:
        """The bag file behind ``"labeled"``, ``"recognized"`` or a name."""
        name = self.resolve(which)
        d = self.descriptions
        return d.path(name) if isinstance(d, BagFiles) else self.root / DATA_DIR / f"{name}{BAG_SUFFIX}"

    def sources(self) -> dict[str, str]:
        """The files each part was read from: schema, labeled, recognized, experiments, instructions."""
        out = {"schema": str(self.root / NETWORK_DEFINITION)}
        for which in ("labeled", "recognized"):
            if (self.labeled_name if which == "labeled" else self.recognized_name) is not None:
                out[which] = str(self.file_of(which))
        if self.experiments is not None:
            out["experiments"] = str(self.root / EXPERIMENTS)
        if self.instructions is not None:
            out["instructions"] = str(self.root / INSTRUCTIONS)
        return out


def read_corpus(root: str | Path, *, n_judges: int = 5) -> Corpus:
    """Read a ``bayesian_net/`` folder in the authors' layout.

    Bag files are read when first used (:class:`BagFiles`).
    """
    root = Path(root)
    if not root.exists():
        raise DataFormatError("data folder not found", path=root)
    if not root.is_dir():
        raise DataFormatError("expected a data folder (config/, data/), found a file", path=root)
    schema = read_schema(root / NETWORK_DEFINITION)
    bags = sorted((root / DATA_DIR).glob(f"*{BAG_SUFFIX}"))
    descriptions = BagFiles({p.name[: -len(BAG_SUFFIX)]: p for p in bags}, schema)
    exp_path = root / EXPERIMENTS
    experiments = read_experiments(exp_path, schema) if os.path.lexists(exp_path) else None
    ins_path = root / INSTRUCTIONS
    instructions = read_instructions(ins_path, schema, n_judges) if os.path.lexists(ins_path) else None
    return Corpus(root, schema, descriptions, experiments, instructions)


def write_corpus(corpus: Corpus, root: str | Path) -> None:
    """Write a corpus in the authors' layout (each file atomically)."""
    root = Path(root)
    write_schema(corpus.schema, root / NETWORK_DEFINITION)
    for name, ds in corpus.descriptions.items():
        write_bag_dataset(ds, root / DATA_DIR / f"{name}{BAG_SUFFIX}")
    if corpus.experiments is not None:
        write_experiments(corpus.experiments, root / EXPERIMENTS)
    if corpus.instructions is not None:
        write_instructions(corpus.instructions, root / INSTRUCTIONS)
