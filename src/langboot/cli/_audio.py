"""Spoken instructions: recognize, rescore the N-best list in context (eq. 3)."""

from __future__ import annotations

from pathlib import Path

from langboot.bn.model import WordAffordanceModel
from langboot.errors import ExternalToolError


def interpret_audio(
    model: WordAffordanceModel, objects, path: Path, *, lattice: bool = True, n_best: int = 10
) -> tuple[str, dict]:
    """Recognize ``path`` and pick the N-best hypothesis that best fits the table.

    The lattice (N-best list) is used only for audio up to the ``max_lattice_seconds``
    limit; longer audio is answered from the 1-best, and the result's ``note`` says so.
    """
    try:
        from langboot.speech import recognize_file
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ExternalToolError(
            f"speech recognition is not available ({exc}); install it with: pip install 'langboot[speech]'"
        ) from None
    from langboot.tasks import rescore

    rec = recognize_file(path, lattice=lattice, n_best=n_best)
    nbest = [(" ".join(words), float(p)) for words, p in rec.nbest if words] or [(" ".join(rec.words), 1.0)]
    result = rescore(model, objects, nbest)
    best = result.best
    text = best.hypothesis.text if best is not None else nbest[0][0]
    return text, {
        "heard": " ".join(rec.words),
        **({"note": rec.note} if rec.note else {}),
        "nbest": [{"words": w, "p": p} for w, p in nbest],
        "rescored": result.to_dict(),
    }
