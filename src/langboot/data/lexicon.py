"""The one lexicon of the description grammar (docs/method.md#descriptions).

Every module that says, reads or judges descriptions derives its words from here: the
describer and its parser (:mod:`langboot.language.describer`), the sentence builder
(:mod:`langboot.data.sentences`), the ground truth of the built-in instructions
(:mod:`langboot.world.instructions`) and the CLI's word groups (:data:`WORD_GROUPS`).

Two kinds of names appear, and the tables keep them apart:

* **node values** -- the values of the network's affordance nodes (``"green1"``,
  ``"circle"``, ``"medium"``, ``"grasp"``) and the effect *concepts* a describer can
  name (``"rises"``, ``"still"``, ...);
* **words** -- strings of the vocabulary (``"green"``, ``"ball"``, ``"grasped"``).

Tables named ``<VALUE>_WORDS`` map node values to words; tables named ``WORD_<NODE>``
map words back to node values. Verb inflections have one order everywhere:
:class:`Inflection` ``(present, past, gerund)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

from langboot.data.vocabulary import PAPER_VOCABULARY


class Inflection(NamedTuple):
    """The three forms of an action verb in the vocabulary."""

    present: str  # "grasps": said alone
    past: str  # "grasped": [has] [just] grasped
    gerund: str  # "grasping": is grasping


def _frozen(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


# -- node values -> words -----------------------------------------------------------

#: How the agent is named: each option is a word sequence.
AGENTS: tuple[tuple[str, ...], ...] = (("the", "robot"), ("he",), ("baltazar",))
#: The word that tells the agents apart (the last word of each option).
AGENT_WORDS: tuple[str, ...] = tuple(a[-1] for a in AGENTS)

#: Verbs of each action (node value -> verbs).
VERBS: Mapping[str, tuple[str, ...]] = _frozen(
    {"grasp": ("grasp", "pick"), "tap": ("tap", "push"), "touch": ("touch", "poke")}
)
#: Verb -> its forms (present, past, gerund).
INFLECTIONS: Mapping[str, Inflection] = _frozen({
    "grasp": Inflection("grasps", "grasped", "grasping"), "pick": Inflection("picks", "picked", "picking"),
    "tap": Inflection("taps", "tapped", "tapping"), "push": Inflection("pushes", "pushed", "pushing"),
    "touch": Inflection("touches", "touched", "touching"), "poke": Inflection("pokes", "poked", "poking"),
})
#: The action forms a describer picks from: "<verb>s", four past forms ([has] [just]
#: <verb>ed), "is <verb>ing". Each names the words said before the verb and its form.
FORMS: tuple[tuple[tuple[str, ...], str], ...] = (
    ((), "present"), ((), "past"), (("has",), "past"), (("just",), "past"), (("has", "just"), "past"),
    (("is",), "gerund"),
)

#: Colour value -> its word (both greens are "green").
COLOR_WORDS: Mapping[str, str] = _frozen({"green1": "green", "green2": "green", "yellow": "yellow", "blue": "blue"})
#: Size value -> its word (medium objects get no adjective).
SIZE_WORDS: Mapping[str, str | None] = _frozen({"small": "small", "medium": None, "big": "big"})
#: Shape value -> its nouns.
NOUNS: Mapping[str, tuple[str, ...]] = _frozen({"circle": ("sphere", "ball"), "box": ("cube", "box", "square")})
#: Effect concept -> the phrases that say it.
EFFECT_PHRASES: Mapping[str, tuple[tuple[str, ...], ...]] = _frozen({
    "still": (("is", "still"), ("is", "inert")),
    "rises": (("rises",), ("is", "rising"), ("moves",), ("is", "moving")),
    "rolls": (("rolls",), ("is", "rolling"), ("moves",), ("is", "moving")),
    "slides": (("slides",), ("is", "sliding"), ("moves",), ("is", "moving")),
    "falls": (("falls",), ("is", "falling")),
})
#: "and" when the effect is the usual one for the action, else "but".
CONJUNCTIONS: tuple[str, ...] = ("and", "but")
#: Words that refer to nothing the robot perceives: the agent's names, articles, auxiliaries
#: and time words. ("is" is an auxiliary too, but the grammar makes it always present when
#: the object is still, so it does carry information in these descriptions.)
NON_REFERENTIAL: frozenset[str] = frozenset({"the", "robot", "he", "baltazar", "has", "just"})

# -- effect concepts ----------------------------------------------------------------

#: Effect concepts a description can name (docs/method.md#descriptions, EFFECT).
CONCEPTS: tuple[str, ...] = ("still", "rises", "falls", "rolls", "slides")
#: The concepts each action usually brings; any other concept gets "but".
USUAL_EFFECT: Mapping[str, frozenset[str]] = _frozen({
    "grasp": frozenset({"rises"}),
    "tap": frozenset({"rolls", "slides"}),
    "touch": frozenset({"still"}),
})


def effect_concept(action: str, shape: str, readings: Mapping[str, str]) -> str:
    """What a person watching would say happened to the object.

    Parameters
    ----------
    action, shape : str
        The action and the object's shape (node values).
    readings : mapping
        At least ``ObjVel`` and ``Contact`` (values as in the schema).

    Returns
    -------
    str
        One of :data:`CONCEPTS`. A grasp with long contact lifted the object
        ("rises"); otherwise an object that did not move is "still"; a grasped object
        that moved without staying in the hand "falls"; a tapped or touched object that
        moved "rolls" (a ball) or "slides" (a box).

    Examples
    --------
    >>> effect_concept("tap", "circle", {"ObjVel": "fast", "Contact": "short"})
    'rolls'
    """
    if action == "grasp" and readings["Contact"] == "long":
        return "rises"
    if readings["ObjVel"] == "slow":
        return "still"
    if action == "grasp":
        return "falls"
    return "rolls" if shape == "circle" else "slides"


def present_verb(action: str) -> str:
    """The present form of the action's first verb, as in "the robot touches the ball".

    Examples
    --------
    >>> present_verb("touch")
    'touches'
    """
    if action not in VERBS:
        raise ValueError(f"the parameter action must be one of {', '.join(VERBS)}; got {action!r} instead")
    return INFLECTIONS[VERBS[action][0]].present


def is_usual(action: str, concept: str) -> bool:
    """Whether ``concept`` is what ``action`` usually brings (else the describer says "but")."""
    return concept in USUAL_EFFECT[action]


# -- words -> node values (derived) ---------------------------------------------------

#: Each verb form -> its action.
WORD_ACTION: Mapping[str, str] = _frozen(
    {form: action for action, verbs in VERBS.items() for v in verbs for form in INFLECTIONS[v]}
)
#: Each colour word -> the colour values it can mean.
WORD_COLORS: Mapping[str, tuple[str, ...]] = _frozen(
    {w: tuple(v for v, vw in COLOR_WORDS.items() if vw == w) for w in dict.fromkeys(COLOR_WORDS.values())}
)
#: Each size word -> the size values it can mean.
WORD_SIZES: Mapping[str, tuple[str, ...]] = _frozen({w: (v,) for v, w in SIZE_WORDS.items() if w is not None})
#: Each noun -> the shape value it names.
WORD_SHAPE: Mapping[str, str] = _frozen({n: s for s, ns in NOUNS.items() for n in ns})
#: Each effect word -> the concepts it can mean ("moves" covers rising, rolling and sliding).
WORD_EFFECTS: Mapping[str, frozenset[str]] = _frozen({
    w: frozenset(c for c, phrases in EFFECT_PHRASES.items() if any(p[-1] == w for p in phrases))
    for w in dict.fromkeys(p[-1] for phrases in EFFECT_PHRASES.values() for p in phrases)
})
#: Alias kept for readers of the older name.
EFFECT_WORD_CONCEPTS = WORD_EFFECTS


def _in_vocabulary_order(words) -> tuple[str, ...]:
    s = set(words)
    return tuple(w for w in PAPER_VOCABULARY if w in s)


#: All verb forms, size, colour, noun and effect words, in vocabulary order.
ACTION_WORDS: tuple[str, ...] = _in_vocabulary_order(WORD_ACTION)
SIZE_ADJECTIVES: tuple[str, ...] = _in_vocabulary_order(WORD_SIZES)
COLOR_ADJECTIVES: tuple[str, ...] = _in_vocabulary_order(WORD_COLORS)
SHAPE_NOUNS: tuple[str, ...] = _in_vocabulary_order(WORD_SHAPE)
EFFECT_WORDS: tuple[str, ...] = _in_vocabulary_order(WORD_EFFECTS)

#: Word groups shown beside the learned parents (``langboot demo``): the agent and
#: function words, one word per object property, the present form of each verb, one
#: form of each effect and "but".
WORD_GROUPS: Mapping[str, tuple[str, ...]] = _frozen({
    "agent, article, auxiliary": _in_vocabulary_order(NON_REFERENTIAL),
    "object properties": SIZE_ADJECTIVES + COLOR_ADJECTIVES + SHAPE_NOUNS,
    "actions": tuple(INFLECTIONS[v].present for verbs in VERBS.values() for v in verbs),
    "effects": tuple(w for w in EFFECT_WORDS if not w.endswith("ing")) + ("but",),
})


# -- the words people use in instructions ---------------------------------------------
#
# The descriptions the robot learned from use only the vocabulary's forms ("taps",
# "tapped", "tapping"); people instructing it say "tap", "push the ball", "pick up the
# cube", "make it roll". The tables below map those forms onto *families*: the
# vocabulary words that say the same thing (docs/language.md). Which family member, or
# members, then stand for the word in a given model is the model's business
# (:meth:`langboot.bn.WordAffordanceModel.words`).

#: Word families: a lemma -> the vocabulary words that say it (every form of one verb,
#: one effect, or the word itself for nouns and adjectives).
FAMILIES: Mapping[str, tuple[str, ...]] = _frozen({
    **{verb: tuple(INFLECTIONS[verb]) for verbs in VERBS.values() for verb in verbs},
    "roll": ("rolls", "rolling"), "slide": ("slides", "sliding"), "rise": ("rises", "rising"),
    "fall": ("falls", "falling"), "move": ("moves", "moving"),
    **{w: (w,) for w in SIZE_ADJECTIVES + COLOR_ADJECTIVES + SHAPE_NOUNS + ("still", "inert")},
})
#: The other forms people say for each lemma, written out (no inflection rules to get
#: wrong): base forms, the inflections the vocabulary lacks, plurals, and synonyms with
#: their inflections. The synonyms are our own choice (docs/language.md): lifting an
#: object is what makes it rise, dropping it what makes it fall.
OTHER_FORMS: Mapping[str, tuple[str, ...]] = _frozen({
    "grasp": ("grasp", "grab", "grabs", "grabbed", "grabbing"),
    "pick": ("pick",), "tap": ("tap",), "push": ("push",), "touch": ("touch",), "poke": ("poke",),
    "roll": ("roll", "rolled"), "slide": ("slide", "slid"), "move": ("move", "moved"),
    "rise": ("rise", "rose", "risen", "lift", "lifts", "lifted", "lifting", "raise", "raises", "raised", "raising"),
    "fall": ("fall", "fell", "fallen", "drop", "drops", "dropped", "dropping"),
    "ball": ("balls",), "sphere": ("spheres",), "box": ("boxes",), "cube": ("cubes",), "square": ("squares",),
    "big": ("large",), "small": ("little",),
})
#: Phrases of several words -> the lemma they mean (the words are said in this order).
PHRASES: Mapping[tuple[str, ...], str] = _frozen({
    ("pick", "up"): "pick", ("lift", "up"): "rise", ("knock", "over"): "tap",
})
#: Words of instructions that refer to nothing the robot perceives and are not in the
#: vocabulary: articles, pronouns, particles, politeness. They are known (no "did you
#: mean"), carry no evidence and are listed as ignored.
INSTRUCTION_FUNCTION_WORDS: frozenset[str] = frozenset({
    "a", "an", "it", "them", "this", "that", "please", "make", "let", "can", "could", "would", "you", "to",
    "up", "now", "then", "one", "object",
})


def _word_forms() -> Mapping[str, str]:
    forms: dict[str, str] = {}
    for lemma, family in FAMILIES.items():
        for form in (lemma, *family, *OTHER_FORMS.get(lemma, ())):
            if forms.get(form, lemma) != lemma:
                raise AssertionError(f"the form {form!r} names both {forms[form]!r} and {lemma!r}")
            forms[form] = lemma
    return forms


#: Every known form of a word (base form, inflection, plural, synonym) -> its lemma
#: (a key of :data:`FAMILIES`). Vocabulary words map to their own family's lemma.
WORD_FORMS: Mapping[str, str] = _frozen(_word_forms())


def family_of(form: str | tuple[str, ...]) -> tuple[str, ...]:
    """The vocabulary words a form or phrase stands for (empty when unknown).

    Examples
    --------
    >>> family_of("tap")
    ('taps', 'tapped', 'tapping')
    >>> family_of(("pick", "up"))
    ('picks', 'picked', 'picking')
    >>> family_of("lifted")
    ('rises', 'rising')
    """
    lemma = PHRASES.get(form) if isinstance(form, tuple) else WORD_FORMS.get(form)
    return FAMILIES[lemma] if lemma is not None else ()
