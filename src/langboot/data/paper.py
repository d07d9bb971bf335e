"""The paper's published figures, as data.

Everything the Results section of Salvi et al. (2012) prints and the project can hold
its own figures against: Table VI (prediction accuracy), Tables IV and V (the example
tables), the recognizer scores, the two-way analyses, the staged-learning observations
and the structure findings, each with where in the paper it comes from. The figures
live in the package data file ``paper.toml`` (transcribed from the paper's LaTeX
source); :func:`load_paper` reads it once, without touching anything else.

Numbers keep the precision the paper prints them with (:class:`Printed`), so that our
figures can be formatted the same way and compared cell by cell. Where ours differ at
that precision on the authors' data, :attr:`Paper.differences` says by how much and
why; see ``docs/paper.md``.

Examples
--------
>>> from langboot.data.paper import load_paper
>>> paper = load_paper()
>>> print(paper.citation.short)
Salvi et al., IEEE Trans. SMC-B 42(3), 2012
>>> cell = paper.table6[("labeled", "with_affordances", "soft")]
>>> cell.text, cell.format(0.9008580263514055), cell.agrees(0.9008580263514055)
('0.90', '0.90', True)
>>> paper.difference("table6.labeled.without_affordances.hard").langboot
'0.72'
"""

from __future__ import annotations

import functools
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from decimal import Decimal
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import numpy as np

from langboot.data.dataset import Dataset
from langboot.data.schema import AFFORDANCE_NODES
from langboot.errors import DataFormatError

Style = Literal["fixed", "sci", "percent"]

_FIXED = re.compile(r"^-?\d+\.(\d+)$")
_SCI = re.compile(r"^(\d)\.(\d+)([eE])([-+]?)(\d+)$")
_PERCENT = re.compile(r"^(\d+)(?:\.(\d+))?%$")


@dataclass(frozen=True)
class Printed:
    """A number as the paper prints it, with the precision that goes with it.

    Parameters
    ----------
    text : str
        The figure exactly as printed, e.g. ``"0.71"``, ``"1.500E-03"``, ``"82.7%"``.
    value : float
        Its value (``"82.7%"`` is 0.827).
    style : {"fixed", "sci", "percent"}
        Fixed decimals, scientific notation (an exact zero printed as ``"0.0"``, as the
        paper's Table V does) or a percentage.
    digits : int
        Decimals (fixed, percent) or decimals of the mantissa (sci).
    letter, exp_width : str, int
        Scientific notation only: the exponent letter and the digits of the exponent
        (``"1.500E-03"``: ``"E"``, 2; ``"5.361e-9"``: ``"e"``, 1).

    Examples
    --------
    >>> p = Printed.parse("1.500E-03")
    >>> p.value, p.format(0.00150004), p.format(0.0)
    (0.0015, '1.500E-03', '0.0')
    >>> Printed.parse("5.361e-9").format(5.360965654031104e-09)
    '5.361e-9'
    >>> Printed.parse("82.7%").format(0.8233234581201185)
    '82.3%'
    """

    text: str
    value: float
    style: Style
    digits: int
    letter: str = "E"
    exp_width: int = 2

    @classmethod
    def parse(cls, text: str, *, style: Style | None = None, digits: int | None = None) -> Printed:
        """Read a printed figure; ``style``/``digits`` give the column's style for ``"0.0"``.

        Raises
        ------
        ValueError
            If ``text`` is not a number in one of the three styles.
        """
        t = str(text).strip()
        if style == "sci" and t == "0.0":
            return cls(t, 0.0, "sci", 3 if digits is None else digits)
        if m := _SCI.match(t):
            return cls(t, float(t), "sci", len(m.group(2)), m.group(3), len(m.group(5)))
        if m := _PERCENT.match(t):
            return cls(t, float(Decimal(t[:-1]) / 100), "percent", len(m.group(2) or ""))
        if m := _FIXED.match(t):
            return cls(t, float(t), "fixed", len(m.group(1)))
        raise ValueError(f"a printed figure must look like 0.71, 1.500E-03 or 82.7%; got {text!r}")

    def format(self, x: float) -> str:
        """``x`` printed the way the paper prints this figure."""
        x = float(x)
        if self.style == "fixed":
            return f"{x:.{self.digits}f}"
        if self.style == "percent":
            return f"{100.0 * x:.{self.digits}f}%"
        if x == 0.0:
            return "0.0"
        mantissa, exponent = f"{x:.{self.digits}e}".split("e")
        e = int(exponent)
        sign = "-" if e < 0 else ("+" if self.text and "+" in self.text else "")
        return f"{mantissa}{self.letter}{sign}{abs(e):0{self.exp_width}d}"

    def agrees(self, x: float) -> bool:
        """Whether ``x`` prints as this figure at the paper's precision."""
        return self.format(x) == self.text

    def difference(self, x: float) -> float:
        """``x`` minus the printed value."""
        return float(x) - self.value


@dataclass(frozen=True)
class Citation:
    """Bibliographic reference of the paper.

    Examples
    --------
    >>> c = load_paper().citation
    >>> c.url
    'https://doi.org/10.1109/TSMCB.2011.2172420'
    """

    authors: tuple[str, ...]
    title: str
    journal: str
    volume: int
    number: int
    pages: str
    year: int
    doi: str

    @property
    def url(self) -> str:
        """The DOI as a link."""
        return f"https://doi.org/{self.doi}"

    @property
    def short(self) -> str:
        """First author, journal, volume and year."""
        last = self.authors[0].split()[-1]
        return f"{last} et al., IEEE Trans. SMC-B {self.volume}({self.number}), {self.year}"

    def __str__(self) -> str:
        names = ", ".join(self.authors[:-1]) + " and " + self.authors[-1]
        return (f"{names}, \u201c{self.title},\u201d {self.journal}, vol. {self.volume}, no. {self.number}, "
                f"pp. {self.pages}, {self.year}, doi:{self.doi}")


@dataclass(frozen=True)
class DatasetFacts:
    """Sizes of the paper's data set (Sec. V)."""

    experiments: int
    descriptions: int
    descriptions_per_experiment: int
    speakers: int
    vocabulary_size: int
    instructions: int
    judges: int
    source: str


@dataclass(frozen=True)
class Table4Cell:
    """One cell of Table IV: the best action for one object and one verbal input.

    ``action`` and ``p`` are ``None`` for a dash (a probability that prints as 0.00 at
    two decimals); ``best`` marks the bold cell.

    Examples
    --------
    >>> cell = Table4Cell.parse("tap 0.12*")
    >>> cell.action, cell.p.text, cell.best
    ('tap', '0.12', True)
    >>> cell.agrees("tap", 0.12228586302125026), Table4Cell.parse("-").agrees("grasp", 0.0036)
    (True, True)
    """

    action: str | None
    p: Printed | None
    best: bool = False

    @classmethod
    def parse(cls, text: str) -> Table4Cell:
        """Read ``"-"`` or ``"<action> <p>"``, with a trailing ``*`` for bold."""
        t = text.strip()
        best = t.endswith("*")
        t = t.rstrip("*").strip()
        if t == "-":
            return cls(None, None, best)
        action, _, p = t.partition(" ")
        if not action or not p:
            raise ValueError(f"a Table IV cell must be '-' or '<action> <p>'; got {text!r}")
        return cls(action, Printed.parse(p), best)

    @property
    def dash(self) -> bool:
        """Whether the paper shows a dash here."""
        return self.p is None

    def format(self, action: str, p: float) -> str:
        """Our cell as the paper would print it (``"-"`` below the two-digit precision)."""
        shown = f"{float(p):.2f}" if self.p is None else self.p.format(p)
        return "-" if float(shown) == 0.0 else f"{action} {shown}"

    def agrees(self, action: str, p: float) -> bool:
        """Whether our (action, p) prints as this cell."""
        return self.format(action, p) == ("-" if self.p is None else f"{self.action} {self.p.text}")


@dataclass(frozen=True)
class Table4:
    """Table IV (a) or (b): best action and p(a, F_o | W_s) per object and input (eq. 2).

    ``cells[i][j]`` is object ``objects[i]`` and input ``inputs[j]``.
    """

    caption: str
    objects: tuple[str, ...]
    object_labels: tuple[str, ...]
    inputs: tuple[str, ...]
    cells: tuple[tuple[Table4Cell, ...], ...]
    source: str

    def cell(self, obj: str, text: str) -> Table4Cell:
        """The cell of one object (data names, e.g. ``"green1 big circle"``) and input."""
        return self.cells[self.objects.index(obj)][self.inputs.index(text)]

    def best(self, text: str) -> str | None:
        """The object of the bold cell for an input, or ``None`` (nothing is possible)."""
        j = self.inputs.index(text)
        hits = [o for o, row in zip(self.objects, self.cells, strict=True) if row[j].best]
        return hits[0] if hits else None


@dataclass(frozen=True)
class Table5:
    """Table V (a) or (b): N-best rescoring with the objects in context (eq. 3).

    ``cells[i][j]`` is prod_w p(w | X_o) of object ``objects[i]`` and hypothesis
    ``hypotheses[j]``; ``scores[j]`` the final score; ``best`` the bold hypothesis.
    """

    caption: str
    objects: tuple[str, ...]
    object_labels: tuple[str, ...]
    hypotheses: tuple[str, ...]
    recognizer_p: tuple[Printed, ...]
    cells: tuple[tuple[Printed, ...], ...]
    scores: tuple[Printed, ...]
    best: str | None
    source: str

    @property
    def nbest(self) -> tuple[tuple[str, float], ...]:
        """The N-best list: (words, recognizer probability)."""
        return tuple((h, p.value) for h, p in zip(self.hypotheses, self.recognizer_p, strict=True))


@dataclass(frozen=True)
class RecognitionExample:
    """The worked example of recognizer scoring (tab:recexample)."""

    reference: str
    recognized: str
    substitutions: int
    insertions: int
    deletions: int
    false_rejections: tuple[str, ...]
    false_acceptances: tuple[str, ...]
    source: str


@dataclass(frozen=True)
class RecognizerFigures:
    """The recognizer's scores (Sec. V-C); fractions, printed as percentages."""

    word_accuracy: Printed
    bag_correct: Printed
    bag_false_rejection: Printed
    bag_false_acceptance: Printed
    vocabulary_correct: Printed
    vocabulary_false_rejection: Printed
    vocabulary_false_acceptance: Printed
    utterances_per_false_acceptance: Printed
    utterances_per_false_rejection: Printed
    example: RecognitionExample
    source: str

    def figures(self) -> dict[str, Printed]:
        """The printed figures by name (the example left out)."""
        return {k: getattr(self, k) for k in _RECOGNIZER_FIELDS}


_RECOGNIZER_FIELDS = (
    "word_accuracy", "bag_correct", "bag_false_rejection", "bag_false_acceptance", "vocabulary_correct",
    "vocabulary_false_rejection", "vocabulary_false_acceptance", "utterances_per_false_acceptance",
    "utterances_per_false_rejection",
)


@dataclass(frozen=True)
class SignificanceTest:
    """One term of the paper's two-way analyses (Sec. VI-C).

    ``p`` is ``None`` where the paper only gives its verdict ("not significant").

    Examples
    --------
    >>> t = load_paper().test("hard", "topology")
    >>> t.p.text, t.alpha, t.agrees(0.001944414054574539)
    ('0.002', 0.01, True)
    """

    response: Literal["soft", "hard"]
    term: Literal["data", "topology"]
    p: Printed | None
    alpha: float
    significant: bool
    quote: str
    source: str

    def agrees(self, p_value: float) -> bool:
        """Same verdict at ``alpha`` and, where the paper prints p, the same printed p."""
        verdict = bool(p_value < self.alpha) == self.significant
        return verdict and (self.p is None or self.p.agrees(p_value))


@dataclass(frozen=True)
class Observation:
    """A statement of the paper, quoted, with an identifier."""

    id: str
    quote: str


@dataclass(frozen=True)
class StagedFigures:
    """The staged-learning experiment as the paper describes it (Sec. VI-C)."""

    sizes: tuple[int, ...]
    repetitions: int
    observations: tuple[Observation, ...]
    source: str


Check = Literal[
    "no_parents", "parents_equal", "parents_include", "not_parents_equal", "spurious_parents",
    "same_in_both", "swapped", "no_affordance_arcs", "word_counts", "only_when",
]
_STRUCTURE_CHECKS = frozenset(Check.__args__)  # type: ignore[attr-defined]
_DATA_CHECKS = frozenset({"word_counts", "only_when"})
Parents = Mapping[str, Sequence[str]]


@dataclass(frozen=True)
class StructureFinding:
    """A finding of Sec. VI-A (or V-A) about the learned structure or the data.

    ``check`` says how to hold a network (or a data set) against it; see the comment
    block above ``[[structure]]`` in ``paper.toml``. :meth:`holds_for` returns the words
    for which the finding holds, so that a partial agreement can be stated exactly.
    """

    id: str
    data: Literal["labeled", "recognized", "both"]
    check: Check
    quote: str
    source: str
    words: tuple[str, ...] = ()
    nodes: tuple[str, ...] = ()
    node: str = ""
    value: str = ""
    given: str = ""
    given_value: str = ""
    counts: Mapping[str, int] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def about_data(self) -> bool:
        """Whether the finding is about the data (``holds_in``) rather than a structure."""
        return self.check in _DATA_CHECKS

    def holds_for(self, parents: Parents, labeled: Parents | None = None) -> tuple[str, ...]:
        """The finding's words for which it holds in a network.

        Parameters
        ----------
        parents : mapping node -> parent names
            The network to check (every node, words and affordance nodes).
        labeled : mapping node -> parent names, optional
            The labeled network, for ``same_in_both`` and ``swapped``.

        Returns
        -------
        tuple of str
            In the finding's order; for ``no_affordance_arcs``, ``(node,)`` or ``()``.
            For ``no_parents``, also requires that no other word is parentless: any extra
            parentless word is appended after a ``"+"``.
        """
        ps = {k: frozenset(v) for k, v in parents.items()}
        want = frozenset(self.nodes)
        if self.check == "no_parents":
            held = tuple(w for w in self.words if not ps[w])
            extra = tuple(w for w, p in parents.items() if not p and w not in self.words and _is_word(w))
            return held + (("+",) + extra if extra else ())
        if self.check == "parents_equal":
            return tuple(w for w in self.words if ps[w] == want)
        if self.check == "parents_include":
            return tuple(w for w in self.words if want <= ps[w])
        if self.check == "not_parents_equal":
            return tuple(w for w in self.words if ps[w] != want)
        if self.check == "spurious_parents":
            held = tuple(w for w in self.words if self.node in ps[w])
            others = frozenset().union(*(ps[w] - {self.node} for w in self.words))
            return held if others == want else ()
        if self.check in ("same_in_both", "swapped"):
            if labeled is None:
                raise ValueError(f"the finding {self.id!r} compares two networks: pass labeled=")
            lab = {k: frozenset(v) for k, v in labeled.items()}
            if self.check == "same_in_both":
                return tuple(w for w in self.words if ps[w] == lab[w])
            a, b = self.words
            return tuple(w for w, o in ((a, b), (b, a)) if ps[w] == lab[o])
        if self.check == "no_affordance_arcs":
            linked = any(self.node in p for k, p in ps.items() if not _is_word(k)) or bool(ps.get(self.node))
            return () if linked else (self.node,)
        raise ValueError(f"the finding {self.id!r} is about the data ({self.check}); use holds_in")

    def expected(self) -> tuple[str, ...]:
        """What :meth:`holds_for` returns when the finding holds in full."""
        if self.check == "no_affordance_arcs":
            return (self.node,)
        return self.words

    def holds_in(self, dataset: Dataset) -> bool:
        """Whether a data finding (``word_counts``, ``only_when``) holds in ``dataset``."""
        schema = dataset.schema
        if self.check == "word_counts":
            action = dataset.column("Action")
            words = dataset.columns(self.words)
            per_value = {v: int(words[action == i].sum()) for i, v in enumerate(schema["Action"].values)}
            return per_value == {v: int(self.counts.get(v, 0)) for v in schema["Action"].values}
        if self.check == "only_when":
            at = dataset.column(self.node) == schema.encode(self.node, self.value)
            given = dataset.column(self.given) == schema.encode(self.given, self.given_value)
            return bool(np.all(given[at]))
        raise ValueError(f"the finding {self.id!r} is about a structure ({self.check}); use holds_for")


def _is_word(name: str) -> bool:
    # The findings are about the paper's network, whose affordance nodes are fixed.
    return name not in AFFORDANCE_NODES


@dataclass(frozen=True)
class KnownDifference:
    """Where our figure on the authors' data differs from the paper's at its precision.

    ``paper`` and ``langboot`` are as printed (for structure findings: the words for
    which the finding holds); ``why`` explains.
    """

    key: str
    paper: str
    langboot: str
    why: str


@dataclass(frozen=True)
class Paper:
    """The paper's published figures (see the module docstring)."""

    citation: Citation
    dataset: DatasetFacts
    table4: Mapping[str, Table4]
    table5: Mapping[str, Table5]
    table6: Mapping[tuple[str, str, str], Printed]
    table6_source: str
    recognizer: RecognizerFigures
    statistics: tuple[SignificanceTest, ...]
    staged: StagedFigures
    structure: tuple[StructureFinding, ...]
    differences: Mapping[str, KnownDifference]
    path: Path

    def accuracy(self, data: str, topology: str, measure: str) -> Printed:
        """One cell of Table VI, e.g. ``("labeled", "with_affordances", "soft")``."""
        try:
            return self.table6[(data, topology, measure)]
        except KeyError:
            raise KeyError(f"Table VI has no cell {(data, topology, measure)!r}; cells: "
                           f"{', '.join(map(str, self.table6))}") from None

    def test(self, response: str, term: str) -> SignificanceTest:
        """The paper's verdict on one term (``"data"``/``"topology"``) of one analysis."""
        for t in self.statistics:
            if (t.response, t.term) == (response, term):
                return t
        raise KeyError(f"the paper reports no test of {term!r} on {response!r} scores")

    def finding(self, finding_id: str) -> StructureFinding:
        """A structure finding by its identifier."""
        for f in self.structure:
            if f.id == finding_id:
                return f
        raise KeyError(f"no structure finding {finding_id!r}; known: {', '.join(f.id for f in self.structure)}")

    def difference(self, key: str) -> KnownDifference | None:
        """The documented difference of one figure (e.g. ``"recognizer.bag_correct"``), if any."""
        return self.differences.get(key)


# -- loading ----------------------------------------------------------------------------


class _Reader:
    """Typed access to the parsed TOML with errors that name the file and the field."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, where: str, message: str) -> DataFormatError:
        return DataFormatError(message, path=self.path, column=where)

    def get(self, table: Mapping[str, Any], key: str, kind: type | tuple[type, ...], where: str) -> Any:
        if key not in table:
            raise self.fail(f"{where}.{key}", "missing")
        value = table[key]
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            name = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
            raise self.fail(f"{where}.{key}", f"must be {name}; got {value!r}")
        return value

    def strings(self, table: Mapping[str, Any], key: str, where: str, n: int | None = None) -> tuple[str, ...]:
        value = self.get(table, key, list, where)
        if not all(isinstance(v, str) for v in value):
            raise self.fail(f"{where}.{key}", f"must be a list of strings; got {value!r}")
        if n is not None and len(value) != n:
            raise self.fail(f"{where}.{key}", f"must have {n} entries; got {len(value)}")
        return tuple(value)

    def printed(self, text: Any, where: str, **style: Any) -> Printed:
        if not isinstance(text, str):
            raise self.fail(where, f"must be a number as printed, in quotes; got {text!r}")
        try:
            return Printed.parse(text, **style)
        except ValueError as exc:
            raise self.fail(where, str(exc)) from None

    def grid(self, table: Mapping[str, Any], where: str, n_rows: int, n_cols: int) -> list[list[str]]:
        rows = self.get(table, "rows", list, where)
        if len(rows) != n_rows:
            raise self.fail(f"{where}.rows", f"must have {n_rows} rows (one per object); got {len(rows)}")
        for i, row in enumerate(rows):
            if not isinstance(row, list) or len(row) != n_cols or not all(isinstance(c, str) for c in row):
                raise self.fail(f"{where}.rows[{i}]", f"must be a list of {n_cols} strings; got {row!r}")
        return rows


def _read(path: Path, text: str) -> Paper:
    r = _Reader(path)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DataFormatError(f"not valid TOML: {exc}", path=path) from None
    version = r.get(doc, "format_version", int, "")
    if version != 1:
        raise r.fail("format_version", f"unknown version {version}; this langboot reads version 1")

    c = r.get(doc, "citation", dict, "")
    citation = Citation(
        r.strings(c, "authors", "citation"), r.get(c, "title", str, "citation"), r.get(c, "journal", str, "citation"),
        r.get(c, "volume", int, "citation"), r.get(c, "number", int, "citation"), r.get(c, "pages", str, "citation"),
        r.get(c, "year", int, "citation"), r.get(c, "doi", str, "citation"),
    )
    d = r.get(doc, "dataset", dict, "")
    dataset = DatasetFacts(**{k: r.get(d, k, int, "dataset") for k in (
        "experiments", "descriptions", "descriptions_per_experiment", "speakers", "vocabulary_size",
        "instructions", "judges")}, source=r.get(d, "source", str, "dataset"))

    t6 = r.get(doc, "table6", dict, "")
    table6: dict[tuple[str, str, str], Printed] = {}
    for data in ("labeled", "recognized"):
        for topology in ("with_affordances", "without_affordances"):
            where = f"table6.{data}.{topology}"
            cell = r.get(r.get(t6, data, dict, "table6"), topology, dict, f"table6.{data}")
            for measure in ("soft", "hard"):
                table6[(data, topology, measure)] = r.printed(r.get(cell, measure, str, where), f"{where}.{measure}")

    t4 = r.get(doc, "table4", dict, "")
    objects = r.strings(t4, "objects", "table4")
    labels = r.strings(t4, "object_labels", "table4", len(objects))
    inputs = r.strings(t4, "inputs", "table4")
    table4 = {}
    for name in ("labeled", "recognized"):
        where = f"table4.{name}"
        part = r.get(t4, name, dict, "table4")
        cells = []
        for i, row in enumerate(r.grid(part, where, len(objects), len(inputs))):
            try:
                cells.append(tuple(Table4Cell.parse(c) for c in row))
            except ValueError as exc:
                raise r.fail(f"{where}.rows[{i}]", str(exc)) from None
        table4[name] = Table4(r.get(part, "caption", str, where), objects, labels, inputs, tuple(cells),
                              r.get(t4, "source", str, "table4"))

    t5 = r.get(doc, "table5", dict, "")
    hyps = r.strings(t5, "hypotheses", "table5")
    asr_p = tuple(r.printed(p, f"table5.recognizer_p[{j}]")
                  for j, p in enumerate(r.strings(t5, "recognizer_p", "table5", len(hyps))))
    table5 = {}
    for name in ("labeled", "recognized"):
        where = f"table5.{name}"
        part = r.get(t5, name, dict, "table5")
        grid = [tuple(r.printed(c, f"{where}.rows[{i}][{j}]", style="sci") for j, c in enumerate(row))
                for i, row in enumerate(r.grid(part, where, len(objects), len(hyps)))]
        raw = r.strings(part, "scores", where, len(hyps))
        scores = tuple(r.printed(s.rstrip("*"), f"{where}.scores[{j}]", style="sci") for j, s in enumerate(raw))
        best = [h for h, s in zip(hyps, raw, strict=True) if s.endswith("*")]
        table5[name] = Table5(r.get(part, "caption", str, where), objects, labels, hyps, asr_p, tuple(grid),
                              scores, best[0] if best else None, r.get(t5, "source", str, "table5"))

    rec = r.get(doc, "recognizer", dict, "")
    ex = r.get(rec, "example", dict, "recognizer")
    w = "recognizer.example"
    example = RecognitionExample(
        r.get(ex, "reference", str, w), r.get(ex, "recognized", str, w), r.get(ex, "substitutions", int, w),
        r.get(ex, "insertions", int, w), r.get(ex, "deletions", int, w), r.strings(ex, "false_rejections", w),
        r.strings(ex, "false_acceptances", w), r.get(ex, "source", str, w),
    )
    recognizer = RecognizerFigures(
        **{k: r.printed(r.get(rec, k, str, "recognizer"), f"recognizer.{k}") for k in _RECOGNIZER_FIELDS},
        example=example, source=r.get(rec, "source", str, "recognizer"),
    )

    statistics = []
    for i, s in enumerate(r.get(doc, "statistics", list, "")):
        where = f"statistics[{i}]"
        response, term = r.get(s, "response", str, where), r.get(s, "term", str, where)
        if response not in ("soft", "hard") or term not in ("data", "topology"):
            raise r.fail(where, f"response must be soft or hard and term data or topology; got {response}, {term}")
        p = r.printed(s["p"], f"{where}.p") if "p" in s else None
        statistics.append(SignificanceTest(response, term, p, float(r.get(s, "alpha", float, where)),  # type: ignore[arg-type]
                                           r.get(s, "significant", bool, where), r.get(s, "quote", str, where),
                                           r.get(s, "source", str, where)))

    st = r.get(doc, "staged", dict, "")
    sizes = r.get(st, "sizes", list, "staged")
    if not all(isinstance(x, int) and x > 0 for x in sizes):
        raise r.fail("staged.sizes", f"must be positive integers; got {sizes!r}")
    staged = StagedFigures(
        tuple(sizes), r.get(st, "repetitions", int, "staged"),
        tuple(Observation(r.get(o, "id", str, f"staged.observations[{i}]"),
                          r.get(o, "quote", str, f"staged.observations[{i}]"))
              for i, o in enumerate(r.get(st, "observations", list, "staged"))),
        r.get(st, "source", str, "staged"),
    )

    structure = []
    for i, f in enumerate(r.get(doc, "structure", list, "")):
        where = f"structure[{i}]"
        check = r.get(f, "check", str, where)
        if check not in _STRUCTURE_CHECKS:
            raise r.fail(f"{where}.check", f"must be one of {', '.join(sorted(_STRUCTURE_CHECKS))}; got {check!r}")
        data = r.get(f, "data", str, where)
        if data not in ("labeled", "recognized", "both"):
            raise r.fail(f"{where}.data", f"must be labeled, recognized or both; got {data!r}")
        counts = f.get("counts", {})
        if not isinstance(counts, dict) or not all(isinstance(v, int) for v in counts.values()):
            raise r.fail(f"{where}.counts", f"must map action values to integers; got {counts!r}")
        structure.append(StructureFinding(
            r.get(f, "id", str, where), data, check, r.get(f, "quote", str, where),  # type: ignore[arg-type]
            r.get(f, "source", str, where),
            words=r.strings(f, "words", where) if "words" in f else (),
            nodes=r.strings(f, "nodes", where) if "nodes" in f else (),
            node=str(f.get("node", "")), value=str(f.get("value", "")), given=str(f.get("given", "")),
            given_value=str(f.get("given_value", "")), counts=MappingProxyType(dict(counts)),
        ))
    ids = [f.id for f in structure]
    if dup := sorted({i for i in ids if ids.count(i) > 1}):
        raise r.fail("structure", f"duplicate ids {dup}")

    differences = {}
    for i, x in enumerate(r.get(doc, "differences", list, "")):
        where = f"differences[{i}]"
        diff = KnownDifference(*(r.get(x, k, str, where) for k in ("key", "paper", "langboot", "why")))
        if diff.key in differences:
            raise r.fail(f"{where}.key", f"{diff.key!r} is listed twice")
        differences[diff.key] = diff

    return Paper(citation, dataset, MappingProxyType(table4), MappingProxyType(table5), MappingProxyType(table6),
                 r.get(t6, "source", str, "table6"), recognizer, tuple(statistics), staged, tuple(structure),
                 MappingProxyType(differences), path)


@functools.cache
def _packaged() -> Paper:
    resource = resources.files("langboot.data").joinpath("paper.toml")
    return _read(Path(str(resource)), resource.read_text(encoding="utf-8"))


def load_paper(path: str | Path | None = None) -> Paper:
    """The paper's figures: the packaged ``paper.toml`` (read once), or another such file.

    Parameters
    ----------
    path : path-like, optional
        A file in the same format (e.g. a corrected transcription); by default the one
        shipped with langboot.

    Raises
    ------
    DataFormatError
        If the file is not valid TOML or a field is missing or malformed (the message
        names the file and the field).
    """
    if path is None:
        return _packaged()
    p = Path(path)
    from langboot._io import read_input_text

    text = read_input_text(p, what="paper file")
    return _read(p, text)
