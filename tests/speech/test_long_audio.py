"""The recognizer's cost is bounded: lattices only where affordable, long audio refused."""

from __future__ import annotations

import numpy as np
import pytest

from langboot import limits
from langboot._json import to_jsonable
from langboot.errors import LimitExceededError


@pytest.fixture(scope="module")
def spoken():
    from langboot.speech import EspeakSynthesizer

    return EspeakSynthesizer(voice="en-us+m3", wpm=170, snr_db=None, seed=0).synthesize("the robot grasps the ball")


@pytest.fixture(scope="module")
def recognizer():
    from langboot.speech.recognizer import PocketsphinxRecognizer

    return PocketsphinxRecognizer(n_best=5, lattice=True)


def test_no_lattice_beyond_max_lattice_seconds(spoken, recognizer):
    full = recognizer.recognize(spoken)
    assert full.confidences is not None and full.note is None
    with limits.override(max_lattice_seconds=0.5):
        short = recognizer.recognize(spoken)
    assert short.confidences is None and short.nbest == [(short.words, 1.0)]
    assert "max_lattice_seconds" in short.note and short.words == full.words
    assert to_jsonable(short)["note"] == short.note


def test_a_three_minute_recording_is_refused_at_once(spoken, recognizer):
    long = np.tile(spoken, int(np.ceil(180 * 16000 / spoken.size)))[: 180 * 16000]
    with pytest.raises(LimitExceededError, match="180.0 exceeds the limit max_audio_seconds"):
        recognizer.recognize(long)
