"""Soft and hard accuracy of posteriors against compatible sets (docs/method.md#evaluation).

The arithmetic of the paper's evaluation, with no knowledge of where the posteriors or
the compatible sets come from: :func:`langboot.evaluation.evaluate` uses it on judged
instructions, :meth:`WordAffordanceModel.score <langboot.bn.model.WordAffordanceModel.score>`
too (so the estimator can score itself for scikit-learn without the ``evaluation``
package, which sits above ``bn``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from langboot.data.dataset import Dataset
from langboot.data.schema import QUERY_NODES


def score_posteriors(posteriors: np.ndarray, compatible: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Soft and hard scores of posteriors of shape (B, ...) against masks of that shape.

    The soft score is the posterior mass on the compatible set. The hard prediction is
    the first maximum in row-major order over (Action, Color, Shape, Size); an all-zero
    posterior therefore predicts the first cell (grasp, green1, circle, small), as the
    reference implementation did.

    Examples
    --------
    >>> p = np.array([[0.7, 0.2, 0.1], [0.2, 0.3, 0.5]])
    >>> c = np.array([[False, True, True], [True, False, False]])
    >>> score_posteriors(p, c)
    (array([0.3, 0.2]), array([0., 0.]))
    """
    B = posteriors.shape[0]
    flat_p = posteriors.reshape(B, -1)
    flat_c = compatible.reshape(B, -1)
    soft = (flat_p * flat_c).sum(axis=1)
    best = flat_p.argmax(axis=1)
    hard = flat_c[np.arange(B), best].astype(np.float64)
    return soft, hard


def own_cells(dataset: Dataset, nodes: Sequence[str] = QUERY_NODES) -> np.ndarray:
    """Each example's own configuration of ``nodes`` as a one-cell compatible set.

    A description judged by what happened: the compatible set of its words is the action
    and object of its experiment, nothing else.

    Returns
    -------
    ndarray of bool, shape (n_examples, card(nodes[0]), ..., card(nodes[-1]))
    """
    schema = dataset.schema
    shape = tuple(schema[n].cardinality for n in nodes)
    out = np.zeros((len(dataset), *shape), dtype=bool)
    out[(np.arange(len(dataset)), *dataset.columns(nodes).T)] = True
    return out
