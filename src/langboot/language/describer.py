"""Verbal descriptions of experiments (docs/method.md#descriptions) and their parser.

Each description follows one pattern, AGENT ACTION OBJECT CONJ OBJECT EFFECT::

    AGENT  = "the robot" | "he" | "baltazar"
    ACTION = <verb>s | [has] [just] <verb>ed | is <verb>ing
             verbs: grasp, pick (grasp); tap, push (tap); touch, poke (touch)
    OBJECT = "the" [big | small] [green | yellow | blue] (sphere | ball | cube | box | square)
    CONJ   = "and" | "but"   ("but" when the effect is not what the action usually brings)
    EFFECT = "is still" | "is inert" | moves | "is moving" | rolls | "is rolling"
             | slides | "is sliding" | rises | "is rising" | falls | "is falling"

e.g. "baltazar is grasping the ball but the ball is still" (the paper's section IV-B).
The second OBJECT repeats the first one's noun ("... the green square and the square
is sliding"). Colour adjectives: both greens are "green"; sizes: "small", "big" and no
adjective for medium objects; size and colour adjectives are each said in about half
of the descriptions. Effect phrases per effect concept (:func:`~langboot.data.lexicon.
effect_concept`): still -> is still, is inert; rises -> rises, is rising, moves, is
moving; rolls and slides likewise with their own verb and "moves"; falls -> falls, is
falling (a falling object is not said to "move").

Synonyms are picked by a controlled pseudo-random process that keeps their
frequencies balanced (as the authors did): every choice point keeps a count of each
option used so far and picks at random among the least used ones, first within the
descriptions of the same experiment, then overall (:class:`BalancedChooser`), so the
counts of the options of a choice point stay within two of each other.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from langboot.data import Dataset, Schema
from langboot.data.lexicon import (
    AGENTS,
    COLOR_ADJECTIVES,
    COLOR_WORDS,
    CONJUNCTIONS,
    EFFECT_PHRASES,
    FORMS,
    INFLECTIONS,
    NOUNS,
    SIZE_ADJECTIVES,
    SIZE_WORDS,
    VERBS,
    WORD_ACTION,
    WORD_EFFECTS,
    WORD_SHAPE,
    effect_concept,
    is_usual,
)
from langboot.errors import LangbootError


class DescriptionSyntaxError(LangbootError, ValueError):
    """A sentence does not follow the description grammar (docs/method.md#descriptions)."""


class BalancedChooser:
    """Pseudo-random choices that keep each choice point's options balanced.

    Every choice point counts how often each option was used. A choice takes, among the
    options, those least used within the current *group* (the descriptions of one
    experiment), then among them those least used overall, then one at random. Within a
    group the counts of a choice point never differ by more than one; overall they stay
    within two of each other (one without groups). Balancing within an experiment's
    descriptions first matters: it makes sure that no synonym
    (nor an agent's name) becomes typical of some experiments, which would give words
    that mean nothing a spurious link to what those experiments did.

    Parameters
    ----------
    rng : numpy.random.Generator
        Breaks the remaining ties.
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._counts: dict[Hashable, np.ndarray] = {}
        self._group_counts: dict[tuple[Hashable, Hashable], np.ndarray] = {}

    def choose(self, point: Hashable, n_options: int, group: Hashable = None) -> int:
        """Index of the option to use at choice point ``point`` (of ``n_options``)."""
        counts = self._counts.setdefault(point, np.zeros(n_options, dtype=np.int64))
        local = self._group_counts.setdefault((group, point), np.zeros(n_options, dtype=np.int64))
        cand = np.flatnonzero(local == local.min())
        cand = cand[counts[cand] == counts[cand].min()]
        k = int(cand[self._rng.integers(len(cand))])
        counts[k] += 1
        if group is not None:
            local[k] += 1
        return k

    @property
    def counts(self) -> dict[Hashable, tuple[int, ...]]:
        """How often each option of each choice point was used."""
        return {p: tuple(c.tolist()) for p, c in self._counts.items()}


@dataclass(frozen=True)
class Description:
    """One sentence as a sequence of words."""

    tokens: tuple[str, ...]

    @property
    def text(self) -> str:
        """The sentence as a string, words separated by single spaces."""
        return " ".join(self.tokens)

    @property
    def bag(self) -> frozenset[str]:
        """Its bag of words (order and repetitions dropped)."""
        return frozenset(self.tokens)

    def __str__(self) -> str:
        return self.text


class Describer:
    """Generates descriptions of experiments with balanced synonyms.

    Parameters
    ----------
    seed : int or numpy.random.Generator
        Randomness of the tie breaks; the same seed gives the same descriptions.

    Examples
    --------
    >>> d = Describer(seed=0)
    >>> rec = {"Action": "tap", "Color": "blue", "Shape": "box", "Size": "small",
    ...        "ObjVel": "slow", "ObjHandVel": "slow", "HandVel": "slow", "Contact": "short"}
    >>> " but " in d.describe(rec).text
    True
    """

    def __init__(self, *, seed: int | np.random.Generator | None = 0) -> None:
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self._choose = BalancedChooser(rng)

    @property
    def counts(self) -> dict[Hashable, tuple[int, ...]]:
        """Usage counts of each choice point (see :class:`BalancedChooser`)."""
        return self._choose.counts

    def describe(self, record: Mapping[str, str], *, group: Hashable = None) -> Description:
        """Describe one experiment given its affordance values (node -> value).

        ``group`` identifies the experiment when it is described several times, so
        that its descriptions vary as much as possible (see :class:`BalancedChooser`).
        """
        try:
            action, color, shape, size = (record[n] for n in ("Action", "Color", "Shape", "Size"))
            concept = effect_concept(action, shape, record)
            verbs = VERBS[action]
            color_word = COLOR_WORDS[color]
            size_word = SIZE_WORDS[size]
            nouns = NOUNS[shape]
        except KeyError as exc:
            raise ValueError(f"cannot describe the experiment {dict(record)!r}: missing or unknown {exc}") from None
        def choose(point: Hashable, n: int) -> int:
            return self._choose.choose(point, n, group)

        words: list[str] = list(AGENTS[choose("agent", len(AGENTS))])
        verb = verbs[choose(("verb", action), len(verbs))]
        before, form = FORMS[choose("form", len(FORMS))]
        words += [*before, getattr(INFLECTIONS[verb], form)]
        noun = nouns[choose(("noun", shape), len(nouns))]
        words.append("the")
        if size_word is not None and choose(("size adjective", size), 2):
            words.append(size_word)
        if choose(("color adjective", color), 2):
            words.append(color_word)
        words.append(noun)
        words.append("and" if is_usual(action, concept) else "but")
        words += ["the", noun]
        phrases = EFFECT_PHRASES[concept]
        words += phrases[choose(("effect", concept), len(phrases))]
        return Description(tuple(words))


@dataclass(frozen=True, eq=False)
class Descriptions:
    """Several descriptions of each of a run of experiments.

    Rows are description-major, as in the authors' labeled file: row ``i`` describes
    experiment ``i % n_experiments``.

    Attributes
    ----------
    sentences : tuple of Description
    experiment : ndarray of shape (n_rows,)
        Index of the experiment each row describes.
    records : tuple of dict
        The affordance values the descriptions were generated from, per experiment.
    """

    sentences: tuple[Description, ...]
    experiment: np.ndarray
    records: tuple[Mapping[str, str], ...]

    def __len__(self) -> int:
        return len(self.sentences)

    @property
    def texts(self) -> tuple[str, ...]:
        """Every sentence as a string, in order."""
        return tuple(s.text for s in self.sentences)

    def dataset(self, schema: Schema | None = None, records: Sequence[Mapping[str, str]] | None = None) -> Dataset:
        """The bag-of-words dataset: each row's affordance values and its words.

        Parameters
        ----------
        schema : Schema, optional
            Default: the paper's schema.
        records : sequence of dict, optional
            Affordance values to pair the words with, per experiment (e.g. what the
            robot perceived); default: those the descriptions were generated from.
        """
        schema = Schema.paper() if schema is None else schema
        records = self.records if records is None else tuple(records)
        if len(records) != len(self.records):
            raise ValueError(f"got {len(records)} records for {len(self.records)} experiments")
        aff = [dict(records[int(i)]) for i in self.experiment]
        return Dataset.from_experiences(schema, aff, [s.tokens for s in self.sentences])


def describe_experiments(
    records: Sequence[Mapping[str, str]],
    n_descriptions: int = 5,
    *,
    seed: int | np.random.Generator | None = 0,
) -> Descriptions:
    """Describe every experiment ``n_descriptions`` times (docs/method.md#descriptions).

    Parameters
    ----------
    records : sequence of dict
        Affordance values of each experiment.
    n_descriptions : int
        Descriptions per experiment (the paper: 5).
    seed : int or numpy.random.Generator

    Returns
    -------
    Descriptions
        ``n_descriptions * len(records)`` rows, description-major.
    """
    if isinstance(n_descriptions, bool) or not isinstance(n_descriptions, int | np.integer) or n_descriptions < 1:
        raise ValueError(
            f"the parameter n_descriptions of describe_experiments must be a positive integer; "
            f"got {n_descriptions!r} instead"
        )
    if len(records) == 0:
        raise ValueError("the parameter records of describe_experiments must hold at least one experiment; got none")
    d = Describer(seed=seed)
    sentences, index = [], []
    for _ in range(int(n_descriptions)):
        for i, rec in enumerate(records):
            sentences.append(d.describe(rec, group=i))
            index.append(i)
    exp = np.asarray(index, dtype=np.int64)
    exp.flags.writeable = False
    return Descriptions(tuple(sentences), exp, tuple(dict(r) for r in records))


# -- parsing ----------------------------------------------------------------------------


@dataclass(frozen=True)
class ParsedDescription:
    """What a description says, recovered by :func:`parse_description`.

    ``size`` and ``color`` are the adjectives said (None when omitted), ``shape`` the
    shape the noun names, ``effects`` the concepts the effect phrase can mean.
    """

    tokens: tuple[str, ...]
    agent: str
    action: str
    verb: str
    size: str | None
    color: str | None
    noun: str
    shape: str
    conjunction: str
    effects: frozenset[str]

    @property
    def bag(self) -> frozenset[str]:
        """The sentence's bag of words (order and repetitions dropped)."""
        return frozenset(self.tokens)


_EFFECTS_AFTER_IS = tuple(dict.fromkeys(p[1] for ps in EFFECT_PHRASES.values() for p in ps if p[0] == "is"))
_EFFECTS_ALONE = tuple(dict.fromkeys(p[0] for ps in EFFECT_PHRASES.values() for p in ps if len(p) == 1))


def parse_description(sentence: str | Iterable[str]) -> ParsedDescription:
    """Parse a description back into its parts.

    Raises
    ------
    DescriptionSyntaxError
        When the sentence does not follow the grammar; the message names the position.
    """
    toks = tuple(sentence.split()) if isinstance(sentence, str) else tuple(sentence)
    pos = 0

    def peek() -> str | None:
        return toks[pos] if pos < len(toks) else None

    def fail(expected: str) -> DescriptionSyntaxError:
        got = repr(toks[pos]) if pos < len(toks) else "the end of the sentence"
        return DescriptionSyntaxError(
            f"sentence {' '.join(toks)!r}: expected {expected} at word {pos + 1}; got {got} instead"
        )

    def take(options: Iterable[str], expected: str) -> str:
        nonlocal pos
        w = peek()
        if w not in set(options):
            raise fail(expected)
        pos += 1
        return w

    # AGENT
    w = take(tuple(a[0] for a in AGENTS), "the agent (the robot, he, baltazar)")
    agent = take(tuple(a[1] for a in AGENTS if len(a) > 1), "'robot'") if w == "the" else w
    # ACTION
    if peek() == "is":
        pos += 1
        verb_word = take([f.gerund for f in INFLECTIONS.values()], "a verb ending in -ing")
    else:
        if peek() == "has":
            pos += 1
        if peek() == "just":
            pos += 1
        past = pos > 0 and toks[pos - 1] in ("has", "just")
        forms = [f.past for f in INFLECTIONS.values()] if past else [w for f in INFLECTIONS.values() for w in f[:2]]
        verb_word = take(forms, "a verb (grasps, tapped, ...)")
    verb = next(v for v, f in INFLECTIONS.items() if verb_word in f)

    # OBJECT
    def object_phrase() -> tuple[str | None, str | None, str]:
        take(("the",), "'the'")
        size = take(SIZE_ADJECTIVES, "") if peek() in SIZE_ADJECTIVES else None
        color = take(COLOR_ADJECTIVES, "") if peek() in COLOR_ADJECTIVES else None
        noun = take(WORD_SHAPE, "a noun (sphere, ball, cube, box, square)")
        return size, color, noun

    size, color, noun = object_phrase()
    conj = take(CONJUNCTIONS, "'and' or 'but'")
    size2, color2, noun2 = object_phrase()
    if noun2 != noun or (size2, color2) != (None, None):
        pos -= 1
        raise fail(f"'{noun}' again (the second object repeats the first one's noun, without adjectives)")
    # EFFECT
    if peek() == "is":
        pos += 1
        eff = take(_EFFECTS_AFTER_IS, "an effect")
    else:
        eff = take(_EFFECTS_ALONE, "an effect (moves, is still, ...)")
    if pos != len(toks):
        raise fail("the end of the sentence")
    return ParsedDescription(
        tokens=toks, agent=agent, action=WORD_ACTION[verb_word], verb=verb, size=size, color=color,
        noun=noun, shape=WORD_SHAPE[noun], conjunction=conj, effects=WORD_EFFECTS[eff],
    )
