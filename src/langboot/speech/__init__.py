"""Speech: speakers (espeak-ng), the recognizer (pocketsphinx), corpus building, scoring.

The chain of the paper's "recognized" condition, rebuilt with real components:
descriptions (:mod:`langboot.data.sentences`) are spoken by synthetic speakers
(:mod:`.synthesis`), recognized with a word-loop grammar (:mod:`.recognizer`), and
flattened to bags of words (:mod:`.corpus`); :mod:`.scoring` measures the recognizer
as in docs/method.md#speech.
"""

from langboot.speech.audio import AudioError, add_noise, load_audio, pink_noise, write_wav
from langboot.speech.recognizer import (
    PocketsphinxRecognizer,
    Recognition,
    Recognizer,
    build_dictionary,
    loop_grammar,
    recognize_file,
)
from langboot.speech.synthesis import DEFAULT_VOICES, EspeakSynthesizer, Synthesizer

__all__ = [
    "DEFAULT_VOICES", "AudioError", "EspeakSynthesizer", "PocketsphinxRecognizer",
    "Recognition", "Recognizer", "Synthesizer", "add_noise", "build_dictionary",
    "load_audio", "loop_grammar", "pink_noise", "recognize_file", "write_wav",
]
