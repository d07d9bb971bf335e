"""Speakers: text to 16 kHz mono speech, behind a small protocol.

:class:`EspeakSynthesizer` runs the ``espeak-ng`` program (Debian package
``espeak-ng``). Its voices ``en-us+m3`` (male-sounding) and ``en-us+f3``
(female-sounding) at 150 words per minute are the two default speakers; a unit test
can use any object with the :class:`Synthesizer` protocol instead.
"""

from __future__ import annotations

import functools
import shutil
import subprocess
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from langboot.errors import ExternalToolError
from langboot.speech.audio import SAMPLE_RATE, add_noise, decode_audio_bytes

#: The two default speakers (one male-sounding, one female-sounding variant).
DEFAULT_VOICES: tuple[str, ...] = ("en-us+m3", "en-us+f3")
DEFAULT_WPM = 150
ESPEAK_INSTALL = "apt-get install espeak-ng"


@runtime_checkable
class Synthesizer(Protocol):
    """Anything that turns text into 16 kHz mono samples."""

    @property
    def name(self) -> str:
        """A stable identifier of the speaker and its settings (part of cache keys)."""
        ...

    def synthesize(self, text: str) -> np.ndarray:
        """Samples of shape (n,), float64 in [-1, 1], at 16 kHz."""
        ...


def _espeak() -> str:
    exe = shutil.which("espeak-ng")
    if exe is None:
        raise ExternalToolError(f"espeak-ng is not installed; install it with `{ESPEAK_INSTALL}`")
    return exe


@functools.lru_cache(maxsize=1)
def espeak_version() -> str:
    """The ``espeak-ng --version`` line (part of cache keys)."""
    out = subprocess.run([_espeak(), "--version"], capture_output=True, text=True, check=False)
    return out.stdout.strip()


def _voice_table(arg: str) -> frozenset[str]:
    out = subprocess.run([_espeak(), arg], capture_output=True, text=True, check=False).stdout
    names: set[str] = set()
    for line in out.splitlines()[1:]:
        f = line.split()
        if len(f) >= 5:
            lang, name, file = f[1], f[3], f[4]
            names.update({lang.lower(), name.lower(), file.lower(), file.rsplit("/", 1)[-1].lower()})
    return frozenset(names)


@functools.lru_cache(maxsize=1)
def espeak_voices() -> tuple[frozenset[str], frozenset[str]]:
    """(voice names, variant names) that espeak-ng knows, lower case.

    espeak-ng silently falls back to its default voice for an unknown name, so the
    name is checked here first.
    """
    return _voice_table("--voices"), _voice_table("--voices=variant")


def check_voice(voice: str) -> None:
    """Raise :class:`ExternalToolError` when espeak-ng has no such voice or variant."""
    base, _, variant = voice.partition("+")
    voices, variants = espeak_voices()
    if base.lower() not in voices:
        raise ExternalToolError(
            f"espeak-ng has no voice {base!r} (in {voice!r}); list them with `espeak-ng --voices`"
        )
    if variant and variant.lower() not in variants:
        raise ExternalToolError(
            f"espeak-ng has no voice variant {variant!r} (in {voice!r}); list them with "
            "`espeak-ng --voices=variant`"
        )


@dataclass(frozen=True)
class EspeakSynthesizer:
    """A speaker of espeak-ng.

    Parameters
    ----------
    voice : str
        An espeak-ng voice with optional variant, e.g. ``"en-us+m3"``.
    wpm : int
        Speaking rate in words per minute.
    snr_db : float or None
        If given, pink noise is added at this SNR (see
        :func:`langboot.speech.audio.add_noise`), seeded from ``seed`` and the text so
        that the same utterance always gets the same noise.
    seed : int
        Seed of the noise.
    """

    voice: str = DEFAULT_VOICES[0]
    wpm: int = DEFAULT_WPM
    snr_db: float | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.wpm, int) or not 80 <= self.wpm <= 450:
            raise ValueError(
                f"the parameter wpm of EspeakSynthesizer must be an integer in 80..450; got {self.wpm!r}"
            )
        if not self.voice or any(c.isspace() for c in self.voice):
            raise ValueError(
                f"the parameter voice of EspeakSynthesizer must be a voice name such as "
                f"'en-us+m3'; got {self.voice!r}"
            )

    @property
    def name(self) -> str:
        """A name for caches and file tags: engine, voice, rate and noise settings."""
        noise = "clean" if self.snr_db is None else f"pink{self.snr_db:g}dB-seed{self.seed}"
        return f"espeak-ng:{self.voice}:{self.wpm}wpm:{noise}"

    def clean(self, text: str) -> np.ndarray:
        """The synthesized speech of ``text`` without noise, 16 kHz mono."""
        if not text.strip():
            raise ValueError("the parameter text of EspeakSynthesizer.synthesize must not be empty")
        check_voice(self.voice)
        cmd = [_espeak(), "-v", self.voice, "-s", str(self.wpm), "--stdout", "--", text]
        proc = subprocess.run(cmd, capture_output=True, check=False)
        if proc.returncode != 0 or not proc.stdout:
            msg = proc.stderr.decode("utf-8", "replace").strip() or f"exit code {proc.returncode}"
            raise ExternalToolError(f"espeak-ng failed for voice {self.voice!r}: {msg}")
        return decode_audio_bytes(proc.stdout, source=f"espeak-ng -v {self.voice}")

    def synthesize(self, text: str) -> np.ndarray:
        """The speech of ``text``, 16 kHz mono, with pink noise at ``snr_db`` (none when ``None``).

        The noise is drawn from a generator seeded by (``seed``, voice, text), so the same
        sentence always gets the same noise.

        Raises
        ------
        ValueError
            If ``text`` is empty.
        ExternalToolError
            If espeak-ng is missing or fails.
        """
        x = self.clean(text)
        if self.snr_db is None:
            return x
        return add_noise(x, self.snr_db, noise_rng(self.seed, self.voice, text))


def noise_rng(seed: int, *parts: str) -> np.random.Generator:
    """A generator seeded by ``seed`` and strings (stable across runs and processes)."""
    import hashlib

    digest = hashlib.sha256("\x1f".join((str(seed),) + parts).encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:8], "little"))


__all__ = [
    "DEFAULT_VOICES", "DEFAULT_WPM", "EspeakSynthesizer", "SAMPLE_RATE", "Synthesizer",
    "check_voice", "espeak_version", "espeak_voices", "noise_rng",
]
