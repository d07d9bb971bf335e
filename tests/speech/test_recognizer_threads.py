"""One recognizer shared by threads: each thread decodes with its own pocketsphinx decoder,
so concurrent recognitions give exactly what serial ones give (no mocks)."""

from __future__ import annotations

import pickle
import threading

from langboot.speech import EspeakSynthesizer, PocketsphinxRecognizer

#: Short utterances in different voices and noise (seeded), so that their results differ.
UTTERANCES = (
    ("en-us+m3", 25, "the robot grasps the big green ball"),
    ("en-us+f3", 20, "he is tapping the yellow box and the box slides"),
    ("en-us+m3", 15, "baltazar has touched the small cube"),
)


def _audio():
    return [EspeakSynthesizer(voice=v, snr_db=snr, seed=k).synthesize(text)
            for k, (v, snr, text) in enumerate(UTTERANCES)]


def test_two_threads_decoding_at_once_give_the_serial_hypotheses(espeak, pocketsphinx):
    audio = _audio()
    # 1-best only: the lattice would cost 0.7 s a recognition, and it is read from the same decoder.
    shared = PocketsphinxRecognizer(lattice=False)
    serial = [shared.recognize(a) for a in audio]
    assert len({r.words for r in serial}) == len(serial)  # distinct results: a mix-up would show
    start = threading.Barrier(2)
    results: dict[str, list] = {}
    decoders: dict[str, int] = {}
    errors: list[BaseException] = []

    def decode(name: str, order: list[int]) -> None:
        try:
            start.wait(10)
            got = [(i, shared.recognize(audio[i])) for _ in range(3) for i in order]
            results[name] = sorted(got, key=lambda x: x[0])
            decoders[name] = id(shared._get_decoder()[0])
        except BaseException as exc:  # reported below, with the thread's name
            errors.append(exc)

    threads = [threading.Thread(target=decode, args=("forward", [0, 1, 2])),
               threading.Thread(target=decode, args=("backward", [2, 1, 0]))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not errors, errors
    expected = [(i, r) for i, r in enumerate(serial) for _ in range(3)]
    assert results["forward"] == expected and results["backward"] == expected
    assert len({*decoders.values(), id(shared._get_decoder()[0])}) == 3  # one decoder per thread


def test_a_pickled_recognizer_builds_its_own_decoder(espeak, pocketsphinx):
    audio = _audio()[0]
    rec = PocketsphinxRecognizer(lattice=False)
    first = rec.recognize(audio)
    copy = pickle.loads(pickle.dumps(rec))
    assert copy.recognize(audio) == first and copy.settings == rec.settings
