"""The paper's variables and vocabulary (docs/method.md#variables) and word-to-concept groups."""

from __future__ import annotations

import re
import unicodedata

PAPER_AFFORDANCE_VALUES: dict[str, tuple[str, ...]] = {
    "Action": ("grasp", "tap", "touch"),
    "Color": ("green1", "green2", "yellow", "blue"),
    "Shape": ("circle", "box"),
    "Size": ("small", "medium", "big"),
    "ObjVel": ("slow", "medium", "fast"),
    "ObjHandVel": ("slow", "medium", "fast"),
    "HandVel": ("slow", "fast"),
    "Contact": ("short", "long"),
}

PAPER_VOCABULARY: tuple[str, ...] = tuple(
    """the robot he baltazar grasps grasping grasped picks picking picked taps tapping tapped
    pushes pushing pushed touches touching touched pokes poking poked is has just big small
    green yellow blue ball sphere box square cube but and still inert moves moving rolls
    rolling slides sliding rises rising falls falling""".split()
)

_TOKEN = re.compile(r"[a-z0-9']+")
#: Combining marks kept inside a word when no precomposed letter exists (NFC leaves them).
_MARKS = "\u0300-\u036f\u1ab0-\u1aff\u1dc0-\u1dff\u20d0-\u20ff\ufe20-\ufe2f"
_UNICODE_TOKEN = re.compile(rf"(?:[^\W_]|['{_MARKS}])+")


def normalize(text: str) -> str:
    """The caseless canonical form of ``text``: Unicode NFC, case-folded, NFC again.

    Every word is compared in this form, both where it is heard (:func:`tokenize`) and
    where the schema names a word node (:func:`langboot.data.io.read_schema`).

    Examples
    --------
    >>> normalize("Bälle")
    'bälle'
    >>> normalize("STRASSE") == normalize("Straße")
    True
    """
    return unicodedata.normalize("NFC", unicodedata.normalize("NFC", text).casefold())


def tokenize(text: str) -> list[str]:
    """Word tokens of a typed or recognized utterance, normalised (:func:`normalize`).

    A token is a run of letters, digits, apostrophes and combining marks of any script;
    everything else (spaces, punctuation, ``_``) separates tokens. On ASCII text this is
    ``[a-z0-9']+`` after lower-casing.

    Examples
    --------
    >>> tokenize("Grasp the BÄLL, please!")
    ['grasp', 'the', 'bäll', 'please']
    """
    text = normalize(text)
    if text.isascii():
        return _TOKEN.findall(text)
    return _UNICODE_TOKEN.findall(text)


def word_name_problem(name: str) -> str | None:
    """Why a word node named ``name`` could never be heard, or None when it can.

    Instructions are read by :func:`tokenize` (normalised, split at spaces and
    punctuation); a word node is heard only when its name is exactly one such token.

    Examples
    --------
    >>> word_name_problem("Ball").endswith("which makes it 'ball'; name the node 'ball'")
    True
    >>> word_name_problem("bäll") is None
    True
    """
    tokens = tokenize(name)
    if tokens == [name]:
        return None
    if len(tokens) == 1:
        return (f"word node {name!r} can never be heard: instructions are read in normal form (Unicode NFC, "
                f"case-folded), which makes it {tokens[0]!r}; name the node {tokens[0]!r}")
    return (f"word node {name!r} can never be heard: instructions are split into words at spaces and "
            f"punctuation, which makes it {tokens}; a word node names one word")


def is_word_token(name: str) -> bool:
    """Whether ``name`` can be heard as one word: :func:`tokenize` gives exactly ``[name]``.

    A word node whose name fails this test (a capital, a decomposed accent, a space or a
    hyphen) could be learned but never matched by an instruction.
    """
    return tokenize(name) == [name]
