"""The paper's two example tables (METHOD §6), computed with the core inference.

(Rendered by :mod:`langboot.report.tables`.)

Table IV (action-object selection): for each verbal input and each object on the
table, the best action and p(a, F_o | W_s), normalised over every action and feature
configuration (not over the objects on the table); the global best pair is marked.
Table V (ASR rescoring): per object and hypothesis, the product of word probabilities
p(w | X_o), then the score of each hypothesis; the winner is marked.

:func:`example_tables` returns plain data (the JSON of ``langboot tables --json``); the
``render_*`` functions turn it into text, Markdown, HTML and LaTeX.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from langboot.bn.model import WordAffordanceModel
from langboot.tasks import TableObject, action_object_table, rescore

__all__ = ["DASH_BELOW", "PAPER_INPUTS", "PAPER_NBEST", "PAPER_OBJECTS", "example_tables", "table4", "table5"]

#: Objects of Tables IV and V, as "color size shape" (METHOD §6).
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
#: Probabilities below this are shown as a dash (as in the paper's Table IV).
DASH_BELOW = 0.01


def table4(
    model: WordAffordanceModel,
    objects: Sequence[str | TableObject] = PAPER_OBJECTS,
    inputs: Sequence[str] = PAPER_INPUTS,
) -> list[dict]:
    """Action-object selection for each verbal input (paper Table IV, eq. 2).

    Returns
    -------
    list of dict
        Per input: ``{"input", "rows": [{"object", "action", "p"}], "best"}``, where
        ``rows`` has one entry per object (its most probable action; ties go to the
        first action in schema order) and ``best`` is the most probable (object, action)
        pair over the table, or ``None`` when every pair has probability 0.
    """
    objs = [o if isinstance(o, TableObject) else TableObject.parse(o, model.schema_) for o in objects]
    if not objs:
        raise ValueError("Table IV needs at least one object")
    probs, _ = action_object_table(model, objs, list(inputs))  # (n_inputs, n_objects, n_actions)
    actions = model.schema_["Action"].values
    out = []
    for i, text in enumerate(inputs):
        P = probs[i]
        rows = []
        for o, obj in enumerate(objs):
            a = int(np.argmax(P[o]))
            rows.append({"object": str(obj), "action": actions[a], "p": float(P[o, a])})
        flat = int(np.argmax(P))  # first maximum in (object, action) order
        o, a = divmod(flat, P.shape[1])
        best = {"object": str(objs[o]), "action": actions[a], "p": float(P[o, a])} if P[o, a] > 0 else None
        out.append({"input": text, "rows": rows, "best": best})
    return out


def table5(
    model: WordAffordanceModel,
    objects: Sequence[str | TableObject] = PAPER_OBJECTS,
    nbest: Sequence[tuple[str, float]] = PAPER_NBEST,
) -> dict:
    """N-best rescoring with the objects in context (paper Table V, eq. 3).

    Returns
    -------
    dict
        ``{"hypotheses": [{"words", "asr_p", "per_object": [{"object", "p"}], "score"}],
        "best"}`` with ``best`` the winning hypothesis' words, or ``None`` when every
        score is 0.
    """
    result = rescore(model, list(objects), list(nbest)).to_dict()
    return {
        "hypotheses": [
            {"words": h["words"], "asr_p": h["asr_p"], "per_object": h["per_object"], "score": h["score"]}
            for h in result["hypotheses"]
        ],
        "best": result["best"],
    }


def example_tables(
    models: Mapping[str, WordAffordanceModel],
    *,
    objects: Sequence[str] = PAPER_OBJECTS,
    inputs: Sequence[str] = PAPER_INPUTS,
    nbest: Sequence[tuple[str, float]] = PAPER_NBEST,
) -> dict:
    """Both tables for each model (e.g. ``{"labeled": m1, "recognized": m2}``).

    Returns
    -------
    dict
        ``{"table4": {name: [...]}, "table5": {name: {...}}}``: the JSON printed by
        ``langboot tables --json``.
    """
    return {
        "table4": {name: table4(m, objects, inputs) for name, m in models.items()},
        "table5": {name: table5(m, objects, nbest) for name, m in models.items()},
    }
