"""Unsupervised MLLR adaptation with the real Debian tools (sphinxtrain, sphinxbase-utils)."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from langboot._json import to_jsonable
from langboot.errors import DataFormatError
from langboot.speech import EspeakSynthesizer, PocketsphinxRecognizer
from langboot.speech.adaptation import (
    estimate_mllr,
    mixture_weights_from_sendump,
    prepare_model,
    read_sendump,
)
from langboot.speech.recognizer import model_dir
from langboot.speech.scoring import word_accuracy
from tests.speech.test_recognizer import SENTENCES


def _read_mixw(path):
    raw = path.read_bytes()
    end = raw.index(b"endhdr\n") + len(b"endhdr\n")
    assert raw[:3] == b"s3\n" and b"version 1.0" in raw[:end]
    (magic,) = struct.unpack_from("<I", raw, end)
    assert magic == 0x11223344
    n_sen, n_str, n_cw, n = struct.unpack_from("<IIII", raw, end + 4)
    assert n == n_sen * n_str * n_cw
    data = np.frombuffer(raw, dtype="<f4", offset=end + 20)
    assert data.size == n
    return data.reshape(n_sen, n_str, n_cw)


def test_mixture_weights_rebuilt_from_the_shipped_sendump(pocketsphinx, tmp_path):
    sendump = model_dir() / "en-us" / "sendump"
    q = read_sendump(sendump)
    assert q.shape == (3, 128, 5126)
    w = _read_mixw(mixture_weights_from_sendump(sendump, tmp_path / "mixture_weights"))
    assert w.shape == (5126, 3, 128)
    np.testing.assert_allclose(w.sum(axis=2), 1.0, rtol=1e-5)
    assert (w >= 0).all()
    # The largest weight of a senone is its smallest quantised negative log.
    np.testing.assert_array_equal(w[17, 1].argmax(), q[1, :, 17].argmin())


def test_truncated_sendump_is_refused(pocketsphinx, tmp_path):
    raw = (model_dir() / "en-us" / "sendump").read_bytes()
    (tmp_path / "sendump").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(DataFormatError, match="weights"):
        read_sendump(tmp_path / "sendump")


@pytest.mark.slow
def test_unsupervised_mllr_improves_clean_speech(espeak, adaptation_tools, tmp_path):
    # Clean espeak-ng speech is far from the model's training speech: a transform
    # estimated from the recognizer's own hypotheses (no transcripts) brings it closer.
    syn = EspeakSynthesizer(voice="en-us+m3")
    audio = [syn.synthesize(s) for s in SENTENCES]
    refs = [s.split() for s in SENTENCES]
    base = PocketsphinxRecognizer(lattice=False)
    hyps = [base.recognize(a).words for a in audio]
    before = word_accuracy(refs, hyps).accuracy
    model = prepare_model(model_dir() / "en-us", tmp_path / "model")
    transform = estimate_mllr(audio, hyps, base._dictionary, model, tmp_path / "work", tmp_path / "m3.mllr")
    assert transform.stat().st_size > 0
    adapted = PocketsphinxRecognizer(lattice=False, mllr=transform)
    after = word_accuracy(refs, [adapted.recognize(a).words for a in audio]).accuracy
    assert after > before + 0.05, (before, after)
    assert adapted.settings["mllr"] != base.settings["mllr"]  # part of cache keys


def test_estimate_mllr_needs_hypotheses(adaptation_tools, tmp_path):
    with pytest.raises(ValueError, match="no utterance has a hypothesis"):
        estimate_mllr([np.zeros(10)], [()], "", tmp_path, tmp_path / "w", tmp_path / "o")


@pytest.mark.slow
@pytest.mark.shared
def test_build_with_mllr_iterations_is_cached(espeak, adaptation_tools, corpus, tmp_path):
    from langboot.speech.corpus import build_corpus

    small = corpus.labeled.subset(range(8))
    first = build_corpus(small, None, n_jobs=1, cache_dir=tmp_path, mllr_iterations=1)
    assert [p.index for p in first.passes] == [0, 1]
    assert set(first.passes[1].mllr) == {"en-us+m3", "en-us+f3"}
    assert first.n_computed == 16
    again = build_corpus(small, None, n_jobs=1, cache_dir=tmp_path, mllr_iterations=1)
    assert (again.n_computed, again.n_cached) == (0, 16)
    assert [to_jsonable(u) for u in again.utterances] == [to_jsonable(u) for u in first.utterances]


@pytest.mark.slow
@pytest.mark.shared
def test_mllr_from_a_subset_recognizes_only_it_before_the_last_pass(espeak, adaptation_tools, corpus, tmp_path):
    from langboot.speech.corpus import build_corpus, mllr_subset_rows

    small = corpus.labeled.subset(range(8))
    res = build_corpus(small, None, n_jobs=1, cache_dir=tmp_path, mllr_iterations=1, mllr_subset=2)
    # Pass 0 feeds the transform: 2 utterances per voice; the last pass: all 8.
    assert [p.n_utterances for p in res.passes] == [4, 8]
    assert res.n_computed == 12
    assert len(res.utterances) == 8 and [u.index for u in res.utterances] == list(range(8))
    voices = [u.voice for u in res.utterances]
    assert len(mllr_subset_rows(voices, 2)) == 4


@pytest.mark.slow
@pytest.mark.shared
def test_adapting_passes_take_their_own_search_settings_and_each_sentence_is_spoken_once(
        espeak, adaptation_tools, corpus, tmp_path):
    from langboot.speech.corpus import BuildSettings, build_corpus

    small = corpus.labeled.subset(range(8))
    audio = tmp_path / "audio"
    plain = build_corpus(small, None, n_jobs=1, cache_dir=tmp_path, mllr_iterations=1)
    # pass 0, the transform and pass 1 each needed the 8 sentences: synthesized once
    assert len(list(audio.rglob("*.flac"))) == 8
    written = {p: p.stat().st_mtime_ns for p in audio.rglob("*.flac")}
    narrow = {"beam": 1e-30, "pbeam": 1e-30, "wbeam": 1e-20}
    res = build_corpus(small, None, n_jobs=1, cache_dir=tmp_path, mllr_iterations=1,
                       settings=BuildSettings(adapt_decoder=narrow))
    # the same audio, read back: no file added, none written again
    assert {p: p.stat().st_mtime_ns for p in audio.rglob("*.flac")} == written
    # pass 0 ran with the narrow beams (nothing from the plain build's pass 0 fits it)
    assert (res.passes[0].n_computed, res.passes[0].n_cached) == (8, 0)
    assert res.settings.decoder == {} and res.settings.adapt_decoder == narrow
    assert len(res.utterances) == len(plain.utterances) == 8
