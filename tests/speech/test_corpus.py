"""The corpus builder: outputs in the authors' layout, cache, resume, parallel = serial."""

from __future__ import annotations

import json

import numpy as np
import pytest

from langboot._json import to_jsonable
from langboot.data import read_corpus
from langboot.speech.corpus import (
    RECOGNIZED_NAME,
    BuildSettings,
    Cache,
    assign_voices,
    build_corpus,
    confidence_matrix,
    read_utterances,
)

N = 6


@pytest.fixture(scope="module")
def small(corpus):
    return corpus.labeled.subset(range(N))


def test_voices_take_turns_over_each_experiments_descriptions():
    v = assign_voices(1270, ("m", "f"), 254)
    assert v.count("m") == v.count("f") == 635
    for e in range(254):
        assert {v[e + 254 * k] for k in range(5)} == {"m", "f"}
    assert assign_voices(5, ("m", "f")) == ["m", "f", "m", "f", "m"]


@pytest.mark.shared
def test_build_writes_a_recognized_corpus_and_reruns_from_cache(espeak, pocketsphinx, small, corpus, tmp_path):
    out = tmp_path / "out"
    first = build_corpus(small, out, settings=BuildSettings(), n_jobs=1, corpus=corpus)
    assert (first.n_computed, first.n_cached) == (N, 0)
    back = read_corpus(out)
    assert back.recognized_name == RECOGNIZED_NAME
    assert back.labeled == small
    assert back.recognized == first.recognized
    # Affordances are kept; words are the recognized 1-best, within the vocabulary.
    aff = list(small.schema.indices(small.schema.affordance_names))
    np.testing.assert_array_equal(back.recognized.data[:, aff], small.data[:, aff])
    for u, bag in zip(first.utterances, back.recognized.bags(), strict=True):
        assert bag == frozenset(u.recognition.words) & set(small.schema.word_names)
    assert back.instructions is not None and back.experiments is not None
    utts = read_utterances(out)
    assert [to_jsonable(u) for u in utts] == [to_jsonable(u) for u in first.utterances]
    meta = json.loads((out / "speech" / "settings.json").read_text())
    assert meta["settings"]["snr_db"] == 25.0

    again = build_corpus(small, out, settings=BuildSettings(), n_jobs=1, corpus=corpus)
    assert (again.n_computed, again.n_cached) == (0, N)
    assert [to_jsonable(u) for u in again.utterances] == [to_jsonable(u) for u in first.utterances]

    # A changed setting (noise level, recognizer) invalidates the cache.
    louder = build_corpus(small, out, settings=BuildSettings(snr_db=30.0), n_jobs=1)
    assert (louder.n_computed, louder.n_cached) == (N, 0)
    lattice = build_corpus(small.subset([0]), None, settings=BuildSettings(lattice=True), n_jobs=1,
                           cache_dir=out / "cache")
    assert lattice.n_computed == 1
    assert lattice.utterances[0].recognition.confidences is not None
    soft = confidence_matrix(lattice.utterances, small.schema.word_names)
    assert soft.shape == (1, 49) and ((soft > 0) & (soft <= 1)).all()
    with pytest.raises(ValueError, match="build with lattices"):
        confidence_matrix(first.utterances, small.schema.word_names)


@pytest.mark.shared
def test_interrupted_build_resumes_and_parallel_equals_serial(espeak, pocketsphinx, small, tmp_path):
    cache = tmp_path / "cache"
    calls = []

    def stop_after_three(done, total):
        calls.append(done)
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_corpus(small, None, n_jobs=1, cache_dir=cache, progress=stop_after_three)
    resumed = build_corpus(small, None, n_jobs=2, cache_dir=cache)
    assert (resumed.n_computed, resumed.n_cached) == (N - 3, 3)
    serial = build_corpus(small, None, n_jobs=1, cache_dir=tmp_path / "other")
    assert [to_jsonable(u) for u in resumed.utterances] == [to_jsonable(u) for u in serial.utterances]


def test_damaged_cache_entry_is_recomputed(tmp_path):
    c = Cache(tmp_path)
    c.put("ab" * 32, {"x": 1})
    assert c.get("ab" * 32) == {"x": 1}
    (tmp_path / "ab" / f"{'ab' * 32}.json").write_text("{half")
    assert c.get("ab" * 32) is None
    assert c.get("cd" * 32) is None


@pytest.mark.shared
def test_cached_audio_decodes_exactly_as_fresh_synthesis(espeak, pocketsphinx, tmp_path):
    from langboot.speech.audio import to_pcm16
    from langboot.speech.corpus import AudioCache, speak_and_recognize

    settings = BuildSettings()
    syn, rec = settings.synthesizer("en-us+f3"), settings.recognizer("en-us+f3")
    text = "baltazar is grasping the big green ball"
    fresh = syn.synthesize(text)
    cache = AudioCache(tmp_path)
    first = cache.speak(syn, text)
    (path,) = tmp_path.rglob("*.flac")
    again = cache.speak(syn, text)
    assert to_pcm16(first) == to_pcm16(again) == to_pcm16(fresh)  # what the decoder and bw read
    assert to_jsonable(speak_and_recognize(syn, rec, text, cache)) == to_jsonable(speak_and_recognize(syn, rec, text))
    path.write_bytes(b"not flac")  # a damaged entry is synthesized again
    assert to_pcm16(cache.speak(syn, text)) == to_pcm16(fresh)
    assert path.read_bytes()[:4] == b"fLaC"


def test_build_settings_are_validated():
    with pytest.raises(ValueError, match="at least one voice"):
        BuildSettings(voices=())
    with pytest.raises(ValueError, match="decoder of BuildSettings takes beam, .*; got 'bogus'"):
        BuildSettings(decoder={"bogus": 1.0})
    with pytest.raises(ValueError, match="decoder setting beam must be a positive number; got -1"):
        BuildSettings(decoder={"beam": -1})
    with pytest.raises(ValueError, match="adapt_decoder of BuildSettings takes beam, .*; got 'bogus'"):
        BuildSettings(adapt_decoder={"bogus": 1.0})
    assert BuildSettings(decoder={"beam": 1e-40, "maxhmmpf": 3000}).recognizer("en-us+m3").config == {
        "beam": 1e-40, "maxhmmpf": 3000
    }


def test_mllr_subset_rows_spread_evenly_over_each_voice():
    from langboot.speech.corpus import mllr_subset_rows

    voices = ["a", "b"] * 10
    rows = mllr_subset_rows(voices, 3)
    assert rows == [0, 1, 8, 9, 18, 19]  # first, middle, last of each voice's rows
    assert mllr_subset_rows(voices, 50) == list(range(20))  # more than there are: all
    assert mllr_subset_rows(voices, None) == list(range(20))
    with pytest.raises(ValueError, match="mllr_subset must be >= 1; got 0"):
        mllr_subset_rows(voices, 0)
    with pytest.raises(ValueError, match="n_jobs of build_corpus"):
        build_corpus(None, None, n_jobs=0)  # type: ignore[arg-type]
