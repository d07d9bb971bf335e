"""The Bayesian Interchange Format (BIF 0.15): export for pgmpy and pyAgrum, and import.

**Unseen parent configurations as constraint nodes.** With maximum-likelihood word CPTs
(the paper's, docs/method.md#zero-rows) a parent configuration never seen in training has an
all-zero CPT row: the joint is 0 there, whatever the word's value. Such a network is
not a Bayesian network in the strict sense (pgmpy's ``check_model`` refuses it, and
engines that prune unobserved leaves give other answers). The export therefore writes,
for every node ``X`` with all-zero rows:

- ``X``'s CPT with those rows replaced by the uniform distribution (any normalised row
  would do: see below), and
- a binary *constraint node* ``seen_X`` with the same parents and the deterministic
  CPT ``P(seen_X = seen | u) = 1`` if row ``u`` of ``X`` was non-zero, ``0`` otherwise.

Observing ``seen_X = seen`` multiplies the joint by the indicator of the seen rows, so
for every configuration ``x``::

    P'(x) * prod_X 1[seen_X = seen | pa_X(x)]  =  P(x)       (langboot's joint)

and every posterior given any evidence ``e`` *and the constraint evidence* equals
langboot's (whose rows were zero exactly where the indicator is). The exported
network is a proper Bayesian network (every row sums to 1): ``check_model()`` passes,
and pruning barren nodes is again exact (an unobserved word is a leaf whose rows sum
to 1). **The evidence to set in every query** is ``{seen_X: "seen"}`` for every
constraint node: :func:`bif_evidence` returns it, and the file lists it in a comment
and in the network's ``langboot_evidence`` property. Evidence of probability 0 under
langboot (``Posterior.impossible``) has probability 0 there too.

Names are written as BIF identifiers (letters, digits, ``_``); the absent value ``-``
of word nodes is written ``absent``. Each variable carries ``property kind = ...``
(``affordance``, ``word`` or ``constraint``), so :func:`read_bif` restores the schema;
files from other tools (pgmpy, pyAgrum, the BIF repositories) are read too. Without
kind properties (pgmpy's and pyAgrum's writers drop them), a node whose values are
``absent, <its name>`` is a word, a node shaped like a constraint node (``seen_X``,
values ``seen, unseen``, X's parents, a 0/1 CPT) is folded back into X, and every other
node is an affordance node.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from langboot import limits
from langboot._frozen import FrozenMapping
from langboot._io import write_text_atomic
from langboot.bn.network import BayesNet
from langboot.bn.structure import Structure
from langboot.data.schema import ABSENT, Schema, Variable
from langboot.data.vocabulary import word_name_problem
from langboot.errors import DataFormatError

_SAFE = re.compile(r"[^A-Za-z0-9_]")
#: Values of a constraint node; ``seen`` is the evidence to set.
CONSTRAINT_VALUES = ("seen", "unseen")
CONSTRAINT_PREFIX = "seen_"
BIF_ABSENT = "absent"


def _ident(name: str) -> str:
    """BIF identifiers: letters, digits and underscores; ``-`` (absent word) -> ``absent``."""
    if name == ABSENT:
        return BIF_ABSENT
    s = _SAFE.sub("_", name)
    return s if s and not s[0].isdigit() else f"v_{s}"


def _unique(names, what: str) -> list[str]:
    out = [_ident(n) for n in names]
    if len(set(out)) != len(out):
        clash = next(o for o in out if out.count(o) > 1)
        raise ValueError(f"two {what} are written as the same BIF identifier {clash!r}; rename one")
    return out


def _network(model_or_net: Any) -> BayesNet:
    """The network of a :class:`BayesNet` or a fitted ``WordAffordanceModel``."""
    net = getattr(model_or_net, "network_", model_or_net)
    if not isinstance(net, BayesNet):
        raise ValueError(
            f"the BIF export needs a BayesNet or a fitted WordAffordanceModel; got {type(model_or_net).__name__}"
        )
    return net


def _zero_rows(net: BayesNet) -> dict[str, np.ndarray]:
    """Node -> boolean array over its parent configurations: the row is all zeros."""
    out = {}
    for node, _ in net.structure:
        zero = net.cpts[node].sum(axis=-1) == 0
        if np.any(zero):
            out[node] = np.asarray(zero)
    return out


def constraint_nodes(model_or_net: Any) -> dict[str, str]:
    """Constraint node -> the node whose unseen rows it marks, as :func:`to_bif` writes them."""
    net = _network(model_or_net)
    taken = set(_unique(net.schema.names, "nodes"))
    out = {}
    for node in _zero_rows(net):
        name = CONSTRAINT_PREFIX + _ident(node)
        while name in taken:
            name += "_"
        taken.add(name)
        out[name] = node
    return out


def bif_evidence(model_or_net: Any) -> dict[str, str]:
    """The evidence to add to every query of the exported network: ``{seen_X: "seen"}``."""
    return {c: CONSTRAINT_VALUES[0] for c in constraint_nodes(model_or_net)}


def _num(x: float) -> str:
    return repr(float(x))  # shortest repr: parses back to the same double


def to_bif(model_or_net: Any, name: str = "langboot", *, properties: Mapping[str, str] | None = None) -> str:
    """BIF text of the network of a :class:`BayesNet` or a fitted ``WordAffordanceModel`` (module docstring).

    ``properties`` are written as network properties (``property key = value ;``). For
    a fitted model they default to its settings as ``langboot_*`` properties
    (:func:`langboot.bn.persistence.bif_properties`), so that
    ``WordAffordanceModel.from_bif`` restores them.
    """
    net = _network(model_or_net)
    if properties is None and net is not model_or_net:
        from langboot.bn.persistence import bif_properties

        properties = bif_properties(model_or_net)
    props = dict(properties or {})
    schema = net.schema
    ids = dict(zip(schema.names, _unique(schema.names, "nodes"), strict=True))
    for v in schema:
        _unique(v.values, f"values of node {v.name!r}")
    constraints = constraint_nodes(net)
    zero = _zero_rows(net)
    evidence = ", ".join(f"{c} = {CONSTRAINT_VALUES[0]}" for c in constraints)
    lines = [
        "// BIF 0.15, written by langboot.",
        "// Parent configurations never seen in training (all-zero CPT rows) are marked by the",
        "// constraint nodes seen_X (kind = constraint); their rows of X are written uniform.",
        "// To get langboot's posteriors, add this evidence to every query:",
        f"//   {evidence or '(none: this network has no unseen configurations)'}",
        f"network {_ident(name)} {{",
        "  property langboot_format = 1 ;",
        f"  property langboot_evidence = {' '.join(constraints) or 'none'} ;",
    ]
    lines += [f"  property {k} = {v} ;" for k, v in props.items()]
    lines.append("}")

    def variable(ident: str, values, kind: str, extra: tuple[str, ...] = ()) -> None:
        vals = ", ".join(values)
        lines.extend([f"variable {ident} {{", f"  type discrete [ {len(values)} ] {{ {vals} }};",
                      f"  property kind = {kind} ;", *extra, "}"])

    for v in schema:
        variable(ids[v.name], [_ident(x) for x in v.values], v.kind)
    for c, node in constraints.items():
        variable(c, CONSTRAINT_VALUES, "constraint", (f"  property constrains = {ids[node]} ;",))

    def probability(ident: str, parents: tuple[str, ...], table: np.ndarray) -> None:
        if not parents:
            lines.extend([f"probability ( {ident} ) {{", "  table " + ", ".join(map(_num, table)) + ";", "}"])
            return
        lines.append(f"probability ( {ident} | {', '.join(ids[p] for p in parents)} ) {{")
        pvals = [schema[p].values for p in parents]
        for combo in itertools.product(*(range(len(v)) for v in pvals)):
            labels = ", ".join(_ident(pvals[k][i]) for k, i in enumerate(combo))
            lines.append(f"  ({labels}) " + ", ".join(map(_num, table[combo])) + ";")
        lines.append("}")

    for node, ps in net.structure:
        cpt = np.array(net.cpts[node])
        if node in zero:
            cpt[zero[node]] = 1.0 / cpt.shape[-1]
        probability(ids[node], ps, cpt)
    for c, node in constraints.items():
        seen = (~zero[node]).astype(np.float64)
        probability(c, net.structure.parents_of(node), np.stack([seen, 1.0 - seen], axis=-1))
    return "\n".join(lines) + "\n"


def write_bif(
    model_or_net: Any, path: str | Path, name: str = "langboot", *, properties: Mapping[str, str] | None = None,
) -> None:
    """Write the network of ``model_or_net`` as a BIF file (see :func:`to_bif`), atomically.

    Parameters
    ----------
    model_or_net : WordAffordanceModel or BayesNet
    path : path-like
    name : str
        The network's name in the file.
    properties : mapping of str to str, optional
        Network properties (a model's settings: :meth:`WordAffordanceModel.write_bif`).
    """
    write_text_atomic(path, to_bif(model_or_net, name, properties=properties))


# -- import ----------------------------------------------------------------------------


@dataclass(frozen=True)
class BifDocument:
    """A parsed BIF file: the network (constraint nodes folded back) and its properties.

    Attributes
    ----------
    network : BayesNet
        With all-zero rows where the file's constraint nodes mark unseen configurations.
    properties : mapping of str to str
        The network block's ``property key = value ;`` entries.
    """

    network: BayesNet
    properties: Mapping[str, str]


#: One token at a position: white space, a quoted name, a punctuation mark, a comment
#: opener, or a name (which may hold a ``/`` that does not open a comment).
_TOKEN = re.compile(r'\s+|"[^"\n]*"|[{}\[\]()|,;=]|/[/*]|(?:[^\s{}\[\]()|,;="/]|/(?![/*]))+')
#: Where a property's raw text may end or a comment start inside it.
_PROPERTY_STOP = re.compile(r"[;\n]|/[/*]")


def _short(text: str, n: int = 40) -> str:
    """``text`` for an error message: at most ``n`` characters (a 900-digit number is not repeated)."""
    return text if len(text) <= n else f"{text[:n]}... ({len(text)} characters)"


class _Tok(NamedTuple):
    text: str
    line: int


class _Parser:
    """A recursive-descent reader over a stream of tokens.

    The tokenizer is a generator that scans the text once, left to right (comments
    included: the end of a ``/*`` comment is looked up once, so a file of unclosed
    ``/*`` costs linear time), and the parser holds only the tokens it has peeked at:
    its memory is the text plus the tables, whatever the number of tokens.
    Every table is checked against ``max_table_size``, and the sum of all of them
    against ``max_model_cells``, before it is allocated.
    """

    def __init__(self, text: str, path: str | Path | None) -> None:
        self.path = path
        self.text = text
        self._stream = self._tokens()
        self._pending: list[_Tok] = []  # peeked or put back, the next one last
        self._line = 1  # line of the last token read
        self.cells = 0  # entries of the tables allocated so far

    def error(self, message: str, line: int | None = None) -> DataFormatError:
        if line is None:
            line = self._pending[-1].line if self._pending else self._line
        return DataFormatError(f"BIF: {message}", path=self.path, line=line)

    def _comment_end(self, pos: int, line: int) -> int:
        """The position after the comment that starts at ``pos`` (``//`` or ``/*``)."""
        text = self.text
        if text.startswith("//", pos):
            end = text.find("\n", pos)
            return len(text) if end < 0 else end
        end = text.find("*/", pos + 2)
        if end < 0:
            raise DataFormatError("BIF: unterminated /* comment (no closing */)", path=self.path, line=line)
        return end + 2

    def _tokens(self) -> Iterator[_Tok]:
        line, pos, text = 1, 0, self.text
        match = _TOKEN.match
        while pos < len(text):
            m = match(text, pos)
            if m is None:  # only an unterminated quote matches nothing
                raise DataFormatError('BIF: unterminated quoted name (no closing " on this line)',
                                      path=self.path, line=line)
            tok = m.group(0)
            if tok in ("//", "/*"):
                end = self._comment_end(pos, line)
                line += text.count("\n", pos, end)
                pos = end
                continue
            if tok == "property":  # raw text up to ';', comments blanked
                yield _Tok("property", line)
                start, raw, pos = line, [], m.end()
                while True:
                    stop = _PROPERTY_STOP.search(text, pos)
                    if stop is None:
                        raise DataFormatError("BIF: property without ';'", path=self.path, line=start)
                    raw.append(text[pos:stop.start()])
                    if stop.group(0) == ";":
                        pos = stop.start()  # the ';' comes next
                        break
                    if stop.group(0) == "\n":
                        raw.append("\n")
                        line += 1
                        pos = stop.end()
                        continue
                    end = self._comment_end(stop.start(), line)
                    line += text.count("\n", stop.start(), end)
                    raw.append(" ")
                    pos = end
                yield _Tok("".join(raw).strip(), start)
                continue
            if not tok.isspace():
                yield _Tok(tok[1:-1] if tok.startswith('"') else tok, line)
            else:
                line += tok.count("\n")
            pos = m.end()

    # -- token helpers
    def peek(self) -> str | None:
        if not self._pending:
            tok = next(self._stream, None)
            if tok is None:
                return None
            self._pending.append(tok)
        return self._pending[-1].text

    def next(self, what: str) -> _Tok:
        if self.peek() is None:
            raise self.error(f"unexpected end of file; expected {what}", line=self._line)
        tok = self._pending.pop()
        self._line = tok.line
        return tok

    def unread(self, tok: _Tok) -> None:
        """Put ``tok`` back: it is the next token again (errors point at it)."""
        self._pending.append(tok)

    def skip(self, text: str) -> None:
        """Read the next token if it is ``text``."""
        if self.peek() == text:
            self.next(repr(text))

    def expect(self, text: str) -> _Tok:
        tok = self.next(repr(text))
        if tok.text != text:
            self.unread(tok)
            raise self.error(f"expected {text!r}, got {_short(tok.text)!r}")
        return tok

    def name(self, what: str) -> _Tok:
        tok = self.next(what)
        if tok.text in ("{", "}", "[", "]", "(", ")", "|", ",", ";", "="):
            self.unread(tok)
            raise self.error(f"expected {what}, got {tok.text!r}")
        return tok

    def number(self) -> float:
        tok = self.next("a probability")
        try:
            x = float(tok.text)
        except ValueError:
            self.unread(tok)
            raise self.error(f"expected a probability, got {_short(tok.text)!r}") from None
        if not (np.isfinite(x) and 0.0 <= x <= 1.0):
            self.unread(tok)
            raise self.error(f"probabilities must lie in [0, 1]; got {_short(tok.text)}")
        return x

    def numbers(self) -> list[float]:
        out = []
        while self.peek() not in (";", None):
            out.append(self.number())
            self.skip(",")
        self.expect(";")
        return out

    def properties(self, out: dict[str, str]) -> None:
        while self.peek() == "property":
            line = self.next("property").line
            raw = self.next("a property").text
            key, eq, value = raw.partition("=")
            if not raw:
                raise self.error("empty property", line=line)
            key = key.strip() if eq else raw
            if key in out:
                raise self.error(f"property {_short(key)!r} is given twice", line=line)
            out[key] = value.strip() if eq else ""
            self.expect(";")

    # -- grammar
    def parse(self) -> tuple[dict, dict, dict]:
        net_props: dict[str, str] = {}
        variables: dict[str, tuple[tuple[str, ...], dict[str, str], int]] = {}
        tables: dict[str, tuple[tuple[str, ...], dict, int]] = {}
        seen_network = False
        while self.peek() is not None:
            kw = self.name("'network', 'variable' or 'probability'")
            if kw.text == "network":
                if seen_network:
                    raise self.error("a second network block", line=kw.line)
                seen_network = True
                self.name("the network name")
                self.expect("{")
                self.properties(net_props)
                self.expect("}")
            elif kw.text == "variable":
                self.variable(kw, variables)
            elif kw.text == "probability":
                self.probability(kw, variables, tables)
            else:
                self.unread(kw)
                raise self.error(f"expected 'network', 'variable' or 'probability', got {_short(kw.text)!r}")
        if not seen_network:
            raise self.error("no network block", line=1)
        if not variables:
            raise self.error("no variables", line=1)
        for v, (_, _, line) in variables.items():
            if v not in tables:
                raise self.error(f"variable {v!r} has no probability block", line=line)
        return net_props, variables, tables

    def variable(self, kw: _Tok, variables: dict) -> None:
        name = self.name("a variable name")
        if name.text in variables:
            raise self.error(f"variable {_short(name.text)!r} is declared twice", line=name.line)
        self.expect("{")
        props: dict[str, str] = {}
        self.properties(props)
        t = self.name("'type'")
        if t.text != "type":
            self.unread(t)
            raise self.error(f"expected 'type', got {_short(t.text)!r}")
        d = self.name("'discrete'")
        if d.text != "discrete":
            self.unread(d)
            raise self.error("only discrete variables are supported")
        self.expect("[")
        n_tok = self.name("the number of values")
        self.expect("]")
        self.expect("{")
        values: list[str] = []
        while self.peek() != "}":
            values.append(self.name("a value name").text)
            limits.check("max_cardinality", len(values), f"variable {_short(name.text)!r} has too many values",
                         path=self.path)
            self.skip(",")
        self.expect("}")
        self.expect(";")
        self.properties(props)
        self.expect("}")
        declared = n_tok.text
        if not (declared.isascii() and declared.isdigit()) or len(declared) > 20 or int(declared) != len(values):
            raise self.error(f"variable {_short(name.text)!r} declares [{_short(n_tok.text)}] values but lists "
                             f"{len(values)}", line=n_tok.line)
        limits.check("max_nodes", len(variables) + 1, "number of BIF variables", path=self.path)
        if len(set(values)) != len(values) or len(values) < 2:
            raise self.error(f"variable {_short(name.text)!r} needs at least 2 distinct values; got "
                             f"{_short(str(values))}",
                             line=n_tok.line)
        variables[name.text] = (tuple(values), props, name.line)

    def probability(self, kw: _Tok, variables: dict, tables: dict) -> None:
        self.expect("(")
        node = self.name("a variable name")
        parents: list[_Tok] = []
        if self.peek() == "|":
            self.next("'|'")
            while self.peek() != ")":
                parents.append(self.name("a parent name"))
                self.skip(",")
        self.expect(")")
        for tok in (node, *parents):
            if tok.text not in variables:
                raise self.error(f"probability of an undeclared variable {_short(tok.text)!r}", line=tok.line)
        if node.text in tables:
            raise self.error(f"second probability block for {node.text!r}", line=node.line)
        pnames = tuple(p.text for p in parents)
        if len(set(pnames)) != len(pnames) or node.text in pnames:
            raise self.error(f"repeated parent in the probability block of {node.text!r}", line=node.line)
        self.expect("{")
        card = len(variables[node.text][0])
        pvals = [variables[p][0] for p in pnames]
        shape = tuple(len(v) for v in pvals) + (card,)
        size = math.prod(shape)
        limits.check("max_table_size", size, f"CPT of {node.text!r} (entries)", path=self.path)
        limits.check("max_model_cells", self.cells + size,
                     f"entries of all CPTs up to that of {node.text!r} (sum of the table sizes)", path=self.path)
        self.cells += size
        table = np.full(shape, np.nan)
        default = None
        self.properties({})
        while self.peek() != "}":
            tok = self.next("a table row")
            if tok.text == "table":
                if pnames:
                    raise self.error(
                        f"'table' in the probability block of {node.text!r}, which has parents: "
                        "write one row per parent configuration", line=tok.line)
                table[...] = self._row(node.text, card, tok.line)
            elif tok.text == "default":
                default = self._row(node.text, card, tok.line)
            elif tok.text == "(":
                combo: list[int] = []
                while self.peek() != ")":
                    v = self.name("a parent value")
                    k = len(combo)
                    if k >= len(pnames):
                        raise self.error(f"too many parent values for {node.text!r}", line=v.line)
                    if v.text not in pvals[k]:
                        raise self.error(f"unknown value {_short(v.text)!r} of parent {pnames[k]!r} (known: "
                                         f"{_short(', '.join(pvals[k]), 200)})", line=v.line)
                    combo.append(pvals[k].index(v.text))
                    self.skip(",")
                self.expect(")")
                if len(combo) != len(pnames):
                    raise self.error(f"row of {node.text!r} names {len(combo)} parent values, expected "
                                     f"{len(pnames)}", line=tok.line)
                table[tuple(combo)] = self._row(node.text, card, tok.line)
            else:
                self.unread(tok)
                raise self.error(f"expected '(', 'table' or 'default' in the probability block of "
                                 f"{node.text!r}, got {_short(tok.text)!r}")
            self.properties({})
        self.expect("}")
        missing = np.isnan(table[..., 0])
        if missing.any():
            if default is None:
                first = tuple(int(i) for i in np.argwhere(missing)[0])
                combo_names = ", ".join(pvals[k][i] for k, i in enumerate(first))
                raise self.error(f"the probability block of {node.text!r} has no row for ({combo_names}) "
                                 "and no default", line=node.line)
            table[missing] = default
        sums = table.sum(axis=-1)
        bad = ~((np.abs(sums - 1) <= 1e-6) | (sums == 0))
        if bad.any():
            first = tuple(int(i) for i in np.argwhere(bad)[0])
            combo_names = ", ".join(pvals[k][i] for k, i in enumerate(first))
            raise self.error(f"a row of {node.text!r} ({combo_names or 'its table'}) sums to "
                             f"{sums[first]:.6g}, not 1", line=node.line)
        # Files written in single precision (pyAgrum's) have rows off by ~1e-7: renormalise
        # those; rows within 1e-9 of 1 (langboot's, pgmpy's) are kept bit for bit.
        off = (np.abs(sums - 1) > 1e-9) & (sums > 0)
        table[off] /= sums[off][..., None]
        tables[node.text] = (pnames, table, node.line)

    def _row(self, node: str, card: int, line: int) -> np.ndarray:
        row = self.numbers()
        if len(row) != card:
            raise self.error(f"a row of {node!r} has {len(row)} probabilities, expected {card}", line=line)
        return np.array(row)


def _looks_like_constraint(name: str, values: tuple[str, ...], variables: dict, tables: dict) -> str | None:
    """The node that ``name`` marks if it has the shape of an exported constraint node."""
    if not name.startswith(CONSTRAINT_PREFIX) or values != CONSTRAINT_VALUES:
        return None
    target = name[len(CONSTRAINT_PREFIX):]
    while target not in variables and target.endswith("_"):  # see constraint_nodes: clashes get "_"
        target = target[:-1]
    if target not in variables or target == name or tables[name][0] != tables[target][0]:
        return None
    seen = tables[name][1][..., 0]
    return target if bool(np.all((seen == 0) | (seen == 1))) else None


def parse_bif(text: str, path: str | Path | None = None) -> BifDocument:
    """Parse BIF text (see the module docstring); ``path`` only names the file in errors.

    Raises
    ------
    DataFormatError
        With the file and line of the first problem.
    """
    p = _Parser(text, path)
    net_props, variables, tables = p.parse()
    # Constraint node -> the node it marks: by their kind property, or (tools that drop
    # properties, such as pgmpy's and pyAgrum's writers) by their shape: named seen_X,
    # values { seen, unseen }, X's parents, a deterministic CPT.
    constraints: dict[str, str | None] = {}
    for v, (values, props, _) in variables.items():
        if props.get("kind") == "constraint":
            constraints[v] = props.get("constrains")
        elif "kind" not in props and (target := _looks_like_constraint(v, values, variables, tables)):
            constraints[v] = target
    nodes = [v for v in variables if v not in constraints]

    def err(message: str, line: int) -> DataFormatError:
        return DataFormatError(f"BIF: {message}", path=path, line=line)

    vars_out = []
    for v in nodes:
        values, props, line = variables[v]
        kind = props.get("kind")
        if kind is None:
            kind = "word" if values == (BIF_ABSENT, v) else "affordance"
        if kind not in ("affordance", "word"):
            raise err(f"variable {v!r} has unknown kind {kind!r} (known: affordance, word, constraint)", line)
        if kind == "word":
            if values != (BIF_ABSENT, v):
                raise err(f"word variable {v!r} must have the values {{ {BIF_ABSENT}, {v} }}; got {values}", line)
            if (problem := word_name_problem(v)) is not None:
                raise err(problem, line)
            vars_out.append(Variable.word(v))
        else:
            vars_out.append(Variable(v, "affordance", values))
    # langboot's order: affordance nodes, then words (each in file order)
    vars_out.sort(key=lambda var: var.kind == "word")
    schema = Schema(tuple(vars_out))
    # The same size limits as a model file's (BayesNet.from_dict): a network read here
    # can be saved and loaded again.
    limits.check_schema({v.name: v.cardinality for v in schema}, list(schema.affordance_names), path=path)
    cpts = {v: tables[v][1] for v in nodes}
    parents = {v: tables[v][0] for v in nodes}
    for c, target in constraints.items():
        values, props, line = variables[c]
        if target not in cpts:
            raise err(f"constraint node {c!r} must name the node it constrains (property constrains = X)", line)
        pnames, table, tline = tables[c]
        if values != CONSTRAINT_VALUES or pnames != parents[target]:
            raise err(f"constraint node {c!r} must have the values {{ seen, unseen }} and the parents of "
                      f"{target!r} {parents[target]}", line)
        seen = table[..., 0]
        if not np.all((seen == 0) | (seen == 1)):
            raise err(f"constraint node {c!r} must be deterministic (rows 1, 0 or 0, 1)", tline)
        cpts[target] = np.where((seen == 1)[..., None], cpts[target], 0.0)
    for v in nodes:
        for p in parents[v]:
            if p in constraints:
                raise err(f"a constraint node ({p!r}) cannot be a parent of {v!r}", tables[v][2])
    try:
        structure = Structure(tuple((v.name, parents[v.name]) for v in schema))
        net = BayesNet(schema, structure, cpts)
    except ValueError as exc:
        raise DataFormatError(f"BIF: {exc}", path=path) from None
    return BifDocument(net, FrozenMapping(net_props))


def langboot_settings(doc: BifDocument, path: str | Path | None = None) -> tuple[dict[str, Any], int, bool]:
    """The model settings that :func:`to_bif` writes as ``langboot_*`` network properties, checked.

    Parameters
    ----------
    doc : BifDocument
        A parsed file (:func:`read_bif`); a file from another tool has no such
        properties and gets ``({}, 0, False)``.
    path : path-like, optional
        Names the file in errors.

    Returns
    -------
    params : dict
        Keyword arguments of ``WordAffordanceModel`` (still to be validated by it).
    n_examples : int
        ``langboot_n_examples``: a non-negative integer.
    word_confidences : bool
        ``langboot_word_confidences``: ``True`` or ``False``.

    Raises
    ------
    DataFormatError
        For a network without affordance nodes, a value of the wrong kind (shortened in the message), or a
        ``langboot_non_stochastic`` node that is not a parentless affordance node of the
        network. (The constructor's default names the paper's nodes and holds for any
        network: those may be absent.)
    """
    from langboot.data.schema import NON_STOCHASTIC_NODES

    props = {k[len("langboot_"):]: v for k, v in doc.properties.items() if k.startswith("langboot_")}
    if not doc.network.schema.affordance_names:  # as fit refuses such data
        raise DataFormatError("BIF: the network has no affordance nodes, only words: a model needs some", path=path)

    def bad(key: str, want: str) -> DataFormatError:
        return DataFormatError(f"BIF: invalid langboot property langboot_{key}: must be {want}; got "
                               f"{_short(props[key])!r}", path=path)

    def boolean(key: str) -> bool:
        if props[key] not in ("True", "False"):
            raise bad(key, "True or False")
        return props[key] == "True"

    def natural(key: str) -> int:
        text = props[key]
        if not (text.isascii() and text.isdigit()) or len(text) > 20:
            raise bad(key, "a non-negative integer")
        return int(text)

    params: dict[str, Any] = {}
    if "with_affordances" in props:
        params["with_affordances"] = boolean("with_affordances")
    for key in ("score", "affordance_prior", "word_prior"):
        if key in props:
            params[key] = props[key]
    if "max_fan_in" in props:
        params["max_fan_in"] = natural("max_fan_in")
    if "ess" in props:
        try:
            params["ess"] = float(props["ess"])
        except ValueError:
            raise bad("ess", "a number") from None
    if "non_stochastic" in props:
        names = tuple(props["non_stochastic"].split())
        net = doc.network
        for n in names:
            if n in net.schema.names:
                if net.schema[n].kind != "affordance" or net.structure.parents_of(n):
                    raise DataFormatError(f"BIF: invalid langboot property (langboot_non_stochastic names "
                                          f"{_short(n)!r}, which is not a parentless affordance node)", path=path)
            elif n not in NON_STOCHASTIC_NODES:
                raise DataFormatError(f"BIF: invalid langboot property (langboot_non_stochastic names "
                                      f"{_short(n)!r}, which is not a node of the network)", path=path)
        params["non_stochastic"] = names
    n_examples = natural("n_examples") if "n_examples" in props else 0
    on_confidences = boolean("word_confidences") if "word_confidences" in props else False
    return params, n_examples, on_confidences


def read_bif(path: str | Path) -> BifDocument:
    """Read a BIF file (:func:`parse_bif`)."""
    from langboot._io import read_input_text

    path = Path(path)
    return parse_bif(read_input_text(path, what="BIF file", error=DataFormatError), path)
