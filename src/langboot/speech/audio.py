"""Audio: loading any WAV/FLAC as 16 kHz mono, resampling, pink noise at an SNR, writing.

Samples are float64 arrays in [-1, 1], shape (n_samples,), at :data:`SAMPLE_RATE`
unless a function says otherwise.
"""

from __future__ import annotations

import io
import struct
from math import gcd
from pathlib import Path

import numpy as np

from langboot._io import write_bytes_atomic
from langboot.errors import DataFormatError, LangbootError, LimitExceededError

#: The recognizer's sample rate (the pocketsphinx en-us model is trained at 16 kHz).
SAMPLE_RATE = 16000
#: Shortest audio accepted, in seconds: less than a few frames cannot hold a word.
MIN_DURATION = 0.1
#: Peak amplitude below which audio is taken as silent (about -80 dBFS, i.e. < 4 LSB of
#: 16-bit PCM: dithering noise, no speech).
SILENCE_PEAK = 1e-4


class AudioError(DataFormatError):
    """Audio that cannot be recognized: unreadable, corrupt, empty, too short or silent."""


def resample(samples: np.ndarray, rate: int, target: int = SAMPLE_RATE) -> np.ndarray:
    """Resample ``samples`` from ``rate`` to ``target`` Hz (polyphase, anti-aliased).

    Parameters
    ----------
    samples : ndarray of shape (n,)
    rate, target : int
        Sample rates in Hz.
    """
    if rate <= 0:
        raise ValueError(f"the parameter rate of resample must be a positive integer; got {rate}")
    from langboot import limits

    out = int(np.ceil(np.size(samples) * target / rate))
    limits.check("max_table_size", out, "samples after resampling")
    if rate == target:
        return np.asarray(samples, dtype=np.float64)
    from scipy.signal import resample_poly

    g = gcd(int(rate), int(target))
    return resample_poly(np.asarray(samples, dtype=np.float64), target // g, rate // g)


def to_mono(samples: np.ndarray) -> np.ndarray:
    """Average the channels of an array of shape (n,) or (n, channels)."""
    x = np.asarray(samples, dtype=np.float64)
    return x.mean(axis=1) if x.ndim == 2 else x


def check_audio(samples: np.ndarray, *, source: str | Path | None = None) -> np.ndarray:
    """Raise :class:`AudioError` for empty, too short, non-finite or silent audio."""
    x = np.asarray(samples, dtype=np.float64)
    if x.size == 0:
        raise AudioError("the audio is empty (no samples)", path=source)
    if not np.all(np.isfinite(x)):
        raise AudioError("the audio has NaN or infinite samples", path=source)
    if x.size < MIN_DURATION * SAMPLE_RATE:
        raise AudioError(
            f"the audio is {x.size / SAMPLE_RATE:.3f} s long; at least {MIN_DURATION} s is needed",
            path=source,
        )
    peak = float(np.max(np.abs(x)))
    if peak < SILENCE_PEAK:
        raise AudioError(
            f"the audio is silent (peak amplitude {peak:.2g}, below {SILENCE_PEAK:g})", path=source
        )
    return x


def check_header(rate: int, channels: int, frames: int, *, source: str | Path | None = None) -> None:
    """Check what an audio header claims before any sample is read or resampled.

    A header claiming 1 Hz would be resampled to hundreds of millions of samples; one
    claiming hours of audio would be decoded for hours; a minute at 384 kHz on 8
    channels fits in 200 KB of FLAC and decodes to 1.4 GB. Raises
    :class:`~langboot.errors.LimitExceededError` (naming the limit) for a sample rate,
    channel count, duration or number of decoded samples (rate x channels x seconds)
    outside :mod:`langboot.limits`.
    """
    from langboot import limits

    limits.check_at_least("min_sample_rate", rate, "sample rate (Hz) in the audio header", path=source)
    limits.check("max_sample_rate", rate, "sample rate (Hz) in the audio header", path=source)
    limits.check("max_audio_channels", channels, "channels in the audio header", path=source)
    seconds = frames / rate
    limits.check("max_audio_seconds", round(seconds, 2), "duration of the audio in seconds", path=source)
    limits.check("max_audio_samples", frames * channels,
                 "samples to decode (sample rate x channels x seconds) in the audio header", path=source)


class AudioBuffer(io.BytesIO):
    """Audio bytes for libsndfile's virtual I/O: a seek before the start goes to the start.

    libsndfile asks corrupt files for negative positions; ``BytesIO.seek`` raises there,
    inside a C callback, which Python reports on stderr ("Exception ignored") and
    libsndfile takes as position 0. This gives the same position without the report.
    """

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        """Seek as ``BytesIO`` does, but to 0 for a position before the start."""
        base = {io.SEEK_SET: 0, io.SEEK_CUR: self.tell(), io.SEEK_END: len(self.getbuffer())}.get(whence, 0)
        return super().seek(max(0, base + offset), io.SEEK_SET)


#: Frames decoded at a time (times the channels: at most 2**20 samples, 8 MiB, per block).
_BLOCK_SAMPLES = 2**20


def _wav_bits_problem(head: bytes) -> str | None:
    """Why a RIFF/WAVE header's PCM sample size cannot be decoded faithfully, or None.

    libsndfile reads a PCM ``fmt`` chunk claiming, say, 7 or 12 bits per sample as the
    next whole byte, whatever the samples hold: the result may be noise, which the
    recognizer would then "hear" as words.
    """
    if len(head) < 12 or head[:4] not in (b"RIFF", b"RIFX") or head[8:12] != b"WAVE":
        return None
    order = "<" if head[:4] == b"RIFF" else ">"
    pos = 12
    for _ in range(64):  # the fmt chunk comes first in practice; never walk far
        if pos + 8 > len(head):
            return None
        cid, size = head[pos:pos + 4], struct.unpack(order + "I", head[pos + 4:pos + 8])[0]
        if cid == b"fmt " and size >= 16 and pos + 24 <= len(head):
            tag, _, _, _, _, bits = struct.unpack(order + "HHIIHH", head[pos + 8:pos + 24])
            if tag == 0xFFFE and size >= 40 and pos + 40 <= len(head):  # WAVE_FORMAT_EXTENSIBLE
                tag = struct.unpack(order + "H", head[pos + 32:pos + 34])[0]
            if tag in (1, 3) and bits % 8:  # PCM or IEEE float
                return (f"the WAV header claims {bits} bits per sample; only whole bytes (8, 16, 24 or 32 "
                        "bits) can be decoded as they were written")
            return None
        pos += 8 + size + (size & 1)
    return None


def _read(source, name: str | Path) -> tuple[np.ndarray, int]:
    """Decode to mono float64 in blocks, checking the header first and the samples as they come."""
    import soundfile as sf

    from langboot import limits

    if isinstance(source, io.BytesIO) and (problem := _wav_bits_problem(source.getbuffer()[:4096].tobytes())):
        raise AudioError(problem, path=name)
    try:
        with sf.SoundFile(source) as f:
            rate, channels = f.samplerate, f.channels
            check_header(rate, channels, f.frames, source=name)
            # Never more than the limits allow, even if the stream holds more than its header says.
            by_samples = int(limits.get("max_audio_samples")) // channels
            by_seconds = int(limits.get("max_audio_seconds") * rate)
            most = min(by_samples, by_seconds)
            block = max(1, _BLOCK_SAMPLES // channels)
            parts, n = [], 0
            while True:
                # frames= is required for streams libsndfile cannot seek in (GSM 6.10, G.721 in memory)
                x = f.read(frames=min(block, most + 1 - n), dtype="float64", always_2d=True)
                if not len(x):
                    break
                n += len(x)
                if n > most:
                    name_ = "max_audio_samples" if by_samples <= by_seconds else "max_audio_seconds"
                    raise LimitExceededError(
                        "audio decoded beyond what its header claims", limit=name_,
                        value=f"more than {n * channels if name_ == 'max_audio_samples' else round(n / rate, 2)}",
                        maximum=limits.get(name_), path=str(name))
                with np.errstate(over="ignore", invalid="ignore"):  # huge float samples: check_audio refuses them
                    parts.append(x[:, 0] if channels == 1 else x.mean(axis=1))
    except LangbootError:
        raise
    except (sf.LibsndfileError, RuntimeError, TypeError, ValueError) as exc:
        raise AudioError(f"not a readable WAV/FLAC file ({exc})", path=name) from None
    samples = np.concatenate(parts) if parts else np.zeros(0)
    return samples, rate


def load_audio(path: str | Path) -> np.ndarray:
    """Read a WAV or FLAC file (any sample rate, any channel count) as 16 kHz mono.

    Raises
    ------
    AudioError
        If the file is missing, not audio, corrupt, empty or silent.
    """
    from langboot._io import read_input_bytes

    path = Path(path)
    data = read_input_bytes(path, what="audio file", error=AudioError)
    if not data:
        raise AudioError("the audio file is empty (0 bytes)", path=path)
    samples, rate = _read(AudioBuffer(data), path)
    return check_audio(resample(samples, rate), source=path)


def decode_audio_bytes(data: bytes, *, source: str = "<bytes>") -> np.ndarray:
    """Like :func:`load_audio`, for the bytes of a WAV/FLAC file."""
    if not data:
        raise AudioError("the audio data is empty (0 bytes)", path=source)
    samples, rate = _read(AudioBuffer(data), source)
    return check_audio(resample(samples, rate), source=source)


def to_pcm16(samples: np.ndarray) -> bytes:
    """Little-endian signed 16-bit PCM bytes (clipped to [-1, 1])."""
    x = np.clip(np.asarray(samples, dtype=np.float64), -1.0, 1.0)
    return np.round(x * 32767.0).astype("<i2").tobytes()


def write_wav(path: str | Path, samples: np.ndarray, rate: int = SAMPLE_RATE) -> None:
    """Write 16-bit PCM WAV (atomically), e.g. to listen to a synthesized utterance."""
    import soundfile as sf

    import langboot

    buf = io.BytesIO()
    x = np.clip(np.asarray(samples, dtype=np.float64), -1, 1)
    with sf.SoundFile(buf, "w", rate, 1 if x.ndim == 1 else x.shape[1], "PCM_16", format="WAV") as f:
        # The software tag marks the file as langboot's: an output that may be replaced.
        f.software = f"langboot {langboot.__version__}"
        f.write(x)
    write_bytes_atomic(path, buf.getvalue())


def is_langboot_wav(path: str | Path) -> bool:
    """True for a WAV file that :func:`write_wav` wrote (its software tag says langboot)."""
    import soundfile as sf

    try:
        with sf.SoundFile(str(path)) as f:
            return (f.software or "").startswith("langboot ")
    except (sf.LibsndfileError, RuntimeError, TypeError, OSError):
        return False


def pink_noise(n: int, rng: np.random.Generator) -> np.ndarray:
    """Pink (1/f power) noise of unit RMS, shape (n,).

    White Gaussian noise shaped in the frequency domain by 1/sqrt(f) (power 1/f); the
    DC bin is zeroed.
    """
    if n <= 0:
        raise ValueError(f"the parameter n of pink_noise must be positive; got {n}")
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.arange(spectrum.size, dtype=np.float64)
    scale = np.zeros_like(f)
    scale[1:] = 1.0 / np.sqrt(f[1:])
    x = np.fft.irfft(spectrum * scale, n)
    rms = np.sqrt(np.mean(x**2))
    return x / rms if rms > 0 else x


def add_noise(samples: np.ndarray, snr_db: float, rng: np.random.Generator) -> np.ndarray:
    """Add pink noise at a signal-to-noise ratio of ``snr_db`` dB.

    The SNR is the ratio of the mean power of ``samples`` over the whole utterance
    (pauses included) to the noise power.
    """
    x = np.asarray(samples, dtype=np.float64)
    power = float(np.mean(x**2))
    if power <= 0:
        raise AudioError("cannot add noise at an SNR to silent audio")
    noise = pink_noise(x.size, rng) * np.sqrt(power / 10 ** (snr_db / 10))
    return x + noise
