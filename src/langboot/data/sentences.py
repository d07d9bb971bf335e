"""Sentences from bags of words and back (docs/method.md#descriptions).

The authors' descriptions follow one pattern::

    AGENT ACTION OBJECT CONJ OBJECT EFFECT

and only their bags of words were published. :func:`sentence_from_bag` rebuilds an
ordered sentence from a bag with this rule (the "second-mention rule"):

* AGENT: ``"the robot"`` if the bag has *robot*, else ``"he"`` or ``"baltazar"``.
* ACTION: a verb form ending in *-ing* is said ``"is <verb>ing"``; a form in *-ed* is
  preceded by ``"has"`` and/or ``"just"`` when those words are in the bag; a form in
  *-s* is said alone.
* First OBJECT mention: ``"the" [size] [colour] <shape noun>``, with the size and colour
  words of the bag.
* CONJ: ``"and"`` or ``"but"``, as in the bag.
* Second OBJECT mention: ``"the" <the same shape noun>`` (size and colour are said only
  once, so the second mention adds no word to the bag).
* EFFECT: *inert* and *still* and every *-ing* effect are said ``"is <effect>"``; the
  other effects (*moves*, *rolls*, ...) alone.

Every sentence of this rule flattens back to exactly its bag
(:func:`bag_from_sentence`), which is checked for all 1270 labeled bags of the
authors' data in the tests. A bag that the pattern cannot produce (e.g. a recognizer
output with two verbs) raises :class:`NotADescriptionError`, whose message names the
slot that failed.
"""

from __future__ import annotations

from collections.abc import Iterable

from langboot.data import lexicon
from langboot.data.vocabulary import PAPER_VOCABULARY, tokenize
from langboot.errors import LangbootError

AGENTS: tuple[str, ...] = lexicon.AGENT_WORDS
SIZES: tuple[str, ...] = lexicon.SIZE_ADJECTIVES
COLORS: tuple[str, ...] = lexicon.COLOR_ADJECTIVES
SHAPES: tuple[str, ...] = lexicon.SHAPE_NOUNS
CONJUNCTIONS: tuple[str, ...] = lexicon.CONJUNCTIONS
EFFECTS: tuple[str, ...] = lexicon.EFFECT_WORDS
ACTION_WORDS: tuple[str, ...] = lexicon.ACTION_WORDS
#: Effects that take "is" (adjectives and progressive forms).
_EFFECTS_WITH_IS = frozenset(p[-1] for ps in lexicon.EFFECT_PHRASES.values() for p in ps if p[0] == "is")

_GERUNDS = frozenset(f.gerund for f in lexicon.INFLECTIONS.values())
_PASTS = frozenset(f.past for f in lexicon.INFLECTIONS.values())


class NotADescriptionError(LangbootError, ValueError):
    """A bag of words that the description pattern of docs/method.md#descriptions cannot produce."""


def _one(bag: frozenset[str], choices: Iterable[str], slot: str, *, optional: bool = False) -> str | None:
    found = sorted(w for w in choices if w in bag)
    if len(found) > 1:
        raise NotADescriptionError(
            f"the bag {sorted(bag)} has {len(found)} words for the {slot} slot ({found}); "
            "a description has at most one"
        )
    if not found:
        if optional:
            return None
        raise NotADescriptionError(
            f"the bag {sorted(bag)} has no word for the {slot} slot (one of {list(choices)})"
        )
    return found[0]


def sentence_words(bag: Iterable[str]) -> tuple[str, ...]:
    """The ordered words of the description of ``bag`` (see the module docstring).

    Parameters
    ----------
    bag : iterable of str
        The bag of words (order and repetitions are ignored).

    Returns
    -------
    tuple of str
        The sentence, word by word. ``frozenset(result) == frozenset(bag)``.

    Raises
    ------
    NotADescriptionError
        If the bag does not follow the pattern.

    Examples
    --------
    >>> " ".join(sentence_words({"the", "baltazar", "touching", "is", "ball", "and", "inert"}))
    'baltazar is touching the ball and the ball is inert'
    """
    bag = frozenset(bag)
    unknown = sorted(bag - set(PAPER_VOCABULARY))
    if unknown:
        raise NotADescriptionError(f"the bag has words outside the vocabulary: {unknown}")
    agent = _one(bag, AGENTS, "agent")
    action = _one(bag, ACTION_WORDS, "action")
    size = _one(bag, SIZES, "size", optional=True)
    color = _one(bag, COLORS, "colour", optional=True)
    shape = _one(bag, SHAPES, "object (shape noun)")
    conj = _one(bag, CONJUNCTIONS, "conjunction")
    effect = _one(bag, EFFECTS, "effect")
    assert agent and action and shape and conj and effect  # not optional: never None

    words: list[str] = ["the", "robot"] if agent == "robot" else [agent]
    if action in _GERUNDS:
        words += ["is", action]
    elif action in _PASTS:
        words += [w for w in ("has", "just") if w in bag] + [action]
    else:
        words.append(action)
    words += ["the"] + [w for w in (size, color) if w] + [shape]
    words += [conj, "the", shape]
    words += ["is", effect] if effect in _EFFECTS_WITH_IS else [effect]

    got = frozenset(words)
    if got != bag:
        # Only "is", "has", "just" can disagree: the slots above use every other word.
        extra, missing = sorted(got - bag), sorted(bag - got)
        raise NotADescriptionError(
            f"the bag {sorted(bag)} cannot be said in the pattern: the sentence "
            f"{' '.join(words)!r} would add {extra} and leave out {missing}"
        )
    return tuple(words)


def sentence_from_bag(bag: Iterable[str]) -> str:
    """The description of ``bag`` as a string (words joined by spaces)."""
    return " ".join(sentence_words(bag))


def bag_from_sentence(text: str | Iterable[str], vocabulary: Iterable[str] = PAPER_VOCABULARY) -> frozenset[str]:
    """Flatten a sentence (a string or a word sequence) to its bag of vocabulary words.

    Words outside ``vocabulary`` are dropped here; use :func:`out_of_vocabulary` to
    report them.
    """
    vocab = frozenset(vocabulary)
    words = tokenize(text) if isinstance(text, str) else list(text)
    return frozenset(w for w in words if w in vocab)


def out_of_vocabulary(text: str | Iterable[str], vocabulary: Iterable[str] = PAPER_VOCABULARY) -> tuple[str, ...]:
    """The words of ``text`` outside ``vocabulary``, in order of first appearance."""
    vocab = frozenset(vocabulary)
    words = tokenize(text) if isinstance(text, str) else list(text)
    return tuple(dict.fromkeys(w for w in words if w not in vocab))
