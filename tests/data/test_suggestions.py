"""``suggestions_for`` gives :func:`difflib.get_close_matches`'s matches, computed faster.

Its two upper bounds on the ratio are computed for every form at once and the forms
tried best bound first; on typed words drawn from a seeded generator (vocabulary words
and lexicon forms with letters inserted, dropped or replaced, and unknown letters) the
matches and their order are difflib's, for several ``n``.
"""

from __future__ import annotations

import difflib
import string

import numpy as np
import pytest

from langboot.data import Schema, lexicon
from langboot.data.reading import suggestions_for


def known_forms(vocabulary) -> list[str]:
    vocab = set(vocabulary)
    return list(vocabulary) + sorted(
        f for f, lemma in lexicon.WORD_FORMS.items() if f not in vocab and vocab.intersection(lexicon.FAMILIES[lemma])
    )


def typo(rng, word: str) -> str:
    chars = list(word)
    for _ in range(int(rng.integers(0, 5))):
        op, k = int(rng.integers(3)), int(rng.integers(len(chars) + 1))
        if op == 0:
            chars.insert(k, str(rng.choice(list(string.ascii_lowercase + "éz'"))))
        elif chars:
            chars[min(k, len(chars) - 1)] = "" if op == 1 else str(rng.choice(list(string.ascii_lowercase)))
    return "".join(chars)


@pytest.mark.parametrize("seed", [0, 1])
def test_the_matches_are_difflibs(seed):
    vocabulary = Schema.paper().word_names
    forms = known_forms(vocabulary)
    rng = np.random.default_rng(seed)
    found = 0
    for _ in range(1500):
        token = typo(rng, str(rng.choice(forms)))
        for n in (1, 3, 6):
            want = tuple(difflib.get_close_matches(token, forms, n=n))
            assert suggestions_for(token, vocabulary, n) == want, (token, n)
            found += bool(want)
    assert found > 1000
    assert suggestions_for("", vocabulary) == tuple(difflib.get_close_matches("", forms))
    with pytest.raises(ValueError, match="n must be > 0"):
        suggestions_for("ball", vocabulary, 0)
