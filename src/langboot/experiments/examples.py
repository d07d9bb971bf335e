"""The paper's two example tables (docs/method.md#examples), computed with the core inference.

(Rendered by :mod:`langboot.report.tables`.)

Table IV (action-object selection): for each verbal input and each object on the
table, the best action and p(a, F_o | W_s), normalised over every action and feature
configuration (not over the objects on the table); the global best pair is marked.
Table V (ASR rescoring): per object and hypothesis, the product of word probabilities
p(w | X_o), then the score of each hypothesis; the winner is marked.

:func:`example_tables` returns an :class:`ExampleTables` (its JSON is that of
``langboot tables --json``; :meth:`ExampleTables.table4_frame` and
:meth:`~ExampleTables.table5_frame` are the pandas views the renderers use).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from langboot.bn.model import WordAffordanceModel
from langboot.tasks import ObjectProbability, TableObject, action_object_table, rescore

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "DASH_BELOW", "PAPER_INPUTS", "PAPER_NBEST", "PAPER_OBJECTS", "BestAction", "ExampleTables",
    "ObjectProbability", "RescoringRow", "RescoringTable", "SelectionEntry", "example_tables", "table4",
    "table5",
]

#: Objects of Tables IV and V, as "color size shape" (docs/method.md#examples).
PAPER_OBJECTS: tuple[str, ...] = (
    "green1 big circle", "yellow medium circle", "green2 small box",
    "blue medium box", "blue big box", "green2 small circle",
)
#: Verbal inputs of Table IV.
PAPER_INPUTS: tuple[str, ...] = (
    "small grasped", "moving green", "ball sliding", "big rolling",
    "has rising", "sliding small", "rises yellow",
)
#: N-best list of Table V: (words, recognizer probability).
PAPER_NBEST: tuple[tuple[str, float], ...] = (
    ("tapping small sliding", 0.100), ("tapping box slides", 0.070), ("tapped ball rolls", 0.010),
)
#: Probabilities below this are shown as a dash: the paper's Table IV dashes
#: "probabilities that are below the two-digit precision shown", i.e. those that would
#: print as 0.00 (0.0079 prints as 0.01, as in the paper).
DASH_BELOW = 0.005


@dataclass(frozen=True)
class BestAction:
    """A cell of Table IV: the most probable action on one object, and p(a, F_o | W_s).

    (Not :class:`langboot.tasks.ActionChoice`, one ranked pair of an instruction's
    answer: this is the table's printed summary of an object's column.)
    """

    object: str
    action: str
    p: float


@dataclass(frozen=True)
class SelectionEntry:
    """One verbal input of Table IV: each object's best action and the best pair overall."""

    input: str
    rows: tuple[BestAction, ...]
    best: BestAction | None  # None: every pair has probability 0 (impossible in this context)

    def is_best(self, row: BestAction) -> bool:
        """Whether ``row`` is the best (object, action) pair of this input."""
        return self.best is not None and (row.object, row.action) == (self.best.object, self.best.action)


@dataclass(frozen=True)
class RescoringRow:
    """A row of Table V: a hypothesis' words, p(W), prod_w p(w | X_o) per object, and its
    score (eq. 3): the printed part of a :class:`langboot.tasks.ScoredHypothesis`."""

    words: str
    asr_p: float
    per_object: tuple[ObjectProbability, ...]
    score: float


@dataclass(frozen=True)
class RescoringTable:
    """Table V for one network: each hypothesis rescored, and the winner (``None`` when every score is 0)."""
    hypotheses: tuple[RescoringRow, ...]
    best: str | None  # the winner's words; None when every score is 0


@dataclass(frozen=True)
class ExampleTables:
    """Tables IV and V for each network (by training set name)."""

    table4: Mapping[str, tuple[SelectionEntry, ...]]
    table5: Mapping[str, RescoringTable]

    def table4_frame(self, name: str) -> pd.DataFrame:
        """Objects as rows, inputs as columns; cells ``"tap 0.35"`` (a dash below :data:`DASH_BELOW`).

        The frame's ``attrs["best"]`` holds the (object, input) cells of the best pairs.
        """
        import pandas as pd

        entries = self.table4[name]
        objects = [r.object for r in entries[0].rows] if entries else []
        cells = {e.input: ["-" if r.p < DASH_BELOW else f"{r.action} {r.p:.2f}" for r in e.rows] for e in entries}
        frame = pd.DataFrame(cells, index=pd.Index(objects, name="object"))
        frame.attrs["best"] = [(r.object, e.input) for e in entries for r in e.rows if e.is_best(r)]
        return frame

    def table5_frame(self, name: str) -> pd.DataFrame:
        """Hypotheses as rows; columns p(W), one per object, score. ``attrs["best"]``: the winner."""
        import pandas as pd

        t = self.table5[name]
        rows = {h.words: {"p(W)": h.asr_p, **{o.object: o.p for o in h.per_object}, "score": h.score}
                for h in t.hypotheses}
        frame = pd.DataFrame.from_dict(rows, orient="index")
        frame.index.name = "hypothesis"
        frame.attrs["best"] = t.best
        return frame


def table4(
    model: WordAffordanceModel,
    objects: Sequence[str | TableObject] = PAPER_OBJECTS,
    inputs: Sequence[str] = PAPER_INPUTS,
) -> tuple[SelectionEntry, ...]:
    """Action-object selection for each verbal input (paper Table IV, eq. 2).

    Returns
    -------
    tuple of SelectionEntry
        Per input: one row per object (its most probable action; ties go to the first
        action in schema order) and the most probable (object, action) pair over the
        table, or ``None`` when every pair has probability 0.
    """
    objs = [o if isinstance(o, TableObject) else TableObject.parse(o, model.schema_) for o in objects]
    if not objs:
        raise ValueError("Table IV needs at least one object")
    probs, _ = action_object_table(model, objs, list(inputs))  # (n_inputs, n_objects, n_actions)
    actions = model.schema_["Action"].values
    out = []
    for i, text in enumerate(inputs):
        P = probs[i]
        rows = tuple(BestAction(str(obj), actions[int(np.argmax(P[o]))], float(P[o].max()))
                     for o, obj in enumerate(objs))
        flat = int(np.argmax(P))  # first maximum in (object, action) order
        o, a = divmod(flat, P.shape[1])
        best = BestAction(str(objs[o]), actions[a], float(P[o, a])) if P[o, a] > 0 else None
        out.append(SelectionEntry(text, rows, best))
    return tuple(out)


def table5(
    model: WordAffordanceModel,
    objects: Sequence[str | TableObject] = PAPER_OBJECTS,
    nbest: Sequence[tuple[str, float]] = PAPER_NBEST,
) -> RescoringTable:
    """N-best rescoring with the objects in context (paper Table V, eq. 3).

    Returns
    -------
    RescoringTable
    """
    result = rescore(model, list(objects), list(nbest))
    best = result.best
    return RescoringTable(
        tuple(
            RescoringRow(h.text, h.asr_p, h.object_probabilities, float(h.score))
            for h in result.hypotheses
        ),
        None if best is None else best.hypothesis.text,
    )


def example_tables(
    models: Mapping[str, WordAffordanceModel],
    *,
    objects: Sequence[str] = PAPER_OBJECTS,
    inputs: Sequence[str] = PAPER_INPUTS,
    nbest: Sequence[tuple[str, float]] = PAPER_NBEST,
) -> ExampleTables:
    """Both tables for each model (e.g. ``{"labeled": m1, "recognized": m2}``).

    Returns
    -------
    ExampleTables
    """
    return ExampleTables(
        {name: table4(m, objects, inputs) for name, m in models.items()},
        {name: table5(m, objects, nbest) for name, m in models.items()},
    )
