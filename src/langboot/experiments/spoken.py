"""Spoken instructions: recognize, rescore the N-best list with the objects on the table
(paper eq. 3), and pick the hypothesis to follow."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from langboot.bn.model import WordAffordanceModel
from langboot.tasks import Hypothesis, RescoreResult, TableObject, rescore


@dataclass(frozen=True)
class SpokenInstruction:
    """What was heard, the N-best list, its rescoring in context, and the text to follow."""

    heard: str
    nbest: tuple[Hypothesis, ...]
    rescored: RescoreResult
    text: str
    note: str | None = None  # e.g. audio too long for a lattice: answered from the 1-best


def interpret_audio(
    model: WordAffordanceModel, objects: Sequence[TableObject], path: str | Path, *, lattice: bool = True,
    n_best: int = 10,
) -> SpokenInstruction:
    """Recognize ``path`` and pick the N-best hypothesis that best fits the table.

    The lattice (N-best list) is used only for audio up to the ``max_lattice_seconds``
    limit; longer audio is answered from the 1-best, and the result's ``note`` says so.
    """
    from langboot.speech import recognize_file

    rec = recognize_file(path, lattice=lattice, n_best=n_best)
    nbest = [(" ".join(words), float(p)) for words, p in rec.nbest if words] or [(" ".join(rec.words), 1.0)]
    result = rescore(model, list(objects), nbest)
    best = result.best
    text = best.hypothesis.text if best is not None else nbest[0][0]
    return SpokenInstruction(" ".join(rec.words), tuple(Hypothesis(w, p) for w, p in nbest),
                             result, text, rec.note or None)
