"""The teaching store: what people taught the robot, kept in a database (docs/store.md).

Learners, their experiences (with descriptors, pictures and clips), the descriptions
people gave (with audio and the recognizer's n-best lists) and the models learned
after each change, in SQLite by default or any SQLAlchemy database (PostgreSQL for a
lab). :func:`export_learner` and :func:`import_learner` write and read the authors'
layout, so ``langboot learn`` and ``langboot report`` run on what was taught.

Needs the ``teach`` extra (SQLAlchemy, Alembic); PostgreSQL also the ``postgres`` extra.
"""

from langboot.errors import MissingExtraError

try:
    import alembic  # noqa: F401
    import sqlalchemy  # noqa: F401
except ImportError as _exc:  # pragma: no cover - the extra is installed in development
    raise MissingExtraError("teach", getattr(_exc, "name", None) or "sqlalchemy",
                            needed_by="the teaching store (langboot.store)") from None

from langboot.store.core import (
    DATABASE_ENV,
    DEFAULT_DATABASE,
    MAX_AUDIO_BYTES,
    MAX_CLIP_BYTES,
    MAX_STILL_BYTES,
    MAX_TEXT_CHARS,
    DatabaseError,
    TeachStore,
    database_url,
    default_database,
    learner_schema,
    mask_url,
)
from langboot.store.errors import (
    DuplicateLearnerError,
    InvalidFieldError,
    NothingToUndoError,
    StaleVersionError,
    StoreError,
    StoreSizeError,
    UnknownExperienceError,
    UnknownLearnerError,
)
from langboot.store.layout import TEACH_JSON, export_learner, import_learner
from langboot.store.records import Description, Experience, Learner, ModelVersion

__all__ = [
    "DATABASE_ENV",
    "DEFAULT_DATABASE",
    "MAX_AUDIO_BYTES",
    "MAX_CLIP_BYTES",
    "MAX_STILL_BYTES",
    "MAX_TEXT_CHARS",
    "DatabaseError",
    "Description",
    "DuplicateLearnerError",
    "Experience",
    "InvalidFieldError",
    "Learner",
    "ModelVersion",
    "NothingToUndoError",
    "StaleVersionError",
    "TEACH_JSON",
    "StoreError",
    "StoreSizeError",
    "TeachStore",
    "UnknownExperienceError",
    "UnknownLearnerError",
    "database_url",
    "default_database",
    "export_learner",
    "import_learner",
    "learner_schema",
    "mask_url",
]
