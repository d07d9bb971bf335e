"""Documented limits on what one input may cost, checked before anything is allocated.

A few kilobytes of hostile (or mistaken) input could otherwise ask for gigabytes of
memory or hours of CPU: a node with a million values, a WAV header claiming 1 Hz, a
three-minute recording decoded with a lattice. Every reader and every allocation that
grows with the input checks it against one of these limits first and raises
:class:`~langboot.errors.LimitExceededError`, which names the limit and how to raise it.

Each limit can be raised (or lowered) for a process with an environment variable,
``LANGBOOT_<NAME>`` (e.g. ``LANGBOOT_MAX_JOINT_SIZE=100000000``), read once, when a
limit is first needed; or in code, for a block, with :func:`override`::

    with langboot.limits.override(max_audio_seconds=300):
        recognize_file("long.wav")

An override holds in the thread (or asyncio task) that entered the block and nowhere
else: it is kept in a :class:`contextvars.ContextVar`, as scikit-learn keeps its
``config_context``, never in the environment, so a web service's requests, or two
threads, cannot change each other's limits. Work handed to other threads or processes
takes the limits along explicitly: :mod:`langboot._parallel` wraps every task with the
caller's :func:`current` limits, and a worker applies a snapshot with
``override(snapshot)``::

    snapshot = langboot.limits.current()          # in the caller
    with langboot.limits.override(snapshot):      # in the worker
        ...

The defaults are far above what the paper's data needs (in brackets below) and well
below what would exhaust a laptop.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields, replace

__all__ = ["Limits", "DEFAULTS", "get", "current", "override", "from_environment", "env_name", "check"]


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
    max_model_cells : int
        Entries of all the CPTs of one model together (the sum of their table sizes),
        checked for a model file (JSON) and a BIF file before any table is allocated:
        many tables, each under ``max_table_size`` (e.g. filled from one BIF ``default``
        row), could otherwise add up to gigabytes (2**24 float64 entries = 128 MiB;
        the paper's models: at most a few thousand).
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
    max_audio_samples : int
        Samples decoded from one recording: sample rate x channels x seconds, checked
        from the header before decoding (and again while decoding, in blocks, for a
        header that understates its length). A few kilobytes of compressed audio can
        claim a minute at 384 kHz on 8 channels, 180 million samples (2**23 = 60 s of
        48 kHz stereo with room to spare; a spoken instruction at 16 kHz: 64,000).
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
    max_model_cells: int = 2**24
    max_json_depth: int = 64
    max_audio_seconds: float = 60.0
    max_lattice_seconds: float = 10.0
    min_sample_rate: int = 4_000
    max_sample_rate: int = 384_000
    max_audio_channels: int = 64
    max_audio_samples: int = 2**23
    max_evidence_terms: int = 4096


DEFAULTS = Limits()
_NAMES = tuple(f.name for f in fields(Limits))
_TYPES = {f.name: type(getattr(DEFAULTS, f.name)) for f in fields(Limits)}

#: The limits of this context when an :func:`override` block is active (None: the environment's).
_OVERRIDE: contextvars.ContextVar[Limits | None] = contextvars.ContextVar("langboot_limits", default=None)
#: The limits of the process's environment, read on first use (:func:`_environment`).
_from_env: Limits | None = None
_env_lock = threading.Lock()


def env_name(name: str) -> str:
    """The environment variable that sets limit ``name``: ``LANGBOOT_<NAME>``."""
    return f"LANGBOOT_{name.upper()}"


def _check_name(name: str) -> None:
    if name not in _NAMES:
        raise ValueError(f"unknown limit {name!r}; the limits are: {', '.join(_NAMES)}")


def from_environment(environ: Mapping[str, str] | None = None) -> Limits:
    """The limits an environment sets: each ``LANGBOOT_<NAME>`` over its default.

    Parameters
    ----------
    environ : mapping, optional
        The environment (default: ``os.environ`` as it is now).

    Raises
    ------
    ValueError
        If a variable is not a positive number (the message names it).
    """
    environ = os.environ if environ is None else environ
    values: dict[str, int | float] = {}
    for name in _NAMES:
        raw = environ.get(env_name(name))
        if raw is None or not raw.strip():
            continue
        kind = _TYPES[name]
        try:
            value = kind(float(raw)) if kind is int else float(raw)
        except (ValueError, OverflowError):
            raise ValueError(f"the environment variable {env_name(name)} must be a number; got {raw!r}") from None
        if not value > 0:
            raise ValueError(f"the environment variable {env_name(name)} must be positive; got {raw!r}")
        values[name] = value
    return replace(DEFAULTS, **values)  # type: ignore[arg-type]


def _environment() -> Limits:
    """The process's limits from its environment, read once (on first use)."""
    global _from_env
    if _from_env is None:
        with _env_lock:
            if _from_env is None:
                _from_env = from_environment()
    return _from_env


def current() -> Limits:
    """All limits as they apply now, in this thread or task: the innermost :func:`override`,
    else the environment's (read once), else the defaults.

    Raises
    ------
    ValueError
        If a ``LANGBOOT_<NAME>`` variable is not a positive number.
    """
    limits = _OVERRIDE.get()
    return _environment() if limits is None else limits


def get(name: str) -> int | float:
    """Current value of limit ``name`` (see :func:`current`)."""
    _check_name(name)
    value: int | float = getattr(current(), name)
    return value


@contextlib.contextmanager
def override(limits: Limits | None = None, /, **values: int | float) -> Iterator[Limits]:
    """Change limits for a block, in this thread or asyncio task only.

    Parameters
    ----------
    limits : Limits, optional
        Start from these limits instead of the current ones: a snapshot taken with
        :func:`current` where work was handed out, applied where it runs.
    **values
        Limits to set, by name (e.g. ``max_audio_seconds=300``).

    Yields
    ------
    Limits
        The limits inside the block.

    Raises
    ------
    ValueError
        For an unknown limit, or a value that is not a positive number.
    """
    if limits is not None and not isinstance(limits, Limits):
        raise ValueError(f"override takes a Limits snapshot (langboot.limits.current()); got {limits!r}")
    changed: dict[str, int | float] = {}
    for name, value in values.items():
        _check_name(name)
        if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
            raise ValueError(f"the limit {name} must be positive; got {value!r}")
        try:
            changed[name] = int(value) if _TYPES[name] is int else float(value)
        except OverflowError:
            raise ValueError(f"the limit {name} must be a finite number; got {value!r}") from None
    new = replace(current() if limits is None else limits, **changed)  # type: ignore[arg-type]
    token = _OVERRIDE.set(new)
    try:
        yield new
    finally:
        _OVERRIDE.reset(token)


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
