"""Word confidences as soft evidence, for learning and for inference (beyond the paper).

The paper flattens the recognizer's 1-best output to a bag of words: a word is either
heard (hard evidence w = 1) or not. A lattice gives more: the posterior probability
``c`` that each word was said. This module measures whether using it helps, in both
places it can enter:

- **learning**: train on expected counts (each description's word node observed as
  ``[1 - c, c]``) instead of the 1-best bags;
- **inference**: hear the judged instructions spoken (each by every voice), and enter
  each word as soft evidence ``[1 - c, 1]`` (said with probability ``c``, otherwise
  not evidence, the paper's convention for words not said) instead of the 1-best words.

Both are scored with the soft and hard accuracy of docs/method.md#evaluation.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from langboot._parallel import check_n_jobs
from langboot.bn.model import WordAffordanceModel
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.evaluation.accuracy import Evaluation, evaluate
from langboot.speech.corpus import (
    BuildSettings,
    ProgressCallback,
    Utterance,
    confidence_matrix,
    recognize_texts,
)
from langboot.speech.scoring import word_accuracy


@dataclass(frozen=True)
class Accuracy:
    """Soft and hard accuracy on the judged instructions (docs/method.md#evaluation)."""

    soft: float
    hard: float

    @classmethod
    def of(cls, ev: Evaluation) -> Accuracy:
        """Soft and hard accuracy of an evaluation."""
        return cls(ev.soft, ev.hard)


@dataclass(frozen=True)
class LearningComparison:
    """Networks learned on the 1-best bags and on the word confidences, scored on typed instructions."""

    bags: Accuracy
    confidences: Accuracy
    arcs: Mapping[str, int]  # "bags" / "confidences" -> number of arcs


@dataclass(frozen=True)
class InferenceComparison:
    """One network scored on the typed instructions, their 1-best words and their word confidences."""

    typed: Accuracy
    one_best: Accuracy
    confidences: Accuracy


@dataclass(frozen=True)
class EvidenceResult:
    """Word confidences against 1-best bags, in learning and (optionally) in inference."""
    learning: LearningComparison
    inference: Mapping[str, InferenceComparison] | None = None
    heard_word_accuracy: float | None = None


def hear_instructions(
    instructions: Instructions,
    settings: BuildSettings,
    *,
    cache_dir: str | Path | None = None,
    n_jobs: int | None = -1,
    progress: ProgressCallback | None = None,
) -> list[Utterance]:
    """Every instruction spoken by every voice of ``settings`` and recognized (cached).

    Returns utterances voice-major: all instructions by the first voice, then the next.
    ``settings.lattice`` must be true (confidences are needed). ``n_jobs``: joblib's
    convention (:mod:`langboot._parallel`), -1 = all cores.
    """
    n_jobs = check_n_jobs(n_jobs, "hear_instructions")
    if not settings.lattice:
        raise ValueError("hearing instructions for soft evidence needs lattices: BuildSettings(lattice=True)")
    texts = [t for _ in settings.voices for t in instructions.texts]
    voices = [v for v in settings.voices for _ in instructions.texts]
    return recognize_texts(texts, voices, settings, cache_dir=cache_dir, n_jobs=1 if n_jobs is None else n_jobs,
                           progress=progress)


def _tile(instructions: Instructions, texts: Sequence[str], times: int) -> Instructions:
    return Instructions(
        tuple(texts), instructions.columns, np.tile(instructions.votes, (times, 1)), instructions.n_judges
    )


def word_evidence_experiment(
    instructions: Instructions,
    training: dict[str, Dataset],
    recognized: Dataset,
    recognized_confidences: np.ndarray,
    heard: Sequence[Utterance] | None = None,
    n_voices: int = 1,
) -> EvidenceResult:
    """Hard bags against word confidences, in learning and in inference.

    Parameters
    ----------
    instructions : Instructions
        The judged instructions (typed).
    training : mapping name -> Dataset
        Training sets for the inference comparison (e.g. labeled, recognized).
    recognized : Dataset
        The recognizer's 1-best bags of the training descriptions.
    recognized_confidences : ndarray of shape (len(recognized), n_words)
        Word posteriors of the same descriptions, row-aligned with ``recognized``.
    heard : sequence of Utterance, optional
        The instructions spoken and recognized (:func:`hear_instructions`), voice-major.
    n_voices : int
        Voices in ``heard``.

    Returns
    -------
    EvidenceResult
    """
    hard = WordAffordanceModel().fit(recognized)
    soft = WordAffordanceModel().fit(recognized, word_confidences=recognized_confidences)
    learning = LearningComparison(Accuracy.of(evaluate(hard, instructions)), Accuracy.of(evaluate(soft, instructions)),
                                  {"bags": len(hard.structure_.arcs), "confidences": len(soft.structure_.arcs)})
    if heard is None:
        return EvidenceResult(learning)
    if len(heard) != n_voices * len(instructions):
        raise ValueError(f"expected {n_voices * len(instructions)} heard instructions, got {len(heard)}")
    words = recognized.schema.word_names
    one_best = _tile(instructions, [" ".join(u.recognition.words) for u in heard], n_voices)
    conf = confidence_matrix(heard, words)
    inference = {}
    for name, ds in training.items():
        m = WordAffordanceModel().fit(ds)
        inference[name] = InferenceComparison(
            Accuracy.of(evaluate(m, instructions)), Accuracy.of(evaluate(m, one_best)),
            Accuracy.of(evaluate(m, one_best, word_confidences=conf)))
    acc = word_accuracy([u.text.split() for u in heard], [list(u.recognition.words) for u in heard])
    return EvidenceResult(learning, inference, acc.accuracy)
