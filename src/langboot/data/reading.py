"""Reading an instruction: which of its words a vocabulary knows, and how (docs/language.md#families).

:func:`read_words` splits an utterance into

* **words** -- vocabulary words, hard evidence as in the paper (w = 1);
* **groups** -- for each form the vocabulary does not hold but the lexicon knows
  ("tap", "pick up", "lifted"), the vocabulary words of its family
  (:func:`langboot.data.lexicon.family_of`): one of them would have been said in a
  description, so the evidence is that *at least one* was said. A family with one word
  in the vocabulary (a plural: "balls" -> "ball") is simply that word's hard evidence;
* **mapped** -- each such form and the vocabulary words it stands for;
* **ignored** -- every token that gives no evidence: words nobody taught the robot and
  the function words of instructions (:data:`~langboot.data.lexicon.INSTRUCTION_FUNCTION_WORDS`);
* **suggestions** -- for each unknown word, close matches among the vocabulary and the
  forms the lexicon maps onto it ("did you mean").

Every token is normalised first (:func:`langboot.data.vocabulary.normalize`: NFC,
case-folded), so "Tap", "TAP" and "tap" are one word, and a word in any script is a
token that is listed when unknown.
"""

from __future__ import annotations

import difflib
import functools
import heapq
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from langboot.data import lexicon
from langboot.data.vocabulary import normalize, tokenize

#: How many "did you mean" suggestions each unknown word gets, at most.
N_SUGGESTIONS = 3
#: The longest phrase of :data:`~langboot.data.lexicon.PHRASES`, in words.
_LONGEST_PHRASE = max((len(p) for p in lexicon.PHRASES), default=1)


def _empty() -> Mapping[str, tuple[str, ...]]:
    return MappingProxyType({})


@dataclass(frozen=True)
class Reading:
    """The words of an utterance as a vocabulary hears them (see the module docstring).

    Attributes
    ----------
    words : tuple of str
        Vocabulary words given as hard evidence, each once, in order.
    out_of_vocabulary : tuple of str
        Tokens that are not vocabulary words (mapped or not), each once, in order.
    groups : tuple of tuple of str
        Families of vocabulary words of which at least one was said (one per mapped
        form whose family has two or more words in the vocabulary and none among ``words``).
    mapped : mapping str -> tuple of str
        Each form or phrase outside the vocabulary that the lexicon knows -> the
        vocabulary words it stands for.
    ignored : tuple of str
        Tokens that give no evidence, each once, in order.
    suggestions : mapping str -> tuple of str
        Each ignored token that is not a function word of instructions -> close matches
        (possibly none).
    """

    words: tuple[str, ...]
    out_of_vocabulary: tuple[str, ...]
    groups: tuple[tuple[str, ...], ...] = ()
    mapped: Mapping[str, tuple[str, ...]] = field(default_factory=_empty)
    ignored: tuple[str, ...] = ()
    suggestions: Mapping[str, tuple[str, ...]] = field(default_factory=_empty)

    @property
    def content_words(self) -> tuple[str, ...]:
        """The evidence words that refer to something the robot perceives (not the agent,
        articles, auxiliaries: :data:`~langboot.data.lexicon.NON_REFERENTIAL`), and the words of the groups."""
        out = [w for w in self.words if w not in lexicon.NON_REFERENTIAL]
        out += [w for g in self.groups for w in g]
        return tuple(dict.fromkeys(out))

    @property
    def has_content(self) -> bool:
        """Whether anything said refers to an action, an object or an effect."""
        return bool(self.content_words)



def tokens_of(text: str | Iterable[str]) -> list[str]:
    """The normalised tokens of a text, or of a sequence of words (each normalised, kept whole)."""
    return tokenize(text) if isinstance(text, str) else [normalize(w) for w in text]


#: The cutoff of :func:`difflib.get_close_matches` (its default).
_CUTOFF = 0.6


@functools.lru_cache(maxsize=64)
def _candidates(vocabulary: tuple[str, ...]) -> tuple[tuple[str, ...], dict[str, int], np.ndarray, np.ndarray]:
    """The forms a suggestion may be, their lengths and character counts (one row each), per vocabulary."""
    vocab = set(vocabulary)
    known = tuple(vocabulary) + tuple(sorted(
        f for f, lemma in lexicon.WORD_FORMS.items() if f not in vocab and vocab.intersection(lexicon.FAMILIES[lemma])
    ))
    alphabet = {c: k for k, c in enumerate(sorted({c for x in known for c in x}))}
    counts = np.zeros((len(known), len(alphabet)), dtype=np.int64)
    for i, x in enumerate(known):
        for c in x:
            counts[i, alphabet[c]] += 1
    lengths = np.array([len(x) for x in known], dtype=np.int64)
    for a in (counts, lengths):
        a.flags.writeable = False
    return known, alphabet, counts, lengths


def suggestions_for(token: str, vocabulary: Sequence[str], n: int = N_SUGGESTIONS) -> tuple[str, ...]:
    """Close matches of ``token``: vocabulary words and lexicon forms that map onto the vocabulary.

    :func:`difflib.get_close_matches` with its default cutoff (0.6), best first: the
    same matches, its two upper bounds on the ratio (lengths, then characters as
    multisets) computed for every form at once, ``SequenceMatcher.ratio`` only for the
    forms that pass them.

    Examples
    --------
    >>> suggestions_for("grapsed", ("grasped", "taps"))
    ('grasped', 'grasps', 'grabbed')
    """
    if not n > 0:
        return tuple(difflib.get_close_matches(token, [], n=n))  # raises as difflib does
    known, alphabet, counts, lengths = _candidates(tuple(vocabulary))
    if not known:
        return ()
    mine = np.zeros(counts.shape[1], dtype=np.int64)
    for c in token:
        k = alphabet.get(c)
        if k is not None:
            mine[k] += 1
    total = lengths + len(token)
    # difflib's real_quick_ratio and quick_ratio: 2 M / T with M the shorter length, then
    # the size of the characters' multiset intersection (T = 0 only for two empty strings: 1).
    with np.errstate(invalid="ignore", divide="ignore"):
        real_quick = np.where(total > 0, 2.0 * np.minimum(lengths, len(token)) / total, 1.0)
        quick = np.where(total > 0, 2.0 * np.minimum(counts, mine).sum(axis=1) / total, 1.0)
    matcher = difflib.SequenceMatcher()
    matcher.set_seq2(token)
    result: list[tuple[float, str]] = []
    passing = np.flatnonzero((real_quick >= _CUTOFF) & (quick >= _CUTOFF))
    # Highest bound first: once the bound is below the n-th best ratio found, no form
    # left can enter the n best (a tie on the ratio could, hence the strict test).
    for i in passing[np.argsort(-quick[passing], kind="stable")].tolist():
        if len(result) >= n and quick[i] < heapq.nlargest(n, result)[-1][0]:
            break
        matcher.set_seq1(known[i])
        r = matcher.ratio()
        if r >= _CUTOFF:
            result.append((r, known[i]))
    return tuple(x for _, x in heapq.nlargest(n, result))


def read_words(text: str | Sequence[str], vocabulary: Sequence[str]) -> Reading:
    """Read an utterance with ``vocabulary`` (see the module docstring).

    Parameters
    ----------
    text : str or sequence of str
        Typed or recognised words.
    vocabulary : sequence of str
        The word nodes of a model.

    Returns
    -------
    Reading

    Examples
    --------
    >>> r = read_words("Tap the bäll, please", ("taps", "tapped", "the", "ball"))
    >>> r.words, r.groups, dict(r.mapped), r.ignored, dict(r.suggestions)
    (('the',), (('taps', 'tapped'),), {'tap': ('taps', 'tapped')}, ('bäll', 'please'), {'bäll': ('ball', 'balls')})
    """
    tokens = tokens_of(text)
    vocab = set(vocabulary)
    words: list[str] = []
    groups: list[tuple[str, ...]] = []
    mapped: dict[str, tuple[str, ...]] = {}
    ignored: list[str] = []
    i = 0
    while i < len(tokens):
        t = tokens[i]
        if t in vocab:
            words.append(t)
            i += 1
            continue
        span, family = 1, lexicon.family_of(t)
        for k in range(min(_LONGEST_PHRASE, len(tokens) - i), 1, -1):
            phrase = tuple(tokens[i:i + k])
            if phrase in lexicon.PHRASES:
                span, family = k, lexicon.family_of(phrase)
                break
        known = tuple(w for w in family if w in vocab)
        if known:
            mapped.setdefault(" ".join(tokens[i:i + span]), known)
            if len(known) == 1:
                words.append(known[0])
            else:
                groups.append(known)
        else:
            ignored.extend(tokens[i:i + span])
        i += span
    said = set(words)
    groups = [g for g in dict.fromkeys(groups) if not said.intersection(g)]
    ignored = list(dict.fromkeys(ignored))
    unknown = [t for t in ignored if t not in lexicon.INSTRUCTION_FUNCTION_WORDS]
    return Reading(
        words=tuple(dict.fromkeys(words)),
        out_of_vocabulary=tuple(dict.fromkeys(t for t in tokens if t not in vocab)),
        groups=tuple(groups),
        mapped=MappingProxyType(mapped),
        ignored=tuple(ignored),
        suggestions=MappingProxyType({t: suggestions_for(t, vocabulary) for t in unknown}),
    )
