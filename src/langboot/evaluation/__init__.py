"""Evaluation on judged instructions (docs/method.md#evaluation)."""

from langboot.evaluation.accuracy import Evaluation, evaluate, score_posteriors

__all__ = ["Evaluation", "evaluate", "score_posteriors"]
