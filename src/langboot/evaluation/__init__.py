"""Evaluation on judged instructions (METHOD section 7)."""

from langboot.evaluation.accuracy import Evaluation, evaluate, score_posteriors

__all__ = ["Evaluation", "evaluate", "score_posteriors"]
