"""Word confidences as soft evidence: certain confidences reproduce the hard results."""

from __future__ import annotations

import numpy as np
import pytest

from langboot.experiments.speech_evidence import hear_instructions, word_evidence_experiment
from langboot.speech.corpus import BuildSettings, Utterance
from langboot.speech.recognizer import Recognition


def test_certain_confidences_equal_hard_bags(corpus):
    recognized = corpus.recognized
    words = recognized.schema.word_names
    ins = corpus.instructions
    # Heard = typed, with certain confidences (1 for each word said, 0 otherwise).
    heard = []
    for i, t in enumerate(ins.texts):
        said = set(t.split())
        heard.append(Utterance(i, "v", t, Recognition(tuple(t.split()), [(tuple(t.split()), 1.0)],
                                                        {w: float(w in said) for w in words}), "k"))
    res = word_evidence_experiment(
        ins, {"labeled": corpus.labeled}, recognized, recognized.word_matrix.astype(float), heard, n_voices=1
    )
    assert res.learning.bags == res.learning.confidences
    inf = res.inference["labeled"]
    assert inf.typed == inf.one_best
    assert inf.confidences.soft == pytest.approx(inf.typed.soft, abs=1e-12)
    assert inf.confidences.hard == inf.typed.hard
    assert res.heard_word_accuracy == 1.0


def test_uncertain_confidences_change_the_learned_model(corpus):
    recognized = corpus.recognized
    conf = np.clip(recognized.word_matrix * 0.7 + 0.05, 0, 1)
    res = word_evidence_experiment(corpus.instructions, {}, recognized, conf)
    assert res.learning.bags != res.learning.confidences
    assert res.inference is None


def test_hearing_needs_lattices(corpus):
    with pytest.raises(ValueError, match="needs lattices"):
        hear_instructions(corpus.instructions, BuildSettings(lattice=False))
