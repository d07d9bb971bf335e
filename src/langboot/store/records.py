"""What the teaching store hands out: frozen dataclasses (never ORM objects)."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime
from typing import Any, Literal

Origin = Literal["empty", "model", "authors", "import"]
Source = Literal["typed", "spoken", "imported"]
Status = Literal["active", "undone", "replaced"]

ORIGINS: tuple[str, ...] = ("empty", "model", "authors", "import")
SOURCES: tuple[str, ...] = ("typed", "spoken", "imported")
STATUSES: tuple[str, ...] = ("active", "undone", "replaced")


@dataclass(frozen=True)
class Learner:
    """A learner: its name, where it started from, and how much it was taught.

    ``version`` counts the writes to its descriptions (each add, undo and correction
    adds one); ``n_descriptions`` counts the active descriptions. ``schema`` is
    ``{"variables": [...]}`` in :meth:`langboot.data.Schema.to_dict`'s form, or None
    (the paper's affordance nodes, words as people use them).
    """

    name: str
    origin: str
    created: datetime
    version: int
    n_experiences: int
    n_descriptions: int
    schema: dict[str, Any] | None = field(repr=False)
    note: str = ""


@dataclass(frozen=True)
class Experience:
    """What the robot did and perceived once.

    ``record`` holds the values of the affordance nodes the robot perceived (what it
    learns from); ``truth`` the simulator's readings (kept to measure perception, never
    learned from).
    """

    id: int
    learner: str
    created: datetime
    action: str
    object: str
    record: dict[str, str]
    truth: dict[str, str] | None
    event: str
    params: dict[str, float]
    descriptors: dict[str, tuple[float, ...]] | None = field(repr=False)
    n_stills: int
    has_clip: bool


@dataclass(frozen=True)
class Description:
    """What a person said happened in an experience.

    ``status`` is ``"active"`` (learned from), ``"undone"`` or ``"replaced"`` (by the
    correction ``replaced_by``); all are kept.
    """

    id: int
    learner: str
    experience_id: int
    created: datetime
    text: str
    source: str
    status: str
    replaced_by: int | None
    has_audio: bool
    audio_type: str | None
    nbest: tuple[tuple[str, float], ...] | None
    request_id: str | None
    version: int | None = None  # the learner's version after the write that stored it


@dataclass(frozen=True)
class ModelVersion:
    """A network learned from a learner at ``version``; ``model_json`` is None in listings."""

    learner: str
    version: int
    created: datetime
    summary: dict[str, Any]
    model_json: str | None = field(default=None, repr=False)
