"""Built-in verbal instructions whose ground truth follows from the world's rules.

The paper evaluates its model on instructions judged by five people (docs/method.md#evaluation).
For the simulated world the judgement is derived from the rules instead, so that it
can be trusted without judges: :func:`ground_truth` turns an instruction into the set
of compatible values of Action, Color, Shape and Size:

1. Words constrain their node directly: a verb its action (docs/method.md#descriptions: grasp,
   pick -> grasp; tap, push -> tap; touch, poke -> touch), "green" both greens,
   "small"/"big" their size, a noun its shape. Several words of one node (a
   contradictory instruction such as "taps the small big") allow each of them.
   Words of no node (the, is, and, the agent's names, ...) constrain nothing.
2. Effect words ("rises", "rolling", "moves", ...) keep the (action, object) cells where
   the rules make that effect possible (probability above
   :data:`~langboot.world.rules.POSSIBLE`): "rolling the ball" is a tap on a ball.
3. If no cell remains the request is impossible ("rolls the big box": boxes do not
   roll). Then, as people do, the instruction's object is kept and the action is the
   one that brings the effect on some object ("rolls" -> tap).

The compatible set C is the outer product of each node's compatible values (that is
what the judgement layout can hold), stored as 5 votes out of 5 judges (compatible) or
0 (not).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping

import numpy as np

from langboot.data import Instructions, tokenize
from langboot.data.lexicon import WORD_ACTION, WORD_COLORS, WORD_EFFECTS, WORD_SHAPE, WORD_SIZES
from langboot.data.schema import QUERY_NODES
from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES, PAPER_VOCABULARY
from langboot.errors import UnknownValueError
from langboot.world.rules import ACTIONS, COLORS, SHAPES, SIZES, WorldRules

#: Our own instructions, of the paper's kinds, with their kind.
BUILTIN_INSTRUCTIONS: tuple[tuple[str, str], ...] = (
    # complete: action and every object feature that has a word
    ("taps the small green box", "complete"),
    ("picks the small yellow ball", "complete"),
    ("touches the big blue sphere", "complete"),
    ("pushes the big yellow cube", "complete"),
    ("grasping the small blue square", "complete"),
    ("pokes the big green ball", "complete"),
    ("tapped the small yellow sphere", "complete"),
    ("picks the big green box", "complete"),
    ("baltazar pushes the small blue ball", "complete"),
    ("the robot touches the small green cube", "complete"),
    # incomplete: some features left open
    ("grasps the ball", "incomplete"),
    ("pushes the yellow", "incomplete"),
    ("touches the small", "incomplete"),
    ("taps the blue cube", "incomplete"),
    ("picks the big", "incomplete"),
    ("pokes the green", "incomplete"),
    ("tapping the sphere", "incomplete"),
    ("grasped the yellow box", "incomplete"),
    ("touched the big square", "incomplete"),
    ("pushes the small ball", "incomplete"),
    ("he picks the green ball", "incomplete"),
    ("picks", "incomplete"),
    ("pushes", "incomplete"),
    ("pokes", "incomplete"),
    # effect: the robot must infer the action (and which objects allow the effect)
    ("rises the ball", "effect"),
    ("rolls the yellow", "effect"),
    ("slides the box", "effect"),
    ("rising the small cube", "effect"),
    ("rolling the big sphere", "effect"),
    ("sliding the green square", "effect"),
    ("moves the blue", "effect"),
    ("falls the big ball", "effect"),
    ("moving the small", "effect"),
    ("rises the yellow square", "effect"),
    ("moves the big box", "effect"),
    ("rolling", "effect"),
    ("sliding", "effect"),
    ("rising", "effect"),
    ("the green ball is falling", "effect"),
    ("the cube is still", "effect"),
    # impossible: the effect cannot happen to that object
    ("rolls the big box", "impossible"),
    ("rolling the green cube", "impossible"),
    ("slides the yellow ball", "impossible"),
    ("rises the big ball", "impossible"),
    ("slides the big square", "impossible"),
    ("sliding the small sphere", "impossible"),
    # property only: any action on objects with that property
    ("yellow", "property"),
    ("green", "property"),
    ("big", "property"),
    ("ball", "property"),
    ("square", "property"),
    ("the big ball", "property"),
    ("green sphere", "property"),
    ("yellow cube", "property"),
    ("small box", "property"),
    # contradictory: two values of one node
    ("taps the small big", "contradictory"),
    ("grasps the blue yellow ball", "contradictory"),
    ("pokes the ball box", "contradictory"),
)

def ground_truth(text: str, rules: WorldRules | None = None) -> dict[str, frozenset[str]]:
    """Compatible values of Action, Color, Shape, Size for an instruction (see module doc).

    Raises
    ------
    UnknownValueError
        For a word outside the paper's vocabulary.
    """
    rules = WorldRules() if rules is None else rules
    words = tokenize(text)
    allowed: dict[str, set[str]] = {n: set() for n in QUERY_NODES}
    effects: frozenset[str] | None = None
    for w in words:
        if w not in PAPER_VOCABULARY:
            raise UnknownValueError("word", w, PAPER_VOCABULARY, context=f"in instruction {text!r}")
        if w in WORD_ACTION:
            allowed["Action"].add(WORD_ACTION[w])
        elif w in WORD_COLORS:
            allowed["Color"].update(WORD_COLORS[w])
        elif w in WORD_SIZES:
            allowed["Size"].update(WORD_SIZES[w])
        elif w in WORD_SHAPE:
            allowed["Shape"].add(WORD_SHAPE[w])
        elif w in WORD_EFFECTS:
            c = WORD_EFFECTS[w]
            effects = c if effects is None else (effects & c or effects | c)
    full = {"Action": ACTIONS, "Color": COLORS, "Shape": SHAPES, "Size": SIZES}
    domain = {n: tuple(v for v in full[n] if not allowed[n] or v in allowed[n]) for n in QUERY_NODES}
    cells = list(itertools.product(*(domain[n] for n in QUERY_NODES)))
    if effects is not None:
        feasible = [c for c in cells if any(rules.possible(c[0], c[2], c[3], e) for e in effects)]
        if feasible:
            cells = feasible
        else:
            able = tuple(a for a in domain["Action"]
                         if any(rules.possible(a, s, z, e) for s in SHAPES for z in SIZES for e in effects))
            cells = list(itertools.product(*((able or domain["Action"],) + tuple(domain[n] for n in QUERY_NODES[1:]))))
    return {n: frozenset(c[i] for c in cells) for i, n in enumerate(QUERY_NODES)}


def is_impossible(text: str, rules: WorldRules | None = None) -> bool:
    """Whether the instruction asks for an effect its object cannot show under the rules."""
    rules = WorldRules() if rules is None else rules
    words = tokenize(text)
    effect_words = [w for w in words if w in WORD_EFFECTS]
    if not effect_words:
        return False
    without = " ".join(w for w in words if w not in WORD_EFFECTS)
    base = ground_truth(without, rules) if without else {n: frozenset(PAPER_AFFORDANCE_VALUES[n]) for n in QUERY_NODES}
    concepts = frozenset().union(*(WORD_EFFECTS[w] for w in effect_words))
    return not any(
        rules.possible(a, s, z, e)
        for a in base["Action"] for s in base["Shape"] for z in base["Size"] for e in concepts
    )


def make_instructions(
    texts: tuple[str, ...] | None = None, rules: WorldRules | None = None, *, n_judges: int = 5
) -> Instructions:
    """Instructions with ground truth from the rules, in the layout of the judgements file.

    Parameters
    ----------
    texts : tuple of str, optional
        Default: the built-in set :data:`BUILTIN_INSTRUCTIONS`.
    rules : WorldRules, optional
    n_judges : int
        Votes of a compatible value (all judges agree); incompatible values get 0.
    """
    texts = tuple(t for t, _ in BUILTIN_INSTRUCTIONS) if texts is None else tuple(texts)
    columns = tuple((n, v) for n in QUERY_NODES for v in PAPER_AFFORDANCE_VALUES[n])
    votes = np.zeros((len(texts), len(columns)), dtype=np.int64)
    for i, t in enumerate(texts):
        truth = ground_truth(t, rules)
        for j, (n, v) in enumerate(columns):
            votes[i, j] = n_judges if v in truth[n] else 0
    return Instructions(texts, columns, votes, n_judges)


def kinds() -> Mapping[str, str]:
    """The kind of each built-in instruction (complete, incomplete, effect, ...)."""
    return dict(BUILTIN_INSTRUCTIONS)
