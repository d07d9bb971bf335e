"""Documented limits on what one input may cost, checked before anything is allocated.

A few kilobytes of hostile (or mistaken) input could otherwise ask for gigabytes of
memory or hours of CPU: a node with a million values, a WAV header claiming 1 Hz, a
three-minute recording decoded with a lattice. Every reader and every allocation that
grows with the input checks it against one of these limits first and raises
:class:`~langboot.errors.LimitExceededError`, which names the limit and how to raise it.

Each limit can be raised (or lowered) for one process with an environment variable,
``LANGBOOT_<NAME>`` (e.g. ``LANGBOOT_MAX_JOINT_SIZE=100000000``), or in code, for a
block, with :func:`override`::

    with langboot.limits.override(max_audio_seconds=300):
        recognize_file("long.wav")

The defaults are far above what the paper's data needs (in brackets below) and well
below what would exhaust a laptop.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Iterator
from dataclasses import dataclass, fields

__all__ = ["Limits", "DEFAULTS", "get", "current", "override", "env_name", "check"]


@dataclass(frozen=True)
class Limits:
    """The limits and their defaults.

    Attributes
    ----------
    max_file_bytes : int
        Largest data, instructions, descriptors or model file read (the authors'
        largest: 0.2 MB).
    max_nodes : int
        Nodes of a schema or a model (the paper: 57).
    max_cardinality : int
        Values of one node (the paper: at most 4).
    max_joint_size : int
        Product of the cardinalities of the affordance nodes: the number of joint
        affordance configurations, which bounds every count table, CPT and posterior
        (the paper: 5,184).
    max_table_size : int
        Entries of one array built from the input: a count table, a CPT, a posterior
        batch or an intermediate factor of exact inference (2**25 float64 entries =
        256 MiB; the paper's largest: about 10,000).
    max_json_depth : int
        Nesting depth of a model file (a langboot model: at most 14).
    max_audio_seconds : float
        Longest recording recognized (a spoken instruction: 2-4 s).
    max_lattice_seconds : float
        Longest recording for which the word lattice (N-best list and word
        confidences) is computed; its cost grows about quadratically with the length,
        so longer recordings get the 1-best only, and say so.
    min_sample_rate, max_sample_rate : int
        Sample rates accepted before resampling to 16 kHz (Hz).
    max_audio_channels : int
        Channels of one recording.
    max_evidence_terms : int
        Terms of the inclusion-exclusion sum that gives the evidence of one utterance
        whose words stand for families of vocabulary words (docs/language.md; "tap the
        ball": 7, one verb and one effect form: 21).
    """

    max_file_bytes: int = 256 * 2**20
    max_nodes: int = 10_000
    max_cardinality: int = 1_000
    max_joint_size: int = 10_000_000
    max_table_size: int = 2**25
    max_json_depth: int = 64
    max_audio_seconds: float = 60.0
    max_lattice_seconds: float = 10.0
    min_sample_rate: int = 4_000
    max_sample_rate: int = 384_000
    max_audio_channels: int = 64
    max_evidence_terms: int = 4096


DEFAULTS = Limits()
_NAMES = tuple(f.name for f in fields(Limits))
_TYPES = {f.name: type(getattr(DEFAULTS, f.name)) for f in fields(Limits)}
_lock = threading.Lock()


def env_name(name: str) -> str:
    """The environment variable that sets limit ``name``: ``LANGBOOT_<NAME>``."""
    return f"LANGBOOT_{name.upper()}"


def _check_name(name: str) -> None:
    if name not in _NAMES:
        raise ValueError(f"unknown limit {name!r}; the limits are: {', '.join(_NAMES)}")


def get(name: str) -> int | float:
    """Current value of limit ``name`` (environment variable, else the default)."""
    _check_name(name)
    raw = os.environ.get(env_name(name))
    if raw is None or not raw.strip():
        return getattr(DEFAULTS, name)
    kind = _TYPES[name]
    try:
        value = kind(float(raw)) if kind is int else float(raw)
    except (ValueError, OverflowError):
        raise ValueError(f"the environment variable {env_name(name)} must be a number; got {raw!r}") from None
    if not value > 0:
        raise ValueError(f"the environment variable {env_name(name)} must be positive; got {raw!r}")
    return value


def current() -> Limits:
    """All limits as they apply now."""
    return Limits(**{n: get(n) for n in _NAMES})  # type: ignore[arg-type]


@contextlib.contextmanager
def override(**values: int | float) -> Iterator[Limits]:
    """Change limits for a block (through the environment, so worker processes started
    inside the block see them too)."""
    for name, value in values.items():
        _check_name(name)
        if not value > 0:
            raise ValueError(f"the limit {name} must be positive; got {value!r}")
    with _lock:
        saved = {n: os.environ.get(env_name(n)) for n in values}
        for n, v in values.items():
            os.environ[env_name(n)] = repr(v)
    try:
        yield current()
    finally:
        with _lock:
            for n, old in saved.items():
                if old is None:
                    os.environ.pop(env_name(n), None)
                else:
                    os.environ[env_name(n)] = old


def check(name: str, value: int | float, what: str, *, path: str | os.PathLike | None = None) -> None:
    """Raise :class:`~langboot.errors.LimitExceededError` if ``value`` exceeds limit ``name``."""
    maximum = get(name)
    if value > maximum:
        from langboot.errors import LimitExceededError

        where = None if path is None else os.fspath(path)
        raise LimitExceededError(what, limit=name, value=value, maximum=maximum, path=where)


def check_at_least(name: str, value: int | float, what: str, *, path: str | os.PathLike | None = None) -> None:
    """Raise :class:`~langboot.errors.LimitExceededError` if ``value`` is below limit ``name``."""
    minimum = get(name)
    if value < minimum:
        from langboot.errors import LimitExceededError

        raise LimitExceededError(
            what, limit=name, value=value, maximum=minimum, path=None if path is None else os.fspath(path), below=True
        )


def check_schema(
    cardinalities: dict[str, int], affordance: list[str], *, path: str | os.PathLike | None = None
) -> None:
    """Check a schema's size: node count, each cardinality, and the joint affordance size."""
    check("max_nodes", len(cardinalities), "number of nodes", path=path)
    for name, card in cardinalities.items():
        check("max_cardinality", card, f"node {name!r} has too many values", path=path)
    joint = 1
    for name in affordance:
        joint *= cardinalities[name]
    check("max_joint_size", joint, "joint size of the affordance nodes (product of their cardinalities)", path=path)
