# The public API as type checkers and IDEs see it; at run time langboot/__init__.py
# loads each name on first use (PEP 562). Keep the two in step (tests/test_public_api.py).
from langboot import limits as limits
from langboot.bn.model import WordAffordanceModel as WordAffordanceModel
from langboot.data import Dataset as Dataset
from langboot.data import Schema as Schema
from langboot.data import read_corpus as read_corpus
from langboot.evaluation import evaluate as evaluate
from langboot.language.describer import describe_experiments as describe
from langboot.tasks.context import NBest as NBest
from langboot.tasks.instruct import follow_instruction as follow_instruction
from langboot.tasks.iterative import IterativeLearner as IterativeLearner
from langboot.tasks.rescore import rescore as rescore
from langboot.world.simulator import simulate as simulate

__version__: str

__all__ = [
    "Dataset",
    "IterativeLearner",
    "NBest",
    "Schema",
    "WordAffordanceModel",
    "describe",
    "evaluate",
    "follow_instruction",
    "limits",
    "read_corpus",
    "rescore",
    "simulate",
]
