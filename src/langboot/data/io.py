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

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from langboot._io import atomic_write
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.data.schema import ABSENT, Kind, Schema, Variable
from langboot.errors import DataFormatError

NETWORK_DEFINITION = Path("config/networkDefinition.txt")
EXPERIMENTS = Path("config/affdata.txt")
INSTRUCTIONS = Path("data/instructions_judgement.txt")
DATA_DIR = Path("data")
BAG_SUFFIX = "_aff_bag.txt"


def _read_lines(path: Path) -> list[str]:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise DataFormatError("file not found", path=path) from None
    except IsADirectoryError:
        raise DataFormatError("expected a file, found a directory", path=path) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise DataFormatError("not UTF-8 text", path=path, line=line) from None
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise DataFormatError("file is empty", path=path)
    return lines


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
            raise DataFormatError(f"node {name!r} repeats a value: {values}", path=path, line=n)
        kind: Kind = "word" if values == (ABSENT, name) else "affordance"
        variables.append(Variable(name, kind, values))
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
            raise DataFormatError(f"header names {got!r} where the schema has {want!r}", path=path, line=1, column=j)
    variables = [schema[n] for n in names]
    lookup = [{value: i for i, value in enumerate(v.values)} for v in variables]
    data = np.empty((len(lines) - 1, len(names)), dtype=np.int64)
    leads = []
    for i, line in enumerate(lines[1:]):
        n = i + 2
        f = [x.strip() for x in _fields(line)]
        if len(f) != expected:
            what = "truncated row" if len(f) < expected else "too many columns"
            raise DataFormatError(
                f"{what}: {len(f)} columns, expected {expected}",
                path=path,
                line=n,
                column=min(len(f), expected) + 1 if len(f) < expected else expected + 1,
            )
        leads.append("\t".join(f[:lead]))
        for j, (value, table) in enumerate(zip(f[lead:], lookup, strict=True)):
            try:
                data[i, j] = table[value]
            except KeyError:
                v = variables[j]
                raise DataFormatError(
                    f"unknown value {value!r} of node {v.name!r} (known: {', '.join(v.values)})",
                    path=path,
                    line=n,
                    column=lead + j + 1,
                ) from None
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
    ds = experiments.dataset
    with atomic_write(path) as fh:
        fh.write("\t".join(("Exp",) + ds.schema.names) + "\n")
        for eid, rec in zip(experiments.ids, ds.records(), strict=True):
            fh.write("\t".join([eid] + rec) + "\n")


def read_instructions(path: str | Path, schema: Schema, n_judges: int = 5) -> Instructions:
    """Read ``instructions_judgement.txt``: instruction, then vote counts per judged value.

    Judged value columns are named by value (``grasp``, ``green1``, ...); each must be a
    value of exactly one affordance node of ``schema``.
    """
    path = Path(path)
    lines = _read_lines(path)
    header = [x.strip() for x in lines[0].split("\t")]
    if len(header) < 2:
        raise DataFormatError("header needs the instruction column and value columns", path=path, line=1)
    owner: dict[str, str] = {}
    for v in schema:
        if v.kind == "affordance":
            for value in v.values:
                owner.setdefault(value, v.name)
    columns = []
    for j, value in enumerate(header[1:], start=2):
        node, _, val = value.partition(".")
        if val and node in schema:  # "Node.value" spelling for values shared by two nodes
            columns.append((node, schema[node].values[schema[node].encode(val)]))
            continue
        if value not in owner:
            raise DataFormatError(
                f"column {value!r} is not a value of any affordance node", path=path, line=1, column=j
            )
        columns.append((owner[value], value))
    texts, votes = [], []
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
            try:
                k = int(x)
            except ValueError:
                raise DataFormatError(f"vote count {x!r} is not an integer", path=path, line=i, column=j) from None
            if not 0 <= k <= n_judges:
                raise DataFormatError(f"vote count {k} is outside 0..{n_judges}", path=path, line=i, column=j)
            row.append(k)
        texts.append(f[0])
        votes.append(row)
    return Instructions(tuple(texts), tuple(columns), np.asarray(votes, dtype=np.int64), n_judges)


def write_instructions(instructions: Instructions, path: str | Path) -> None:
    with atomic_write(path) as fh:
        fh.write("\t".join(["Instruction"] + [v for _, v in instructions.columns]) + "\n")
        for text, row in zip(instructions.texts, instructions.votes.tolist(), strict=True):
            fh.write("\t".join([text] + [str(x) for x in row]) + "\n")


@dataclass(frozen=True, eq=False)
class Corpus:
    """Everything in one ``bayesian_net/`` folder.

    ``descriptions`` maps the name of each bag file (without ``_aff_bag.txt``) to its
    dataset; :attr:`labeled` and :attr:`recognized` pick the transcriptions and the
    recognizer output by the authors' naming (``*lab*`` for labeled).
    """

    root: Path
    schema: Schema
    descriptions: dict[str, Dataset] = field(default_factory=dict)
    experiments: Experiments | None = None
    instructions: Instructions | None = None

    @property
    def labeled_name(self) -> str | None:
        names = sorted(n for n in self.descriptions if "lab" in n)
        return names[0] if names else None

    @property
    def recognized_name(self) -> str | None:
        names = sorted(n for n in self.descriptions if "lab" not in n)
        return names[0] if names else None

    @property
    def labeled(self) -> Dataset:
        return self.get("labeled")

    @property
    def recognized(self) -> Dataset:
        return self.get("recognized")

    def get(self, which: str) -> Dataset:
        """``"labeled"``, ``"recognized"`` or the name of a bag file."""
        name = {"labeled": self.labeled_name, "recognized": self.recognized_name}.get(which, which)
        if name is None or name not in self.descriptions:
            have = ", ".join(sorted(self.descriptions)) or "none"
            raise DataFormatError(f"no {which!r} descriptions (bag files found: {have})", path=self.root / DATA_DIR)
        return self.descriptions[name]


def read_corpus(root: str | Path, *, n_judges: int = 5) -> Corpus:
    """Read a ``bayesian_net/`` folder in the authors' layout."""
    root = Path(root)
    if not root.is_dir():
        raise DataFormatError("data folder not found", path=root)
    schema = read_schema(root / NETWORK_DEFINITION)
    bags = sorted((root / DATA_DIR).glob(f"*{BAG_SUFFIX}"))
    descriptions = {p.name[: -len(BAG_SUFFIX)]: read_bag_dataset(p, schema) for p in bags}
    exp_path = root / EXPERIMENTS
    experiments = read_experiments(exp_path, schema) if exp_path.exists() else None
    ins_path = root / INSTRUCTIONS
    instructions = read_instructions(ins_path, schema, n_judges) if ins_path.exists() else None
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
