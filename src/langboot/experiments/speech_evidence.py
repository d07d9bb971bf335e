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

Both are scored with the soft and hard accuracy of METHOD section 7.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from langboot._parallel import check_n_jobs
from langboot.bn.model import WordAffordanceModel
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.evaluation.accuracy import evaluate
from langboot.speech.corpus import (
    BuildSettings,
    ProgressCallback,
    Utterance,
    confidence_matrix,
    recognize_texts,
)
from langboot.speech.scoring import word_accuracy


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
    return recognize_texts(texts, voices, settings, cache_dir=cache_dir, n_jobs=n_jobs, progress=progress)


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
) -> dict:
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
    dict
        ``{"learning": {"bags": {soft, hard}, "confidences": {soft, hard}},
        "inference": {name: {"typed": ..., "one_best": ..., "confidences": ...}},
        "heard_word_accuracy": ...}``.
    """
    out: dict = {"learning": {}}
    hard = WordAffordanceModel().fit(recognized)
    soft = WordAffordanceModel().fit(recognized, word_confidences=recognized_confidences)
    out["learning"]["bags"] = evaluate(hard, instructions).to_dict()
    out["learning"]["confidences"] = evaluate(soft, instructions).to_dict()
    out["learning"]["arcs"] = {"bags": len(hard.structure_.arcs), "confidences": len(soft.structure_.arcs)}
    if heard is not None:
        if len(heard) != n_voices * len(instructions):
            raise ValueError(f"expected {n_voices * len(instructions)} heard instructions, got {len(heard)}")
        words = recognized.schema.word_names
        one_best = _tile(instructions, [" ".join(u.recognition.words) for u in heard], n_voices)
        conf = confidence_matrix(heard, words)
        out["inference"] = {}
        for name, ds in training.items():
            m = WordAffordanceModel().fit(ds)
            out["inference"][name] = {
                "typed": evaluate(m, instructions).to_dict(),
                "one_best": evaluate(m, one_best).to_dict(),
                "confidences": evaluate(m, one_best, word_confidences=conf).to_dict(),
            }
        acc = word_accuracy([u.text.split() for u in heard], [list(u.recognition.words) for u in heard])
        out["heard_word_accuracy"] = acc.accuracy
    return out
