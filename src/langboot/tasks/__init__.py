"""Uses of the learned model: instruction following and N-best rescoring (docs/method.md#tasks)."""

from langboot.tasks.instruct import (
    ActionChoice,
    InstructionResult,
    action_object_table,
    follow_instruction,
)
from langboot.tasks.objects import TableObject
from langboot.tasks.rescore import Hypothesis, RescoreResult, rescore, word_probabilities

__all__ = [
    "ActionChoice",
    "Hypothesis",
    "InstructionResult",
    "RescoreResult",
    "TableObject",
    "action_object_table",
    "follow_instruction",
    "rescore",
    "word_probabilities",
]
