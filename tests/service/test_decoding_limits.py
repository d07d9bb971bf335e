"""The speech endpoint on hostile form fields and audio:
nested ``objects``, codecs libsndfile cannot seek in memory, headers that claim too much."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
import soundfile as sf

from tests.service.test_api import TABLE, error_of
from tests.speech.test_audio_decoding_limits import flac_claiming, wav


def post(client, audio: bytes, objects: str = json.dumps(TABLE)):
    return client.post("/api/models/demo/speech", files={"audio": ("a.wav", audio, "audio/wav")},
                       data={"objects": objects})


@pytest.mark.parametrize("depth", [5, 70, 990, 5000, 100_000])
@pytest.mark.parametrize("inner", ["[", '{"a":'])
def test_deeply_nested_objects_get_a_422_not_a_500(client, spoken_wav, depth, inner):
    close = "]" if inner == "[" else "}"
    objects = "[" + inner * depth + "1" + close * depth + "]"
    r = post(client, spoken_wav.read_bytes(), objects)
    assert r.status_code == 422, r.text[:300]
    assert r.json()["error"]["field"].startswith("objects")


@pytest.mark.parametrize("value", ["[1]", '{"a": 1}', "[[[[1]]]]"])
def test_an_object_feature_that_is_a_list_or_mapping_is_invalid(client, spoken_wav, value):
    features = {n: vs[0] for n, vs in client.get("/api/models/demo").json()["features"].items()}
    assert features
    features[next(iter(features))] = json.loads(value)
    r = post(client, spoken_wav.read_bytes(), json.dumps([features]))
    assert r.status_code == 422 and r.json()["error"]["field"] == "objects[0]", r.text[:300]


@pytest.mark.parametrize("subtype", ["GSM610", "G721_32"])
def test_codecs_that_cannot_seek_in_memory_are_recognized_not_a_503(client, spoken_wav, subtype):
    x, rate = sf.read(spoken_wav)
    buf = io.BytesIO()
    sf.write(buf, x[::2], rate // 2, format="WAV", subtype=subtype)  # 8 kHz, as telephone codecs are
    r = post(client, buf.getvalue())
    assert r.status_code == 200, r.text[:300]
    assert r.json()["recognition"]["duration"] > 1


def test_a_header_claiming_too_many_samples_is_a_422(client):
    r = post(client, flac_claiming(10 * 384_000))  # 10 s at 384 kHz on 8 channels: 31 million samples
    assert "max_audio_samples" in error_of(r, 422, "bad_audio")["message"]


def test_seven_bits_per_sample_is_a_422(client):
    rng = np.random.default_rng(7)
    r = post(client, wav(7, bytes(rng.integers(0, 256, 32000, dtype=np.uint8))))
    assert "claims 7 bits per sample" in error_of(r, 422, "bad_audio")["message"]
