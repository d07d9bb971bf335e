"""Refusals, the paper's rule beside the calibrated one (docs/refusal.md).

:func:`refusal_figures` judges the demo world's impossible and contradictory built-in
instructions, and its possible ones, without a table, under both rules:

* **exact zero** (the paper): refused when the posterior over (Action, Color, Shape,
  Size) given the words is all zero;
* **calibrated**: refused when no configuration's score reaches the threshold the model
  was calibrated with (verdict "impossible" of :func:`langboot.tasks.feasibility.judge`).
"""

from __future__ import annotations

from dataclasses import dataclass

from langboot.bn.model import WordAffordanceModel
from langboot.data.dataset import Dataset


@dataclass(frozen=True)
class RefusalFigures:
    """Refusals of one model under both rules.

    Attributes
    ----------
    source, model : str
        Where the training data came from and which network (with/without affordances).
    n_impossible, n_possible : int
    old_impossible, new_impossible : int
        Impossible requests refused (paper's rule, calibrated rule).
    old_possible, new_possible : int
        Possible requests refused.
    threshold : float
    refused_texts : tuple of str
        The impossible requests the calibrated rule refuses.
    """

    source: str
    model: str
    n_impossible: int
    n_possible: int
    old_impossible: int
    new_impossible: int
    old_possible: int
    new_possible: int
    threshold: float
    refused_texts: tuple[str, ...]


def refusal_figures(model: WordAffordanceModel, *, source: str, name: str,
                    dataset: Dataset | None = None) -> RefusalFigures:
    """Both rules on the built-in instructions (``dataset``: calibrate first when given)."""
    from langboot.evaluation import evaluate
    from langboot.experiments.iterate import impossible_instructions
    from langboot.tasks.feasibility import POSSIBLE, judge

    if dataset is not None:
        model.calibrate_refusal(dataset)
    imp, pos = impossible_instructions(), impossible_instructions(possible=True)

    def new(texts) -> list[bool]:
        return [judge(model, model.words(t).words).verdict != POSSIBLE for t in texts]

    new_imp = new(imp.texts)
    return RefusalFigures(
        source=source, model=name, n_impossible=len(imp), n_possible=len(pos),
        old_impossible=int(evaluate(model, imp).impossible.sum()), new_impossible=sum(new_imp),
        old_possible=int(evaluate(model, pos).impossible.sum()), new_possible=sum(new(pos.texts)),
        threshold=model.refusal_.threshold if model.refusal_ is not None else float("-inf"),
        refused_texts=tuple(t for t, r in zip(imp.texts, new_imp, strict=True) if r),
    )
