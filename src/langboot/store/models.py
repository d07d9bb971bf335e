"""The tables of the teaching store (SQLAlchemy 2 typed ORM).

These classes never leave :mod:`langboot.store`: the store hands out frozen dataclasses
(:mod:`langboot.store.records`). Every change here needs a migration in
``migrations/versions`` (a test runs Alembic's autogenerate against these models and
fails on any difference).

Ids of experiences and descriptions count from 1 within each learner (the primary keys
are ``(learner_id, id)``). ``description_writes`` holds one row per write that changed a
learner's descriptions (add, undo, correct); its primary key ``(learner_id, version)``
makes two writes claiming the same version impossible, whatever the database's
isolation level.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    JSON,
    DateTime,
    ForeignKey,
    ForeignKeyConstraint,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

#: Constraint names that are the same on every database (Alembic needs names to alter them).
NAMING = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_N_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    """The declarative base of the store's tables."""

    metadata = MetaData(naming_convention=NAMING)


class LearnerRow(Base):
    """A learner: a robot's experience and what people said about it."""

    __tablename__ = "learners"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    name: Mapped[str] = mapped_column(String(64), unique=True)
    origin: Mapped[str] = mapped_column(String(16))
    created: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    version: Mapped[int] = mapped_column(Integer, default=0)
    schema_json: Mapped[Any | None] = mapped_column(JSON, nullable=True)
    note: Mapped[str] = mapped_column(Text, default="")


class ExperienceRow(Base):
    """One thing the robot did, and what it perceived."""

    __tablename__ = "experiences"

    learner_id: Mapped[int] = mapped_column(ForeignKey("learners.id", ondelete="CASCADE"), primary_key=True)
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    created: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    action: Mapped[str] = mapped_column(String(64))
    object: Mapped[str] = mapped_column(String(200))
    record: Mapped[dict[str, str]] = mapped_column(JSON)
    truth: Mapped[dict[str, str] | None] = mapped_column(JSON, nullable=True)
    event: Mapped[str] = mapped_column(Text, default="")
    params: Mapped[dict[str, float]] = mapped_column(JSON)
    descriptors: Mapped[dict[str, list[float]] | None] = mapped_column(JSON, nullable=True)
    n_stills: Mapped[int] = mapped_column(Integer, default=0)
    has_clip: Mapped[bool] = mapped_column(default=False)


class MediaRow(Base):
    """A picture or clip of an experience (``kind``: ``clip``, ``still0``, ``still1``, ...)."""

    __tablename__ = "media"
    __table_args__ = (
        ForeignKeyConstraint(["learner_id", "experience_id"], ["experiences.learner_id", "experiences.id"],
                             ondelete="CASCADE"),
    )

    learner_id: Mapped[int] = mapped_column(Integer, primary_key=True)
    experience_id: Mapped[int] = mapped_column(Integer, primary_key=True)
    kind: Mapped[str] = mapped_column(String(16), primary_key=True)
    mime: Mapped[str] = mapped_column(String(100))
    data: Mapped[bytes] = mapped_column(LargeBinary)


class DescriptionRow(Base):
    """What a person said happened in one experience."""

    __tablename__ = "descriptions"
    __table_args__ = (
        ForeignKeyConstraint(["learner_id", "experience_id"], ["experiences.learner_id", "experiences.id"],
                             ondelete="CASCADE"),
        UniqueConstraint("learner_id", "request_id"),
    )

    learner_id: Mapped[int] = mapped_column(ForeignKey("learners.id", ondelete="CASCADE"), primary_key=True)
    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    experience_id: Mapped[int] = mapped_column(Integer)
    created: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    text: Mapped[str] = mapped_column(Text)
    source: Mapped[str] = mapped_column(String(16))
    status: Mapped[str] = mapped_column(String(16), default="active")
    replaced_by: Mapped[int | None] = mapped_column(Integer, nullable=True)
    audio: Mapped[bytes | None] = mapped_column(LargeBinary, nullable=True)
    audio_type: Mapped[str | None] = mapped_column(String(100), nullable=True)
    nbest: Mapped[list[list[Any]] | None] = mapped_column(JSON, nullable=True)
    request_id: Mapped[str | None] = mapped_column(String(128), nullable=True)
    version: Mapped[int] = mapped_column(Integer)  # the learner's version the write that made it gave


class WriteRow(Base):
    """One write to a learner's descriptions; ``version`` is the learner's version it made."""

    __tablename__ = "description_writes"

    learner_id: Mapped[int] = mapped_column(ForeignKey("learners.id", ondelete="CASCADE"), primary_key=True)
    version: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    kind: Mapped[str] = mapped_column(String(16))
    description_id: Mapped[int] = mapped_column(Integer)
    created: Mapped[datetime] = mapped_column(DateTime(timezone=True))


class ModelRow(Base):
    """A network learned from a learner at one of its versions."""

    __tablename__ = "model_versions"

    learner_id: Mapped[int] = mapped_column(ForeignKey("learners.id", ondelete="CASCADE"), primary_key=True)
    version: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    created: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    summary: Mapped[dict[str, Any]] = mapped_column(JSON)
    model_json: Mapped[str] = mapped_column(Text)
