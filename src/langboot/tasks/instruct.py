"""Instruction following in context (paper eq. 2, docs/method.md#eq2)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from langboot._json import name
from langboot.bn.inference import Posterior
from langboot.bn.model import WordAffordanceModel, WordEvidence
from langboot.data.lexicon import WORD_ACTION, WORD_EFFECTS
from langboot.errors import InvalidRequestError
from langboot.tasks.feasibility import Judgement, afforded, is_calibrated, judge
from langboot.tasks.objects import TableObject


@dataclass(frozen=True)
class ActionChoice:
    """One (action, object) pair with p(a, F_o | W_s).

    ``feasible`` (a calibrated model only, else None): the pair's words score at or above
    the refusal threshold (:mod:`langboot.tasks.feasibility`). ``afforded``: for a request
    that names no action and no effect, whether the object affords the action (its usual
    effect is possible there); None otherwise.
    """

    action: str
    object: TableObject = field(metadata={"json_value": name})
    object_index: int
    probability: float = field(metadata={"json": "p"})
    feasible: bool | None = None
    afforded: bool | None = None


@dataclass(frozen=True)
class InstructionResult:
    """Ranked (action, object) pairs for one verbal instruction.

    With a calibrated model (``judgement`` set, :mod:`langboot.tasks.feasibility`) the
    request is refused (``impossible``) unless its verdict is "possible", and only
    feasible pairs are carried out. Without a calibration the paper's rule applies:
    ``impossible`` when every pair on the table has probability 0 (``exact_zero``),
    either because the words are inconsistent with the model (``inconsistent``: the
    evidence has probability 0) or because no object on the table fits them. Either way
    an instruction is refused before any inference when nothing in it names an action,
    an object or an effect (``refusal`` says why; ``choices`` is then empty).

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
    judgement : Judgement or None
        The calibrated verdict (a calibrated model only).

    Its JSON (:func:`langboot._json.to_jsonable`) adds the verdicts and the judgement's
    reason, score and threshold (``__json_properties__``); each choice's probability is
    ``"p"``.
    """

    __json_properties__ = ("verdict", "reason", "impossible", "exact_zero", "inconsistent", "score", "threshold")

    words: tuple[str, ...]
    out_of_vocabulary: tuple[str, ...]
    choices: tuple[ActionChoice, ...]
    evidence_probability: float
    mapped: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType({}))
    ignored: tuple[str, ...] = ()
    suggestions: Mapping[str, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType({}))
    refusal: str | None = None
    judgement: Judgement | None = field(default=None, metadata={"json": False})

    @property
    def inconsistent(self) -> bool:
        """Whether the words themselves have probability 0 under the model (whatever is on the table)."""
        return self.evidence_probability == 0

    @property
    def exact_zero(self) -> bool:
        """The paper's rule: no (action, object) pair on the table has a positive probability."""
        return not self.choices or self.choices[0].probability == 0

    @property
    def verdict(self) -> str:
        """"possible", "impossible here", "impossible" or "not understood" (the paper's rule without a calibration)."""
        if self.judgement is not None:
            return self.judgement.verdict
        if not self.choices:
            return "not understood"
        return "impossible" if self.exact_zero else "possible"

    @property
    def impossible(self) -> bool:
        """Whether the robot refuses the request (see the class docstring)."""
        if self.judgement is not None:
            return not self.judgement.possible or not self.feasible_choices()
        return self.exact_zero

    def feasible_choices(self) -> tuple[ActionChoice, ...]:
        """The pairs the robot may carry out, most probable first."""
        return tuple(c for c in self.choices if c.probability > 0 and c.feasible is not False)

    @property
    def best(self) -> ActionChoice | None:
        """The most probable pair the robot may carry out, or ``None`` when the request is refused."""
        return None if self.impossible else self.feasible_choices()[0]

    def k_best(self, k: int) -> tuple[ActionChoice, ...]:
        """The ``k`` most probable pairs the robot may carry out (fewer if there are not ``k``)."""
        return () if self.impossible else self.feasible_choices()[:k]

    @property
    def reason(self) -> str | None:
        """Why: the refusal, else the calibrated judgement's reason (None without either)."""
        j = self.judgement
        return self.refusal if j is None or self.refusal is not None else j.reason

    @property
    def score(self) -> float | None:
        """The calibrated judgement's score (None without a calibration)."""
        return None if self.judgement is None else self.judgement.score

    @property
    def threshold(self) -> float | None:
        """The calibrated refusal threshold the score is held against (None without a calibration)."""
        return None if self.judgement is None else self.judgement.threshold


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
    values = [dict(o.features) for o in objects]
    idx = tuple(np.array([schema[n].encode(v[n]) for v in values], dtype=np.int64) for n in feats)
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
    langboot.errors.InvalidRequestError
        If there are no objects or the instruction has no words at all (a ``ValueError``).
    """
    objs = [o if isinstance(o, TableObject) else TableObject.parse(o, model.schema_) for o in objects]
    if not objs:
        raise InvalidRequestError("there are no objects on the table: give at least one object")
    ev = model.words(instruction)
    if not ev.words and not ev.out_of_vocabulary:
        raise InvalidRequestError("the instruction is empty: say what to do, e.g. 'grasp the ball'")
    calibrated = is_calibrated(model)
    refusal = _refusal(ev)
    if refusal is not None:
        # Nothing the model knows refers to the task: no evidence to act on.
        return InstructionResult(ev.words, ev.out_of_vocabulary, (), 1.0, ev.mapped, ev.ignored, ev.suggestions,
                                 refusal, judge(model, (), objs) if calibrated else None)
    if ev.groups:
        feats = [n for n, _ in objs[0].features]
        post = model.posterior_words(("Action",) + tuple(feats), ev)
        probs, z = _per_object(model, objs, feats, post), post.evidence_probability
    else:
        probs, z = action_object_table(model, objs, [ev.words])
    actions = model.schema_["Action"].values
    j = judge(model, ev.words, objs, groups=ev.groups) if calibrated else None
    names_no_act = calibrated and not any(w in WORD_ACTION or w in WORD_EFFECTS for w in ev.content_words)
    aff = afforded(model, objs) if names_no_act else None
    choices = [
        ActionChoice(actions[a], objs[o], o, float(probs[0, o, a]),
                     None if j is None else j.feasible(o, a), None if aff is None else aff[o][a])
        for o in range(len(objs))
        for a in range(len(actions))
    ]
    # Stable sort: ties keep table order (object, then action in schema order). When the
    # words name no action and no effect, afforded pairs come first.
    choices.sort(key=lambda c: (c.afforded is False, -c.probability))
    return InstructionResult(ev.words, ev.out_of_vocabulary, tuple(choices), float(z[0]), ev.mapped, ev.ignored,
                             ev.suggestions, judgement=j)
