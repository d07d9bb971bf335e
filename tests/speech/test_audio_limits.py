"""Audio headers are checked before anything is read or resampled; long audio is bounded."""

from __future__ import annotations

import io
import struct
import time

import numpy as np
import pytest
import soundfile as sf

from langboot import limits
from langboot.errors import LimitExceededError
from langboot.speech.audio import decode_audio_bytes, load_audio


def wav_header(rate: int, channels: int = 1, n_bytes: int = 32000, bits: int = 16) -> bytes:
    """A PCM WAV header claiming ``rate`` Hz and ``n_bytes`` of data (followed by little data)."""
    block = channels * bits // 8
    fmt = struct.pack("<HHIIHH", 1, channels, rate, rate * block, block, bits)
    return (b"RIFF" + struct.pack("<I", 36 + n_bytes) + b"WAVE" + b"fmt " + struct.pack("<I", 16) + fmt
            + b"data" + struct.pack("<I", n_bytes))


def test_a_one_hertz_header_is_refused_before_resampling(tmp_path):
    p = tmp_path / "x.wav"
    p.write_bytes(wav_header(1, n_bytes=32000) + bytes(32000))
    t0 = time.perf_counter()
    with pytest.raises(LimitExceededError, match="x.wav: sample rate .* 1 is below the limit min_sample_rate = 4000"):
        load_audio(p)
    assert time.perf_counter() - t0 < 5  # the old code resampled to 256 M samples


@pytest.mark.parametrize(
    ("header", "match"),
    [
        (wav_header(10_000_000), "max_sample_rate"),
        (wav_header(16000, channels=200), "max_audio_channels"),
    ],
)
def test_headers_claiming_too_much_are_refused(header, match):
    data = header + bytes(64000)
    with pytest.raises(LimitExceededError, match=match):
        decode_audio_bytes(data, source="upload.wav")


def test_a_long_recording_is_refused_and_the_limit_can_be_raised(tmp_path):
    rng = np.random.default_rng(0)
    p = tmp_path / "long.wav"
    sf.write(p, 0.1 * rng.standard_normal(8000 * 70), 8000)  # 70 s at 8 kHz
    with pytest.raises(LimitExceededError, match="70.0 exceeds the limit max_audio_seconds = 60.0 .*"
                                                 "LANGBOOT_MAX_AUDIO_SECONDS"):
        load_audio(p)
    with limits.override(max_audio_seconds=80):
        assert load_audio(p).size == 16000 * 70
    buf = io.BytesIO()
    sf.write(buf, 0.1 * rng.standard_normal(8000), 8000, format="WAV")
    assert decode_audio_bytes(buf.getvalue()).size == 16000
