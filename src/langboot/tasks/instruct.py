"""Instruction following in context (paper eq. 2, docs/method.md#eq2)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from langboot.bn.model import WordAffordanceModel
from langboot.tasks.objects import TableObject


@dataclass(frozen=True)
class ActionChoice:
    """One (action, object) pair with p(a, F_o | W_s)."""

    action: str
    object: TableObject
    object_index: int
    probability: float


@dataclass(frozen=True)
class InstructionResult:
    """Ranked (action, object) pairs for one verbal instruction.

    ``impossible`` is true when every pair on the table has probability 0, either
    because the words are inconsistent with the model (``inconsistent``: the evidence has
    probability 0) or because no object on the table fits them; and when no word of the
    instruction is in the vocabulary (``choices`` is then empty).
    """

    words: tuple[str, ...]
    out_of_vocabulary: tuple[str, ...]
    choices: tuple[ActionChoice, ...]
    evidence_probability: float

    @property
    def inconsistent(self) -> bool:
        """Whether the words themselves have probability 0 under the model (whatever is on the table)."""
        return self.evidence_probability == 0

    @property
    def impossible(self) -> bool:
        """Whether no (action, object) pair on the table has a positive probability."""
        return not self.choices or self.choices[0].probability == 0

    @property
    def best(self) -> ActionChoice | None:
        """The most probable pair, or ``None`` when the request is impossible."""
        return None if self.impossible else self.choices[0]

    def k_best(self, k: int) -> tuple[ActionChoice, ...]:
        """The ``k`` most probable pairs with a positive probability (fewer if there are not ``k``)."""
        return tuple(c for c in self.choices[:k] if c.probability > 0)

    def to_dict(self) -> dict:
        """JSON-ready fields: words, out-of-vocabulary words, verdicts and the ranked choices."""
        return {
            "words": list(self.words),
            "out_of_vocabulary": list(self.out_of_vocabulary),
            "impossible": self.impossible,
            "inconsistent": self.inconsistent,
            "evidence_probability": self.evidence_probability,
            "choices": [
                {"action": c.action, "object": str(c.object), "object_index": c.object_index, "p": c.probability}
                for c in self.choices
            ],
        }


def action_object_table(
    model: WordAffordanceModel,
    objects: Sequence[TableObject],
    utterances: Sequence[str | Sequence[str]],
) -> tuple[np.ndarray, np.ndarray]:
    """p(a, F_o | W_s) for every utterance, object and action, in one batched query.

    The posterior is normalised over all actions and all feature configurations, not
    over the objects on the table (docs/method.md#eq2).

    Returns
    -------
    probs : ndarray of shape (n_utterances, n_objects, n_actions)
    evidence_probability : ndarray of shape (n_utterances,)
    """
    schema = model.schema_
    feats = [n for n, _ in objects[0].features] if objects else []
    post = model.posterior_batch(("Action",) + tuple(feats), utterances)
    P = post.probabilities
    idx = tuple(np.array([schema.encode(n, o.value(n)) for o in objects], dtype=np.int64) for n in feats)
    # P[:, :, f1, f2, f3] gathered per object -> (B, n_actions, n_objects)
    sel = P[(slice(None), slice(None)) + idx]
    return np.moveaxis(sel, -1, 1), post.evidence_probability


def follow_instruction(
    model: WordAffordanceModel,
    objects: Sequence[TableObject | str],
    instruction: str | Sequence[str],
) -> InstructionResult:
    """Rank every (action, object) pair on the table for a verbal instruction.

    Parameters
    ----------
    model : WordAffordanceModel
    objects : sequence of TableObject or str
        The objects on the table (strings like ``"green2 small box"``).
    instruction : str or sequence of words

    Raises
    ------
    ValueError
        If there are no objects or the instruction has no words at all.
    """
    objs = [o if isinstance(o, TableObject) else TableObject.parse(o, model.schema_) for o in objects]
    if not objs:
        raise ValueError("there are no objects on the table: give at least one object")
    ev = model.words(instruction)
    if not ev.words and not ev.out_of_vocabulary:
        raise ValueError("the instruction is empty: say what to do, e.g. 'grasp the ball'")
    if not ev.words:
        # Nothing the model knows was said: no evidence to act on.
        return InstructionResult(ev.words, ev.out_of_vocabulary, (), 1.0)
    probs, z = action_object_table(model, objs, [ev.words])
    actions = model.schema_["Action"].values
    choices = [
        ActionChoice(actions[a], objs[o], o, float(probs[0, o, a]))
        for o in range(len(objs))
        for a in range(len(actions))
    ]
    # Stable sort: ties keep table order (object, then action in schema order).
    choices.sort(key=lambda c: -c.probability)
    return InstructionResult(ev.words, ev.out_of_vocabulary, tuple(choices), float(z[0]))
