"""The paper's variables and vocabulary (docs/method.md#variables) and word-to-concept groups."""

from __future__ import annotations

import re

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


def tokenize(text: str) -> list[str]:
    """Lower-case word tokens of a typed or recognized utterance (punctuation dropped)."""
    return _TOKEN.findall(text.lower())
