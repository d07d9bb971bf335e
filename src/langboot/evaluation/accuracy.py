"""Soft and hard prediction accuracy on judged instructions (docs/method.md#evaluation).

The arithmetic (:func:`score_posteriors`) lives in :mod:`langboot.bn.accuracy`, where the
estimator's own ``score`` method uses it too; it is re-exported here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from langboot.bn.accuracy import score_posteriors
from langboot.bn.model import WordAffordanceModel
from langboot.data.instructions import Instructions
from langboot.data.schema import QUERY_NODES


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Scores of one model on a set of instructions.

    Attributes
    ----------
    soft_scores : ndarray of shape (n_instructions,)
        Posterior mass on the compatible set C.
    hard_scores : ndarray of shape (n_instructions,)
        1 if the most probable cell is in C.
    impossible : ndarray of shape (n_instructions,), bool
        Evidence of probability zero (all-zero posterior, docs/method.md#impossible).
    posteriors : ndarray of shape (n_instructions, 3, 4, 2, 3)
    """

    soft_scores: np.ndarray
    hard_scores: np.ndarray
    impossible: np.ndarray
    posteriors: np.ndarray

    @property
    def soft(self) -> float:
        """Soft prediction accuracy: the mean of ``soft_scores``."""
        return float(self.soft_scores.mean())

    @property
    def hard(self) -> float:
        """Hard prediction accuracy: the mean of ``hard_scores``."""
        return float(self.hard_scores.mean())


def evaluate(
    model: WordAffordanceModel,
    instructions: Instructions,
    *,
    word_confidences: np.ndarray | None = None,
) -> Evaluation:
    """Score ``model`` on judged instructions, all in one batched query.

    Parameters
    ----------
    word_confidences : ndarray of shape (n_instructions, n_words), optional
        Score heard instructions: the probability that each word was said (soft
        evidence, see :meth:`WordAffordanceModel.posterior_batch`) instead of the
        instruction's text.
    """
    schema = model.schema_
    if word_confidences is None:
        post = model.posterior_batch(QUERY_NODES, list(instructions.texts))
    else:
        post = model.posterior_batch(QUERY_NODES, [""] * len(instructions), word_confidences=word_confidences)
    compatible = instructions.compatible_masks(schema, QUERY_NODES)
    soft, hard = score_posteriors(post.probabilities, compatible)
    return Evaluation(soft, hard, post.impossible, post.probabilities)
