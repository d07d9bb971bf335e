"""What the three benchmarked pipelines share: inputs, METHOD constraints, scoring.

The reference pipelines (pgmpy, pyAgrum) get the same in-memory inputs as langboot:
the 1270 labeled examples (as a pandas DataFrame of value labels, the natural input of
both libraries) and the 53 instructions with their judged-compatible sets. Reading the
files is not timed for anyone. Value ``-`` (word absent) is called ``absent`` here, as
in langboot's BIF export.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DATA = REPO.parent / "shared" / "AffordancesAndSpeech" / "bayesian_net"

# METHOD section 3: chosen by the robot or the experimenter, never given parents.
NON_STOCHASTIC = ("Action", "Color", "Shape", "Size")
# METHOD section 7: the posterior is over these four nodes, in this order.
QUERY = ("Action", "Color", "Shape", "Size")
MAX_FAN_IN = 10


def label(value: str) -> str:
    return "absent" if value == "-" else value


@dataclass(frozen=True, eq=False)
class Inputs:
    """Training data and instructions, in forms every pipeline can take.

    Attributes
    ----------
    names : node names in METHOD order (8 affordance nodes, then the 49 words)
    affordances, words : the two kinds of nodes
    values : node -> value labels, in schema order
    frame : DataFrame of shape (1270, 57), value labels
    instruction_words : per instruction, the vocabulary words it contains (bag, in order)
    compatible : bool ndarray of shape (53, 3, 4, 2, 3), the compatible set C of METHOD §7
    dataset, instructions : the same, as langboot objects
    """

    names: tuple[str, ...]
    affordances: tuple[str, ...]
    words: tuple[str, ...]
    values: dict[str, tuple[str, ...]]
    frame: pd.DataFrame
    instruction_words: tuple[tuple[str, ...], ...]
    compatible: np.ndarray
    dataset: object
    instructions: object

    def candidates(self, with_affordances: bool) -> tuple[dict[str, tuple[str, ...]], dict[str, int]]:
        """Candidate parents (in K2 order) and fan-in limit of every node, METHOD §3."""
        cands: dict[str, tuple[str, ...]] = {}
        fan: dict[str, int] = {}
        for i, a in enumerate(self.affordances):
            if with_affordances and a not in NON_STOCHASTIC:
                cands[a] = self.affordances[:i]
                fan[a] = MAX_FAN_IN
        for w in self.words:
            cands[w] = self.affordances
            fan[w] = MAX_FAN_IN if with_affordances else 1
        return cands, fan


def load_inputs(data_dir: str | Path = DEFAULT_DATA) -> Inputs:
    from langboot.data import read_corpus

    corpus = read_corpus(data_dir)
    ds = corpus.labeled
    schema = ds.schema
    values = {v.name: tuple(label(x) for x in v.values) for v in schema}
    frame = pd.DataFrame(
        {v.name: np.asarray(values[v.name], dtype=object)[ds.data[:, k]] for k, v in enumerate(schema)}
    )
    vocab = set(schema.word_names)
    ins = corpus.instructions
    words = tuple(
        tuple(dict.fromkeys(t for t in text.lower().split() if t in vocab)) for text in ins.texts
    )
    # Compatible set C: a value is compatible when more than half of the judges said so.
    comp = ins.votes > ins.n_judges / 2
    per_node = []
    for node in QUERY:
        m = np.zeros((len(ins.texts), len(values[node])), dtype=bool)
        for j, (n, value) in enumerate(ins.columns):
            if n == node:
                m[:, values[node].index(label(value))] = comp[:, j]
        per_node.append(m)
    c = np.einsum("ia,ib,ic,id->iabcd", *per_node).astype(bool)
    return Inputs(
        names=schema.names,
        affordances=schema.affordance_names,
        words=schema.word_names,
        values=values,
        frame=frame,
        instruction_words=words,
        compatible=c,
        dataset=ds,
        instructions=ins,
    )


def accuracies(posteriors: np.ndarray, compatible: np.ndarray) -> tuple[float, float]:
    """Soft and hard prediction accuracy (METHOD §7); an all-zero posterior picks cell 0."""
    B = posteriors.shape[0]
    p = posteriors.reshape(B, -1)
    c = compatible.reshape(B, -1)
    soft = float((p * c).sum(axis=1).mean())
    hard = float(c[np.arange(B), p.argmax(axis=1)].mean())
    return soft, hard


@dataclass
class Result:
    """What a pipeline produced: structure, posteriors of the 53 instructions, scores."""

    structure: dict[str, tuple[str, ...]]
    posteriors: np.ndarray
    soft: float
    hard: float
    seconds: dict[str, float] = field(default_factory=dict)
    cpu_seconds: dict[str, float] = field(default_factory=dict)


class Stopwatch:
    """Accumulates wall-clock and CPU time (this process) per named phase."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.cpu_seconds: dict[str, float] = {}
        self._t = time.perf_counter()
        self._c = time.process_time()

    def lap(self, name: str) -> None:
        now, cnow = time.perf_counter(), time.process_time()
        self.seconds[name] = self.seconds.get(name, 0.0) + now - self._t
        self.cpu_seconds[name] = self.cpu_seconds.get(name, 0.0) + cnow - self._c
        self._t, self._c = now, cnow


def canonical(structure: dict[str, tuple[str, ...]] | object, names: tuple[str, ...]) -> dict[str, tuple[str, ...]]:
    """``{node: parents sorted by node order}`` for every node."""
    rank = {n: i for i, n in enumerate(names)}
    fam = dict(structure)  # type: ignore[call-overload]
    return {n: tuple(sorted(fam.get(n, ()), key=rank.__getitem__)) for n in names}


Pipeline = Callable[[Inputs, bool], Result]
