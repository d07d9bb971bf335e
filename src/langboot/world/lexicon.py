"""The words of the description grammar and what they mean in the world (METHOD section 9).

Shared by the describer (:mod:`langboot.language.describer`) and by the ground truth of
the built-in instructions (:mod:`langboot.world.instructions`).
"""

from __future__ import annotations

from collections.abc import Mapping

AGENTS: tuple[tuple[str, ...], ...] = (("the", "robot"), ("he",), ("baltazar",))

#: Verbs of each action (METHOD section 9).
VERBS: Mapping[str, tuple[str, ...]] = {"grasp": ("grasp", "pick"), "tap": ("tap", "push"),
                                        "touch": ("touch", "poke")}
#: Inflections: verb -> (present 3rd person, past participle, gerund).
INFLECTIONS: Mapping[str, tuple[str, str, str]] = {
    "grasp": ("grasps", "grasped", "grasping"), "pick": ("picks", "picked", "picking"),
    "tap": ("taps", "tapped", "tapping"), "push": ("pushes", "pushed", "pushing"),
    "touch": ("touches", "touched", "touching"), "poke": ("pokes", "poked", "poking"),
}
#: The action forms: "<verb>s", four past forms ([has] [just] <verb>ed), "is <verb>ing".
FORMS: tuple[str, ...] = ("s", "ed", "has ed", "just ed", "has just ed", "is ing")

COLOR_WORDS: Mapping[str, str] = {"green1": "green", "green2": "green", "yellow": "yellow", "blue": "blue"}
SIZE_WORDS: Mapping[str, str | None] = {"small": "small", "medium": None, "big": "big"}
NOUNS: Mapping[str, tuple[str, ...]] = {"circle": ("sphere", "ball"), "box": ("cube", "box", "square")}
EFFECT_PHRASES: Mapping[str, tuple[tuple[str, ...], ...]] = {
    "still": (("is", "still"), ("is", "inert")),
    "rises": (("rises",), ("is", "rising"), ("moves",), ("is", "moving")),
    "rolls": (("rolls",), ("is", "rolling"), ("moves",), ("is", "moving")),
    "slides": (("slides",), ("is", "sliding"), ("moves",), ("is", "moving")),
    "falls": (("falls",), ("is", "falling")),
}
#: What each effect word can mean: "moves" covers rising, rolling and sliding.
EFFECT_WORD_CONCEPTS: Mapping[str, frozenset[str]] = {
    "still": frozenset({"still"}), "inert": frozenset({"still"}),
    "rises": frozenset({"rises"}), "rising": frozenset({"rises"}),
    "rolls": frozenset({"rolls"}), "rolling": frozenset({"rolls"}),
    "slides": frozenset({"slides"}), "sliding": frozenset({"slides"}),
    "falls": frozenset({"falls"}), "falling": frozenset({"falls"}),
    "moves": frozenset({"rises", "rolls", "slides"}), "moving": frozenset({"rises", "rolls", "slides"}),
}
#: Words that refer to nothing the robot perceives: the agent's names, articles, auxiliaries
#: and time words. ("is" is an auxiliary too, but the grammar makes it always present when
#: the object is still, so it does carry information in these descriptions.)
NON_REFERENTIAL: frozenset[str] = frozenset({"the", "robot", "he", "baltazar", "has", "just"})

#: Each verb form -> its action.
WORD_ACTION: Mapping[str, str] = {
    form: action for action, verbs in VERBS.items() for v in verbs for form in INFLECTIONS[v]
}
