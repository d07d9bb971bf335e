"""What audio may cost is checked from its header, before decoding, and decoding goes in
blocks: samples decoded, GSM 6.10 and G.721 in memory, and
sample sizes that are not whole bytes."""

from __future__ import annotations

import io
import struct
import time

import numpy as np
import pytest
import soundfile as sf

from langboot import limits
from langboot.errors import LimitExceededError
from langboot.speech.audio import AudioError, decode_audio_bytes, load_audio, resample


def flac_claiming(total_frames: int, rate: int = 384_000, channels: int = 8) -> bytes:
    """A real FLAC file of 0.01 s whose STREAMINFO claims ``total_frames`` frames."""
    buf = io.BytesIO()
    sf.write(buf, 0.1 * np.ones((rate // 100, channels)), rate, format="FLAC", subtype="PCM_16")
    data = bytearray(buf.getvalue())
    info = int.from_bytes(data[8:42], "big")
    shift = 34 * 8 - 144  # total samples: bits 108..143 of the 34-byte STREAMINFO block
    info = (info & ~(((1 << 36) - 1) << shift)) | (total_frames << shift)
    data[8:42] = info.to_bytes(34, "big")
    return bytes(data)


def test_a_minute_at_384_khz_on_8_channels_is_refused_from_the_header():
    data = flac_claiming(59 * 384_000)  # 59 s: within max_audio_seconds, 181 million samples
    assert len(data) < 2000 and sf.info(io.BytesIO(data)).frames == 59 * 384_000
    start = time.perf_counter()
    with pytest.raises(LimitExceededError) as info:
        decode_audio_bytes(data, source="up.flac")
    assert info.value.limit == "max_audio_samples" and "up.flac" in str(info.value)
    assert "LANGBOOT_MAX_AUDIO_SAMPLES" in str(info.value)
    assert time.perf_counter() - start < 1


def test_samples_are_counted_while_decoding_too(tmp_path):
    rng = np.random.default_rng(0)
    p = tmp_path / "x.wav"
    sf.write(p, 0.1 * rng.standard_normal((16000, 2)), 16000)  # 1 s of stereo: 32,000 samples
    with limits.override(max_audio_samples=31_999), pytest.raises(LimitExceededError, match="max_audio_samples"):
        load_audio(p)
    with limits.override(max_audio_samples=32_000):
        assert load_audio(p).size == 16000


def test_block_decoding_gives_the_same_samples_as_decoding_at_once(tmp_path):
    rng = np.random.default_rng(1)
    x = 0.2 * rng.standard_normal((3 * 2**20 // 3 + 7, 3))  # more than one block of 2**20 samples
    p = tmp_path / "b.wav"
    sf.write(p, x, 48000, subtype="PCM_24")
    whole = sf.read(p, dtype="float64", always_2d=True)[0].mean(axis=1)
    np.testing.assert_array_equal(load_audio(p), resample(whole, 48000))


@pytest.mark.parametrize(("subtype", "container"), [("GSM610", "WAV"), ("G721_32", "WAV"),
                                                     ("GSM610", "W64")])
def test_codecs_that_cannot_seek_in_memory_are_decoded(tmp_path, subtype, container):
    t = np.arange(16000) / 8000
    buf = io.BytesIO()
    sf.write(buf, 0.3 * np.sin(2 * np.pi * 440 * t), 8000, format=container, subtype=subtype)
    data = buf.getvalue()
    with sf.SoundFile(io.BytesIO(data)) as f:
        assert not f.seekable()  # the case the old reader failed on ("frames must be specified")
    samples = decode_audio_bytes(data, source="codec.wav")
    assert abs(samples.size - 32000) <= 400  # 2 s at 16 kHz (codec blocks may pad the end)
    assert 0.1 < np.sqrt(np.mean(samples**2)) < 0.3  # the tone, not noise or silence
    p = tmp_path / "codec.wav"
    p.write_bytes(data)
    assert load_audio(p).size == samples.size


def wav(bits: int, data: bytes, *, extensible: bool = False) -> bytes:
    align = (bits + 7) // 8
    fmt = struct.pack("<HHIIHH", 0xFFFE if extensible else 1, 1, 16000, 16000 * align, align, bits)
    if extensible:
        fmt += struct.pack("<HHI", 22, bits, 4) + bytes.fromhex("0100000000001000800000aa00389b71")  # PCM
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt + b"data" + struct.pack("<I", len(data)) + data
    return b"RIFF" + struct.pack("<I", len(body)) + body


@pytest.mark.parametrize(("bits", "extensible"), [(7, False), (12, False), (20, True), (4, False)])
def test_a_sample_size_that_is_not_whole_bytes_is_refused_not_heard_as_noise(tmp_path, bits, extensible):
    rng = np.random.default_rng(bits)
    data = wav(bits, bytes(rng.integers(0, 256, 16000 * ((bits + 7) // 8), dtype=np.uint8)), extensible=extensible)
    assert sf.info(io.BytesIO(data)).frames == 16000  # libsndfile would decode it as whole bytes
    p = tmp_path / "seven.wav"
    p.write_bytes(data)
    with pytest.raises(AudioError, match=f"claims {bits} bits per sample") as info:
        load_audio(p)
    assert info.value.path == p
    for fine in (8, 16, 24):
        decode_audio_bytes(wav(fine, bytes(rng.integers(0, 256, 16000 * fine // 8, dtype=np.uint8))))
