"""Uses of the learned model: instruction following and N-best rescoring (docs/method.md#tasks)."""

from langboot.tasks.instruct import (
    ActionChoice,
    InstructionResult,
    action_object_table,
    follow_instruction,
)
from langboot.tasks.objects import TableObject
from langboot.tasks.perceive import EffectNaming, name_effect
from langboot.tasks.rescore import (
    Hypothesis,
    ObjectProbability,
    RescoreResult,
    ScoredHypothesis,
    rescore,
    word_probabilities,
)

__all__ = [
    "ActionChoice",
    "EffectNaming",
    "Hypothesis",
    "InstructionResult",
    "ObjectProbability",
    "RescoreResult",
    "ScoredHypothesis",
    "TableObject",
    "action_object_table",
    "follow_instruction",
    "name_effect",
    "rescore",
    "word_probabilities",
]
