"""Instruction following in context (paper eq. 2, docs/method.md#eq2)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from langboot.bn.inference import Posterior
from langboot.bn.model import WordAffordanceModel, WordEvidence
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
    probability 0) or because no object on the table fits them; and when the instruction
    is refused before any inference (``refusal`` says why; ``choices`` is then empty).

    Attributes
    ----------
    words : tuple of str
        Vocabulary words given as hard evidence.
    out_of_vocabulary : tuple of str
        Tokens that are not vocabulary words (mapped onto the vocabulary or ignored).
    choices : tuple of ActionChoice
        Every (action, object) pair, best first.
    evidence_probability : float
        p(words) under the model (with the mapped families, p(words, at least one word
        of each family)).
    mapped : mapping str -> tuple of str
        Each form outside the vocabulary that the lexicon knows -> the vocabulary words
        it stood for (docs/language.md), e.g. ``{"tap": ("taps", "tapped", "tapping")}``.
    ignored : tuple of str
        Every token that gave no evidence (unknown words, function words such as "it").
    suggestions : mapping str -> tuple of str
        Each ignored token that is not a function word -> close matches ("did you mean").
    refusal : str or None
        Why the instruction was refused without inference: nothing known, or no word that
        names an action, an object or an effect.
    """

    words: tuple[str, ...]
    out_of_vocabulary: tuple[str, ...]
    choices: tuple[ActionChoice, ...]
    evidence_probability: float
    mapped: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType({}))
    ignored: tuple[str, ...] = ()
    suggestions: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType({}))
    refusal: str | None = None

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
        """JSON-ready fields: words (used, mapped, ignored, suggested), verdicts and the ranked choices."""
        return {
            "words": list(self.words),
            "out_of_vocabulary": list(self.out_of_vocabulary),
            "mapped": {k: list(v) for k, v in self.mapped.items()},
            "ignored": list(self.ignored),
            "suggestions": {k: list(v) for k, v in self.suggestions.items()},
            "refusal": self.refusal,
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
    feats = [n for n, _ in objects[0].features] if objects else []
    post = model.posterior_batch(("Action",) + tuple(feats), utterances)
    return _per_object(model, objects, feats, post), post.evidence_probability


def _per_object(model: WordAffordanceModel, objects: Sequence[TableObject], feats: Sequence[str],
                post: Posterior) -> np.ndarray:
    schema = model.schema_
    P = post.probabilities
    idx = tuple(np.array([schema.encode(n, o.value(n)) for o in objects], dtype=np.int64) for n in feats)
    # P[:, :, f1, f2, f3] gathered per object -> (B, n_actions, n_objects)
    sel = P[(slice(None), slice(None)) + idx]
    return np.moveaxis(sel, -1, 1)


def _refusal(ev: WordEvidence) -> str | None:
    """Why an instruction cannot be acted on whatever the model says, or None."""
    if not ev.words and not ev.groups:
        return ("no word of the instruction is in the model's vocabulary or stands for one of its words: "
                "there is nothing to act on")
    if not ev.has_content:
        return (f"no word of the instruction names an action, an object or an effect "
                f"(only {', '.join(repr(w) for w in ev.words)}): there is nothing to act on")
    return None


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
        Read by :meth:`WordAffordanceModel.words` (docs/language.md): forms outside the
        vocabulary that the lexicon knows stand for their family's words; every other
        word is listed in ``ignored``. An instruction with no word that names an
        action, an object or an effect is refused (``refusal``, docs/language.md#refusal), never ranked.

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
    refusal = _refusal(ev)
    if refusal is not None:
        # Nothing the model knows refers to the task: no evidence to act on.
        return InstructionResult(ev.words, ev.out_of_vocabulary, (), 1.0, ev.mapped, ev.ignored, ev.suggestions,
                                 refusal)
    if ev.groups:
        feats = [n for n, _ in objs[0].features]
        post = model.posterior_words(("Action",) + tuple(feats), ev)
        probs, z = _per_object(model, objs, feats, post), post.evidence_probability
    else:
        probs, z = action_object_table(model, objs, [ev.words])
    actions = model.schema_["Action"].values
    choices = [
        ActionChoice(actions[a], objs[o], o, float(probs[0, o, a]))
        for o in range(len(objs))
        for a in range(len(actions))
    ]
    # Stable sort: ties keep table order (object, then action in schema order).
    choices.sort(key=lambda c: -c.probability)
    return InstructionResult(ev.words, ev.out_of_vocabulary, tuple(choices), float(z[0]), ev.mapped, ev.ignored,
                             ev.suggestions)
