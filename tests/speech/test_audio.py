"""Audio loading, resampling, noise and the clear errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile as sf

from langboot.speech.audio import (
    SAMPLE_RATE,
    AudioError,
    add_noise,
    check_audio,
    load_audio,
    pink_noise,
    resample,
    write_wav,
)


def _tone(rate: float, seconds: float = 0.5, freq: float = 440.0) -> np.ndarray:
    t = np.arange(int(rate * seconds)) / rate
    return 0.5 * np.sin(2 * np.pi * freq * t)


@pytest.mark.parametrize(
    ("rate", "channels", "fmt"), [(44100, 2, "WAV"), (8000, 1, "WAV"), (22050, 3, "FLAC"), (16000, 1, "FLAC")]
)
def test_any_rate_and_channel_count_becomes_16k_mono(tmp_path, rate, channels, fmt):
    x = np.stack([_tone(rate)] * channels, axis=1)
    path = tmp_path / f"a.{fmt.lower()}"
    sf.write(path, x, rate, format=fmt)
    y = load_audio(path)
    assert y.ndim == 1
    assert abs(y.size - 0.5 * SAMPLE_RATE) <= 1
    # The tone survives: the spectrum peaks at 440 Hz.
    spectrum = np.abs(np.fft.rfft(y))
    assert abs(np.argmax(spectrum) * SAMPLE_RATE / y.size - 440) < 4


def test_resample_keeps_duration_for_uncommon_ratios():
    assert resample(np.zeros(22050), 22050).size == 16000
    assert resample(np.zeros(11025), 11025).size == 16000


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda p: None, "audio file not found"),
        (lambda p: p.write_bytes(b""), "empty \\(0 bytes\\)"),
        (lambda p: p.write_bytes(b"RIFF\x00\x01garbage" * 20), "not a readable WAV/FLAC"),
        (lambda p: sf.write(p, np.zeros(16000), 16000), "silent"),
        (lambda p: sf.write(p, np.zeros((0, 1)), 16000), "empty|not a readable"),
        (lambda p: sf.write(p, _tone(16000, 0.02), 16000), "at least 0.1 s"),
        (lambda p: p.mkdir(), "found a directory"),
    ],
)
def test_bad_audio_gives_a_clear_error(tmp_path, make, match):
    path = tmp_path / "bad.wav"
    make(path)
    with pytest.raises(AudioError, match=match) as info:
        load_audio(path)
    assert str(path) in str(info.value)


def test_truncated_wav_is_refused_or_read_as_what_it_holds(tmp_path):
    path = tmp_path / "cut.wav"
    sf.write(path, _tone(16000, 1.0), 16000)
    path.write_bytes(path.read_bytes()[:30])  # header cut in half
    with pytest.raises(AudioError):
        load_audio(path)


def test_non_finite_samples_are_refused():
    x = _tone(16000)
    x[10] = np.nan
    with pytest.raises(AudioError, match="NaN"):
        check_audio(x)


def test_write_wav_round_trip(tmp_path):
    x = _tone(16000)
    write_wav(tmp_path / "x.wav", x)
    info = sf.info(tmp_path / "x.wav")
    assert (info.samplerate, info.channels, info.subtype) == (16000, 1, "PCM_16")
    np.testing.assert_allclose(load_audio(tmp_path / "x.wav"), x, atol=1e-4)


def test_pink_noise_has_unit_rms_and_a_1_over_f_spectrum():
    rng = np.random.default_rng(0)
    x = pink_noise(2**16, rng)
    assert np.sqrt(np.mean(x**2)) == pytest.approx(1.0)
    power = np.abs(np.fft.rfft(x)) ** 2
    f = np.arange(power.size)
    band = (f > 10) & (f < 20000)
    slope = np.polyfit(np.log(f[band]), np.log(power[band]), 1)[0]
    assert slope == pytest.approx(-1.0, abs=0.1)


@pytest.mark.parametrize("snr", [0.0, 25.0, 30.0])
def test_noise_is_added_at_the_requested_snr(snr):
    x = _tone(16000, 2.0)
    y = add_noise(x, snr, np.random.default_rng(1))
    noise = y - x
    measured = 10 * np.log10(np.mean(x**2) / np.mean(noise**2))
    assert measured == pytest.approx(snr, abs=1e-6)
