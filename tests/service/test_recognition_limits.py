"""The recognizer's worker processes recognize under the limits of the request that sent the audio."""

from __future__ import annotations

import asyncio

from langboot import limits


def test_the_workers_get_the_callers_limits(registry, spoken_wav):
    from langboot.service.recognition import RecognitionPool

    vocabulary = registry["demo"].model.vocabulary
    data = spoken_wav.read_bytes()
    pool = RecognitionPool(n_workers=1)
    try:
        with limits.override(max_lattice_seconds=0.5):
            short = asyncio.run(pool.recognize(data, vocabulary))
        usual = asyncio.run(pool.recognize(data, vocabulary))  # the same worker process, the usual limits
    finally:
        pool.close()
    assert "max_lattice_seconds = 0.5" in short["note"] and len(short["nbest"]) == 1
    assert "note" not in usual and len(usual["nbest"]) > 1
    assert short["words"] == usual["words"]
