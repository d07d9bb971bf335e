"""The teaching store: learners, their experiences, descriptions and models in a database.

SQLite by default (one file, WAL journal, ``synchronous=FULL``: a write is on disk when
the call returns), any SQLAlchemy URL otherwise (PostgreSQL for a lab sharing one
robot). Every write is one transaction that first locks its learner's row (SQLite: the
database's write lock, taken at ``BEGIN IMMEDIATE``; PostgreSQL: ``SELECT ... FOR
UPDATE``), so writes to one learner are serial and none is lost or doubled.
"""

from __future__ import annotations

import contextvars
import math
import os
import re
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, create_engine, event, func, select, text
from sqlalchemy.engine import URL, make_url
from sqlalchemy.exc import ArgumentError, IntegrityError, NoSuchModuleError, OperationalError
from sqlalchemy.exc import DatabaseError as SQLDatabaseError
from sqlalchemy.orm import Session
from sqlalchemy.pool import StaticPool

from langboot.data.descriptors import PERCEIVED_NODES, layout_of
from langboot.data.schema import Schema
from langboot.errors import MissingExtraError, UnknownValueError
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
from langboot.store.models import (
    DescriptionRow,
    ExperienceRow,
    LearnerRow,
    MediaRow,
    ModelRow,
    WriteRow,
)
from langboot.store.records import ORIGINS, SOURCES, STATUSES, Description, Experience, Learner, ModelVersion

#: The default database: a SQLite file under ``$XDG_DATA_HOME`` (``~/.local/share``).
DEFAULT_DATABASE = "~/.local/share/langboot/teach.sqlite"
#: The environment variable naming the database when none is given.
DATABASE_ENV = "LANGBOOT_DATABASE"

#: Sizes the store accepts, checked before any work.
MAX_TEXT_CHARS = 500
MAX_AUDIO_BYTES = 16 * 2**20
MAX_CLIP_BYTES = 20 * 10**6
MAX_STILL_BYTES = 2 * 10**6
MAX_STILLS = 16
MAX_NBEST = 100
MAX_MODEL_BYTES = 64 * 2**20
MAX_NOTE_CHARS = 2000

_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}")
_MIME = re.compile(r"[a-z0-9.+-]+/[a-z0-9.+-]+(;[ -~]{0,60})?")
_REQUEST_ID = re.compile(r"[ -~]{1,128}")
_MIGRATIONS = Path(__file__).parent / "migrations"
_PG_LOCK = 7_242_012  # the advisory lock that serialises schema upgrades on PostgreSQL
_BUSY_MS = 30_000


def default_database() -> Path:
    """The default SQLite file: ``$XDG_DATA_HOME/langboot/teach.sqlite`` (``~/.local/share``)."""
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "langboot" / "teach.sqlite"


def database_url(url: str | os.PathLike[str] | None = None) -> URL:
    """The SQLAlchemy URL of ``url``: None -> ``$LANGBOOT_DATABASE`` or the default file; a path -> SQLite.

    ``postgresql://`` and ``postgres://`` URLs use psycopg 3 (``postgresql+psycopg://``).

    Raises
    ------
    InvalidFieldError
        For a URL SQLAlchemy cannot read (the message masks any password).
    """
    if url is None:
        url = os.environ.get(DATABASE_ENV) or None
    if url is None:
        return URL.create("sqlite", database=str(default_database()))
    s = os.fspath(url)
    if not s.strip():
        raise InvalidFieldError("database", "empty: give a file name or a URL such as postgresql://host/db")
    if "://" not in s:
        return URL.create("sqlite", database=str(Path(s).expanduser().absolute()))
    try:
        u = make_url(s)
    except ArgumentError:
        raise InvalidFieldError("database", f"{_mask_text(s)!r} is not a database URL "
                                            "(e.g. sqlite:///teach.sqlite, postgresql://user@host/db)") from None
    if u.drivername in ("postgresql", "postgres"):
        u = u.set(drivername="postgresql+psycopg")
    return u


def mask_url(url: str | URL) -> str:
    """``url`` with its password shown as ``***``."""
    if isinstance(url, URL):
        return url.render_as_string(hide_password=True)
    return _mask_text(url)


def _mask_text(s: str) -> str:
    return re.sub(r"(://[^:/@\s]*:)[^@/\s]*@", r"\1***@", s)


def _now() -> datetime:
    return datetime.now(UTC)


def _utc(t: datetime) -> datetime:
    return t.replace(tzinfo=UTC) if t.tzinfo is None else t.astimezone(UTC)


def _sniff_image(data: bytes) -> str:
    if data.startswith(b"\x89PNG\r\n\x1a\n"):
        return "image/png"
    if data.startswith(b"\xff\xd8\xff"):
        return "image/jpeg"
    if data[:4] == b"RIFF" and data[8:12] == b"WEBP":
        return "image/webp"
    if data[:6] in (b"GIF87a", b"GIF89a"):
        return "image/gif"
    return "application/octet-stream"


# -- checks (before any work) ---------------------------------------------------------
def check_name(name: object, field: str = "name") -> str:
    """A learner name: 1-64 characters of ``A-Z a-z 0-9 _ . -``, not starting with ``.`` or ``-``."""
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        shown = repr(name) if not isinstance(name, str) or len(name) <= 70 else repr(name[:67] + "...")
        raise InvalidFieldError(field, f"a learner name is 1-64 characters of letters, digits, '_', '.' and '-' "
                                       f"(not starting with '.' or '-'); got {shown}")
    return name


def _check_bytes(field: str, data: object, maximum: int) -> bytes:
    if not isinstance(data, bytes | bytearray | memoryview):
        raise InvalidFieldError(field, f"must be bytes; got {type(data).__name__}")
    data = bytes(data)
    if len(data) > maximum:
        raise StoreSizeError(field, len(data), maximum, "bytes")
    if not data:
        raise InvalidFieldError(field, "is empty")
    return data


def _check_str(field: str, value: object, maximum: int, *, empty: bool = False) -> str:
    if not isinstance(value, str):
        raise InvalidFieldError(field, f"must be a string; got {type(value).__name__}")
    if len(value) > maximum:
        raise StoreSizeError(field, len(value), maximum, "characters")
    if not empty and not value.strip():
        raise InvalidFieldError(field, "is empty")
    if "\x00" in value:
        raise InvalidFieldError(field, "holds a NUL character")
    return value


def _check_text(field: str, value: object) -> str:
    s = _check_str(field, value, MAX_TEXT_CHARS)
    if any(c in s for c in "\t\r\n"):
        s = " ".join(s.split())  # one line: tabs and line breaks would break the authors' layout
    return s


def _check_mime(field: str, value: object) -> str:
    s = _check_str(field, value, 100)
    if not _MIME.fullmatch(s):
        raise InvalidFieldError(field, f"must be a media type such as 'audio/wav'; got {s[:40]!r}")
    return s


def _check_version(field: str, value: object) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise InvalidFieldError(field, f"must be a whole number >= 0; got {value!r}")
    return value


def _check_float(field: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidFieldError(field, f"must be a number; got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise InvalidFieldError(field, f"must be finite; got {x}")
    return x


def _check_str_map(field: str, value: object, *, maximum: int = 64) -> dict[str, str]:
    if not isinstance(value, Mapping):
        raise InvalidFieldError(field, f"must be a mapping of names to values; got {type(value).__name__}")
    if len(value) > maximum:
        raise StoreSizeError(field, len(value), maximum, "entries")
    out = {}
    for k, v in value.items():
        out[_check_str(f"{field} key", k, 64)] = _check_str(f"{field}[{k!r}]", v, 64)
    return out


def _check_nbest(value: object) -> list[list[Any]] | None:
    if value is None:
        return None
    if isinstance(value, str | bytes) or not isinstance(value, Sequence):
        raise InvalidFieldError("nbest", "must be a list of (text, score) pairs")
    if len(value) > MAX_NBEST:
        raise StoreSizeError("nbest", len(value), MAX_NBEST, "hypotheses")
    out: list[list[Any]] = []
    for i, pair in enumerate(value):
        if isinstance(pair, str | bytes) or not isinstance(pair, Sequence) or len(pair) != 2:
            raise InvalidFieldError(f"nbest[{i}]", f"must be a (text, score) pair; got {str(pair)[:60]}")
        out.append([_check_str(f"nbest[{i}] text", pair[0], MAX_TEXT_CHARS, empty=True),
                    _check_float(f"nbest[{i}] score", pair[1])])
    return out


def normalize_schema(schema: object) -> dict[str, Any] | None:
    """``{"variables": [...]}`` of a :class:`~langboot.data.Schema`, its ``to_dict()`` list, or that dict."""
    if schema is None:
        return None
    if isinstance(schema, Schema):
        s = schema
    else:
        data = schema.get("variables") if isinstance(schema, Mapping) else schema
        try:
            s = Schema.from_dict(data)  # type: ignore[arg-type]
        except (TypeError, ValueError) as exc:
            raise InvalidFieldError("schema", f"not a schema ({exc})") from None
    if not s.affordance_names:
        raise InvalidFieldError("schema", "has no affordance nodes")
    return {"variables": s.to_dict()}


def learner_schema(learner: Learner) -> Schema:
    """The schema a learner's experiences follow: its own, or the paper's (without words)."""
    if learner.schema is not None:
        return Schema.from_dict(learner.schema["variables"])
    paper = Schema.paper()
    return paper.subschema(paper.affordance_names)


def _check_record(field: str, record: object, schema: Schema) -> dict[str, str]:
    rec = _check_str_map(field, record)
    names = schema.affordance_names
    missing = [n for n in names if n not in rec]
    if missing:
        raise InvalidFieldError(field, f"lacks the node(s) {', '.join(missing)} (needs {', '.join(names)})")
    for k, v in rec.items():
        if k not in names:
            raise UnknownValueError("node", k, names, context=f"in {field}")
        if v not in schema[k].values:
            raise UnknownValueError("value", v, schema[k].values, context=f"of node {k!r} in {field}")
    return {n: rec[n] for n in names}


def _check_descriptors(value: object) -> dict[str, list[float]] | None:
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise InvalidFieldError("descriptors", "must map each perceived node to its numbers")
    out = {}
    for node in PERCEIVED_NODES:
        if node not in value:
            raise InvalidFieldError("descriptors", f"lacks the node {node!r} (needs {', '.join(PERCEIVED_NODES)})")
        row = value[node]
        if isinstance(row, str | bytes) or not isinstance(row, Sequence):
            try:
                row = list(row)  # a numpy array
            except TypeError:
                raise InvalidFieldError(f"descriptors[{node!r}]", "must be a sequence of numbers") from None
        try:
            layout_of(node, len(row))
        except ValueError as exc:
            raise InvalidFieldError(f"descriptors[{node!r}]", str(exc)) from None
        out[node] = [_check_float(f"descriptors[{node!r}][{i}]", x) for i, x in enumerate(row)]
    extra = [k for k in value if k not in PERCEIVED_NODES]
    if extra:
        raise UnknownValueError("node", str(extra[0]), PERCEIVED_NODES, context="in descriptors")
    return out


# -- conversions ----------------------------------------------------------------------
def _description(row: DescriptionRow, learner: str) -> Description:
    return Description(
        id=row.id, learner=learner, experience_id=row.experience_id, created=_utc(row.created), text=row.text,
        source=row.source, status=row.status, replaced_by=row.replaced_by, has_audio=row.audio is not None,
        audio_type=row.audio_type,
        nbest=None if row.nbest is None else tuple((str(t), float(s)) for t, s in row.nbest),
        request_id=row.request_id, version=row.version,
    )


def _experience(row: ExperienceRow, learner: str) -> Experience:
    return Experience(
        id=row.id, learner=learner, created=_utc(row.created), action=row.action, object=row.object,
        record=dict(row.record), truth=None if row.truth is None else dict(row.truth), event=row.event,
        params={k: float(v) for k, v in row.params.items()},
        descriptors=None if row.descriptors is None else {k: tuple(map(float, v)) for k, v in row.descriptors.items()},
        n_stills=row.n_stills, has_clip=row.has_clip,
    )


def _model(row: ModelRow, learner: str, *, body: bool) -> ModelVersion:
    return ModelVersion(learner, row.version, _utc(row.created), dict(row.summary), row.model_json if body else None)


class DatabaseError(StoreError, RuntimeError):
    """The database could not be opened or refused a statement (the message masks any password)."""


class TeachStore:
    """The learners and what they were taught, in a database (see the module docstring).

    Open with :meth:`open`; close with :meth:`close` (or use it as a context manager).
    Safe to share between threads and processes: every method is one transaction.
    """

    def __init__(self, engine: Engine, url: URL) -> None:
        self._engine = engine
        # Writes take the write lock at BEGIN on SQLite (no lock upgrade, so no deadlock).
        self._wengine = engine.execution_options(langboot_write=True)
        self._url = url
        self.url: str = mask_url(url)
        self._password = url.password
        self._batch: contextvars.ContextVar[tuple[str, Session, LearnerRow] | None] = contextvars.ContextVar(
            f"langboot_store_batch_{id(self)}", default=None)

    # -- opening ----------------------------------------------------------------------
    @classmethod
    def open(cls, url: str | os.PathLike[str] | None = None) -> TeachStore:
        """Open (and create or upgrade to the newest schema) the database at ``url``.

        Parameters
        ----------
        url : str or path, optional
            None: ``$LANGBOOT_DATABASE``, else the default SQLite file
            (:func:`default_database`); a path: a SQLite file; a URL: any SQLAlchemy
            database URL (``postgresql://user:password@host/db`` uses psycopg 3).

        Raises
        ------
        MissingExtraError
            When the database's driver is not installed.
        DatabaseError
            When the database cannot be opened (the message masks any password).
        """
        u = database_url(url)
        kwargs: dict[str, Any] = {}
        if u.get_backend_name() == "sqlite":
            db = u.database or ""
            if db and db != ":memory:" and not db.startswith("file:"):
                try:
                    Path(db).parent.mkdir(parents=True, exist_ok=True)
                except OSError as exc:
                    raise DatabaseError(f"cannot create the folder of the teaching database {db} "
                                        f"({exc.strerror})") from None
            else:
                kwargs["poolclass"] = StaticPool  # one in-memory database, shared by every use
            kwargs["connect_args"] = {"timeout": _BUSY_MS / 1000, "check_same_thread": False}
        try:
            engine = create_engine(u, **kwargs)
        except (NoSuchModuleError, ModuleNotFoundError) as exc:
            module = getattr(exc, "name", None) or "the database driver"
            extra = "postgres" if u.get_backend_name() == "postgresql" else "teach"
            raise MissingExtraError(extra, module, needed_by=f"the database {mask_url(u)}") from None
        if engine.dialect.name == "sqlite":
            _sqlite_setup(engine)
        store = cls(engine, u)
        try:
            store._upgrade()
        except BaseException:
            engine.dispose()
            raise
        return store

    def _upgrade(self) -> None:
        from alembic import command
        from alembic.config import Config

        with self._db_errors(), self._wengine.begin() as conn:
            if conn.dialect.name == "postgresql":
                conn.execute(text("SELECT pg_advisory_xact_lock(:k)"), {"k": _PG_LOCK})
            cfg = Config()
            cfg.set_main_option("script_location", str(_MIGRATIONS))
            cfg.attributes["connection"] = conn
            command.upgrade(cfg, "head")

    def close(self) -> None:
        """Close every connection."""
        self._engine.dispose()

    def __enter__(self) -> TeachStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"TeachStore({self.url!r})"

    @property
    def dialect(self) -> str:
        """``"sqlite"``, ``"postgresql"``, ..."""
        return self._engine.dialect.name

    # -- sessions ---------------------------------------------------------------------
    def _mask(self, s: str) -> str:
        s = _mask_text(s)
        return s.replace(self._password, "***") if self._password else s

    @contextmanager
    def _db_errors(self) -> Iterator[None]:
        try:
            yield
        except IntegrityError:
            raise
        except (OperationalError, SQLDatabaseError) as exc:
            lines = str(getattr(exc, "orig", None) or exc).strip().splitlines()
            reason = lines[0] if lines else type(exc).__name__
            raise DatabaseError(f"the teaching database {self.url}: {self._mask(reason)}") from None

    @contextmanager
    def _read(self) -> Iterator[Session]:
        with self._db_errors(), Session(self._engine) as s, s.begin():
            yield s

    @contextmanager
    def batch(self, learner: str) -> Iterator[None]:
        """Make every write to ``learner`` in the block one transaction: all or nothing, and fast.

        Reads in the block see the database as it was before it. Writes to other
        learners in the block are an error.
        """
        if self._batch.get() is not None:
            raise InvalidFieldError("learner", "a batch is already open in this thread")
        with self._write(learner) as (s, row):
            token = self._batch.set((learner, s, row))
            try:
                yield
            finally:
                self._batch.reset(token)

    @contextmanager
    def _write(self, name: str) -> Iterator[tuple[Session, LearnerRow]]:
        """A transaction holding the lock of learner ``name``'s row."""
        batch = self._batch.get()
        if batch is not None:
            if batch[0] != name:
                raise InvalidFieldError("learner", f"a batch of writes to {batch[0]!r} is open; {name!r} waits")
            with batch[1].begin_nested():  # a failed write undoes itself, not the batch
                yield batch[1], batch[2]
            return
        with self._db_errors(), Session(self._wengine, expire_on_commit=False) as s, s.begin():
            found = s.scalars(select(LearnerRow).where(LearnerRow.name == name).with_for_update()).one_or_none()
            if found is None:
                raise UnknownLearnerError(name, s.scalars(select(LearnerRow.name).order_by(LearnerRow.name)))
            yield s, found

    def _learner_row(self, s: Session, name: str) -> LearnerRow:
        row = s.scalars(select(LearnerRow).where(LearnerRow.name == name)).one_or_none()
        if row is None:
            raise UnknownLearnerError(name, s.scalars(select(LearnerRow.name).order_by(LearnerRow.name)))
        return row

    def _learner(self, s: Session, row: LearnerRow) -> Learner:
        n_exp = s.scalar(select(func.count()).where(ExperienceRow.learner_id == row.id)) or 0
        n_desc = s.scalar(select(func.count()).where(DescriptionRow.learner_id == row.id,
                                                     DescriptionRow.status == "active")) or 0
        return Learner(row.name, row.origin, _utc(row.created), row.version, n_exp, n_desc, row.schema_json, row.note)

    # -- learners ---------------------------------------------------------------------
    def create_learner(self, name: str, *, origin: str, schema: object = None, note: str = "",
                       created: datetime | None = None) -> Learner:
        """A new learner with no experience.

        Parameters
        ----------
        name : str
            1-64 characters of ``A-Z a-z 0-9 _ . -`` (not starting with ``.`` or ``-``).
        origin : {"empty", "model", "authors", "import"}
        schema : Schema, list or dict, optional
            The nodes its experiences use (stored as ``{"variables": [...]}``); None:
            the paper's affordance nodes.
        note : str
        created : datetime, optional
            When it was made (default now; an import keeps the original's).

        Raises
        ------
        DuplicateLearnerError, InvalidFieldError
        """
        check_name(name)
        if origin not in ORIGINS:
            raise InvalidFieldError("origin", f"must be one of {', '.join(ORIGINS)}; got {origin!r}")
        note = _check_str("note", note, MAX_NOTE_CHARS, empty=True)
        sch = normalize_schema(schema)
        row = LearnerRow(name=name, origin=origin, created=_utc(created) if created else _now(), version=0,
                         schema_json=sch, note=note)
        try:
            with self._db_errors(), Session(self._wengine, expire_on_commit=False) as s, s.begin():
                s.add(row)
        except IntegrityError:
            raise DuplicateLearnerError(name) from None
        return self.learner(name)

    def learners(self) -> list[Learner]:
        """Every learner, by name."""
        with self._read() as s:
            return [self._learner(s, r) for r in s.scalars(select(LearnerRow).order_by(LearnerRow.name))]

    def learner(self, name: str) -> Learner:
        """The learner ``name``; :class:`UnknownLearnerError` (with a close name) if there is none."""
        with self._read() as s:
            return self._learner(s, self._learner_row(s, name))

    def delete_learner(self, name: str) -> None:
        """Delete learner ``name`` and everything it was taught."""
        with self._write(name) as (s, row):
            for table in (MediaRow, DescriptionRow, WriteRow, ModelRow, ExperienceRow):
                s.query(table).filter(table.learner_id == row.id).delete(synchronize_session=False)
            s.delete(row)

    # -- experiences ------------------------------------------------------------------
    def add_experience(
        self, learner: str, *, action: str, object: str, record: Mapping[str, str],
        truth: Mapping[str, str] | None = None, event: str = "", params: Mapping[str, float] | None = None,
        descriptors: Mapping[str, Sequence[float]] | None = None, stills: Sequence[bytes] = (),
        clip: bytes | None = None, clip_type: str = "video/mp4", created: datetime | None = None,
    ) -> Experience:
        """Store one thing the robot did; its id is the learner's next (1, 2, ...).

        Parameters
        ----------
        record : mapping
            The values of the learner's affordance nodes the robot perceived.
        truth : mapping, optional
            The simulator's readings (kept for measurement, never learned from).
        event, params, descriptors, stills, clip, clip_type
            What happened in words, the action's parameters, the continuous descriptors
            (one sequence per perceived node), pictures (PNG/JPEG, each at most 2 MB),
            the video clip (at most 20 MB).

        Raises
        ------
        StoreSizeError, InvalidFieldError, UnknownValueError, UnknownLearnerError
        """
        action = _check_str("action", action, 64)
        obj = _check_str("object", object, 200)
        event = _check_str("event", event, MAX_TEXT_CHARS, empty=True)
        if isinstance(stills, bytes | bytearray) or not isinstance(stills, Sequence):
            raise InvalidFieldError("stills", "must be a list of pictures (bytes)")
        if len(stills) > MAX_STILLS:
            raise StoreSizeError("stills", len(stills), MAX_STILLS, "pictures")
        pics = [_check_bytes(f"stills[{i}]", p, MAX_STILL_BYTES) for i, p in enumerate(stills)]
        movie = None if clip is None else _check_bytes("clip", clip, MAX_CLIP_BYTES)
        ctype = _check_mime("clip_type", clip_type)
        prm = {}
        if params is not None:
            if not isinstance(params, Mapping):
                raise InvalidFieldError("params", "must map names to numbers")
            if len(params) > 64:
                raise StoreSizeError("params", len(params), 64, "entries")
            prm = {_check_str("params key", k, 64): _check_float(f"params[{k!r}]", v) for k, v in params.items()}
        tru = None if truth is None else _check_str_map("truth", truth)
        desc = _check_descriptors(descriptors)
        with self._write(learner) as (s, row):
            schema = learner_schema(self._learner(s, row))
            rec = _check_record("record", record, schema)
            eid = (s.scalar(select(func.max(ExperienceRow.id)).where(ExperienceRow.learner_id == row.id)) or 0) + 1
            er = ExperienceRow(learner_id=row.id, id=eid, created=_utc(created) if created else _now(),
                               action=action, object=obj, record=rec, truth=tru, event=event, params=prm,
                               descriptors=desc, n_stills=len(pics), has_clip=movie is not None)
            s.add(er)
            s.flush()
            for i, p in enumerate(pics):
                s.add(MediaRow(learner_id=row.id, experience_id=eid, kind=f"still{i}", mime=_sniff_image(p), data=p))
            if movie is not None:
                s.add(MediaRow(learner_id=row.id, experience_id=eid, kind="clip", mime=ctype, data=movie))
            return _experience(er, learner)

    def experiences(self, learner: str) -> list[Experience]:
        """The learner's experiences, in order (ids 1, 2, ...)."""
        with self._read() as s:
            row = self._learner_row(s, learner)
            q = select(ExperienceRow).where(ExperienceRow.learner_id == row.id).order_by(ExperienceRow.id)
            return [_experience(r, learner) for r in s.scalars(q)]

    def _experience_row(self, s: Session, row: LearnerRow, experience_id: int) -> ExperienceRow:
        er = s.get(ExperienceRow, (row.id, experience_id)) if isinstance(experience_id, int) else None
        if er is None:
            n = s.scalar(select(func.count()).where(ExperienceRow.learner_id == row.id)) or 0
            raise UnknownExperienceError(row.name, "experience", experience_id, n)
        return er

    def experience(self, learner: str, experience_id: int) -> Experience:
        """One experience; :class:`UnknownExperienceError` if the learner has no such id."""
        with self._read() as s:
            return _experience(self._experience_row(s, self._learner_row(s, learner), experience_id), learner)

    def media(self, learner: str, experience_id: int, kind: str) -> tuple[bytes, str]:
        """An experience's ``"clip"`` or ``"still0"``, ``"still1"``, ...: ``(bytes, media type)``."""
        with self._read() as s:
            row = self._learner_row(s, learner)
            er = self._experience_row(s, row, experience_id)
            m = s.get(MediaRow, (row.id, experience_id, kind)) if isinstance(kind, str) else None
            if m is None:
                have = [f"still{i}" for i in range(er.n_stills)] + (["clip"] if er.has_clip else [])
                raise InvalidFieldError("kind", f"experience {experience_id} of {learner!r} has no {kind!r} "
                                                f"(it has: {', '.join(have) or 'no media'})")
            return bytes(m.data), m.mime

    # -- descriptions -----------------------------------------------------------------
    def _check_expected(self, row: LearnerRow, expected_version: int | None) -> None:
        if expected_version is not None and expected_version != row.version:
            raise StaleVersionError(row.name, expected_version, row.version)

    def _log(self, s: Session, row: LearnerRow, kind: str, description_id: int) -> int:
        row.version += 1
        s.add(WriteRow(learner_id=row.id, version=row.version, kind=kind, description_id=description_id,
                       created=_now()))
        return row.version

    def add_description(
        self, learner: str, experience_id: int, *, text: str, source: str = "typed", audio: bytes | None = None,
        audio_type: str | None = None, nbest: Sequence[tuple[str, float]] | None = None,
        expected_version: int | None = None, request_id: str | None = None, created: datetime | None = None,
    ) -> Description:
        """Store what a person said happened in an experience (durable when it returns).

        The learner's version goes up by one.

        Parameters
        ----------
        text : str
            At most 500 characters (tabs and line breaks become spaces).
        source : {"typed", "spoken", "imported"}
        audio, audio_type
            The recording (at most 16 MiB) and its media type.
        nbest : list of (text, score), optional
            The recognizer's hypotheses.
        expected_version : int, optional
            The learner's version the writer saw; another is a :class:`StaleVersionError`.
        request_id : str, optional
            A retry with a request id already stored returns that description (no duplicate).

        Raises
        ------
        StaleVersionError, UnknownExperienceError, UnknownLearnerError, StoreSizeError, InvalidFieldError
        """
        txt = _check_text("text", text)
        if source not in SOURCES:
            raise InvalidFieldError("source", f"must be one of {', '.join(SOURCES)}; got {source!r}")
        sound = None if audio is None else _check_bytes("audio", audio, MAX_AUDIO_BYTES)
        atype = None
        if sound is not None:
            atype = "application/octet-stream" if audio_type is None else _check_mime("audio_type", audio_type)
        elif audio_type is not None:
            raise InvalidFieldError("audio_type", "given without audio")
        hyps = _check_nbest(nbest)
        _check_version("expected_version", expected_version)
        if request_id is not None:
            if not isinstance(request_id, str) or not _REQUEST_ID.fullmatch(request_id):
                raise InvalidFieldError("request_id", "must be 1-128 printable ASCII characters")
        with self._write(learner) as (s, row):
            if request_id is not None:
                old = s.scalars(select(DescriptionRow).where(DescriptionRow.learner_id == row.id,
                                                             DescriptionRow.request_id == request_id)).one_or_none()
                if old is not None:
                    if old.experience_id != experience_id or old.text != txt:
                        raise InvalidFieldError("request_id", f"{request_id!r} was already used for description "
                                                              f"{old.id} (experience {old.experience_id}, another "
                                                              "text): a request id names one request")
                    return _description(old, learner)
            self._check_expected(row, expected_version)
            self._experience_row(s, row, experience_id)
            did = (s.scalar(select(func.max(DescriptionRow.id)).where(DescriptionRow.learner_id == row.id)) or 0) + 1
            version = self._log(s, row, "add", did)
            d = DescriptionRow(learner_id=row.id, id=did, experience_id=experience_id,
                               created=_utc(created) if created else _now(), text=txt, source=source,
                               status="active", replaced_by=None, audio=sound, audio_type=atype, nbest=hyps,
                               request_id=request_id, version=version)
            s.add(d)
            return _description(d, learner)

    def undo_last(self, learner: str, *, expected_version: int | None = None) -> Description:
        """Mark the newest active description undone (kept); the version goes up by one.

        Raises
        ------
        NothingToUndoError, StaleVersionError, UnknownLearnerError
        """
        _check_version("expected_version", expected_version)
        with self._write(learner) as (s, row):
            self._check_expected(row, expected_version)
            d = s.scalars(select(DescriptionRow).where(DescriptionRow.learner_id == row.id,
                                                       DescriptionRow.status == "active")
                          .order_by(DescriptionRow.id.desc()).limit(1)).one_or_none()
            if d is None:
                raise NothingToUndoError(f"learner {learner!r} has no active description to undo")
            d.status = "undone"
            self._log(s, row, "undo", d.id)
            return _description(d, learner)

    def correct(self, learner: str, description_id: int, text: str, *,
                expected_version: int | None = None, created: datetime | None = None) -> Description:
        """Replace an active description's text: the old one is kept as ``replaced``.

        The new description has the same experience, source, audio and n-best list.

        Returns
        -------
        Description
            The new description.

        Raises
        ------
        UnknownExperienceError, InvalidFieldError, StaleVersionError, UnknownLearnerError
        """
        txt = _check_text("text", text)
        _check_version("expected_version", expected_version)
        with self._write(learner) as (s, row):
            self._check_expected(row, expected_version)
            old = s.get(DescriptionRow, (row.id, description_id)) if isinstance(description_id, int) else None
            if old is None:
                n = s.scalar(select(func.max(DescriptionRow.id)).where(DescriptionRow.learner_id == row.id)) or 0
                raise UnknownExperienceError(learner, "description", description_id, n)
            if old.status != "active":
                by = f" by {old.replaced_by}" if old.replaced_by is not None else ""
                raise InvalidFieldError("description_id", f"description {description_id} of {learner!r} is "
                                                          f"{old.status}{by}: only an active one can be corrected")
            did = (s.scalar(select(func.max(DescriptionRow.id)).where(DescriptionRow.learner_id == row.id)) or 0) + 1
            version = self._log(s, row, "correct", did)
            new = DescriptionRow(learner_id=row.id, id=did, experience_id=old.experience_id,
                                 created=_utc(created) if created else _now(),
                                 text=txt, source=old.source, status="active", replaced_by=None, audio=old.audio,
                                 audio_type=old.audio_type, nbest=old.nbest, request_id=None, version=version)
            s.add(new)
            old.status, old.replaced_by = "replaced", did
            return _description(new, learner)

    def descriptions(self, learner: str, *, active_only: bool = True) -> list[Description]:
        """The learner's descriptions in order (only the active ones, by default)."""
        with self._read() as s:
            row = self._learner_row(s, learner)
            q = select(DescriptionRow).where(DescriptionRow.learner_id == row.id)
            if active_only:
                q = q.where(DescriptionRow.status == "active")
            return [_description(r, learner) for r in s.scalars(q.order_by(DescriptionRow.id))]

    def audio(self, learner: str, description_id: int) -> tuple[bytes, str]:
        """A description's recording: ``(bytes, media type)``."""
        with self._read() as s:
            row = self._learner_row(s, learner)
            d = s.get(DescriptionRow, (row.id, description_id)) if isinstance(description_id, int) else None
            if d is None:
                n = s.scalar(select(func.max(DescriptionRow.id)).where(DescriptionRow.learner_id == row.id)) or 0
                raise UnknownExperienceError(learner, "description", description_id, n)
            if d.audio is None:
                raise InvalidFieldError("description_id", f"description {description_id} of {learner!r} has no audio")
            return bytes(d.audio), d.audio_type or "application/octet-stream"

    def writes(self, learner: str) -> list[tuple[int, str, int]]:
        """The learner's history: ``(version, "add" | "undo" | "correct", description id)`` per write."""
        with self._read() as s:
            row = self._learner_row(s, learner)
            q = select(WriteRow).where(WriteRow.learner_id == row.id).order_by(WriteRow.version)
            return [(w.version, w.kind, w.description_id) for w in s.scalars(q)]

    # -- models -----------------------------------------------------------------------
    def save_model(self, learner: str, *, version: int, model_json: str,
                   summary: Mapping[str, Any] | None = None) -> ModelVersion:
        """Keep the network learned at the learner's ``version`` (idempotent: a second save returns the first).

        Raises
        ------
        InvalidFieldError
            For a version the learner has not reached.
        StoreSizeError, UnknownLearnerError
        """
        v = _check_version("version", version)
        body = _check_str("model_json", model_json, MAX_MODEL_BYTES)
        summ = dict(summary or {})
        import json

        try:
            json.dumps(summ, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise InvalidFieldError("summary", f"must be JSON ({exc})") from None
        with self._write(learner) as (s, row):
            assert v is not None
            if v > row.version:
                raise InvalidFieldError("version", f"learner {learner!r} is at version {row.version}; "
                                                   f"no model can be fitted on version {v} yet")
            old = s.get(ModelRow, (row.id, v))
            if old is not None:
                return _model(old, learner, body=False)
            m = ModelRow(learner_id=row.id, version=v, created=_now(), summary=summ, model_json=body)
            s.add(m)
            return _model(m, learner, body=False)

    def latest_model(self, learner: str) -> ModelVersion | None:
        """The newest model (with its JSON), or None."""
        with self._read() as s:
            row = self._learner_row(s, learner)
            m = s.scalars(select(ModelRow).where(ModelRow.learner_id == row.id)
                          .order_by(ModelRow.version.desc()).limit(1)).one_or_none()
            return None if m is None else _model(m, learner, body=True)

    def models(self, learner: str) -> list[ModelVersion]:
        """Every model's metadata, oldest first (no JSON bodies)."""
        with self._read() as s:
            row = self._learner_row(s, learner)
            q = select(ModelRow.version, ModelRow.created, ModelRow.summary).where(ModelRow.learner_id == row.id)
            return [ModelVersion(learner, v, _utc(c), dict(sm)) for v, c, sm in s.execute(q.order_by(ModelRow.version))]

    # -- integrity --------------------------------------------------------------------
    def check_integrity(self) -> list[str]:
        """What is wrong with the database; empty when it is sound.

        SQLite's ``PRAGMA integrity_check`` and ``foreign_key_check``; then per learner:
        its version equals its number of description writes, numbered 1..version; every
        description was made by one write and every undone one undone by one; a
        replaced one points to a later description of the same experience; no request
        id is stored twice; ids are 1..n; media match their experience; no model is
        newer than its learner.
        """
        problems: list[str] = []
        with self._read() as s:
            if self.dialect == "sqlite":
                rows = [r[0] for r in s.execute(text("PRAGMA integrity_check"))]
                if rows != ["ok"]:
                    problems += [f"sqlite integrity_check: {r}" for r in rows]
                problems += [f"sqlite foreign_key_check: table {r[0]} row {r[1]} refers to a missing {r[2]}"
                             for r in s.execute(text("PRAGMA foreign_key_check"))]
            for row in s.scalars(select(LearnerRow).order_by(LearnerRow.name)):
                problems += self._check_learner(s, row)
        return problems

    def _check_learner(self, s: Session, row: LearnerRow) -> list[str]:
        out: list[str] = []
        name = f"learner {row.name!r}"
        writes = list(s.scalars(select(WriteRow).where(WriteRow.learner_id == row.id).order_by(WriteRow.version)))
        versions = [w.version for w in writes]
        if versions != list(range(1, row.version + 1)):
            out.append(f"{name}: version {row.version} but its {len(writes)} description writes are numbered "
                       f"{versions[:5]}{'...' if len(versions) > 5 else ''}")
        descs = {d.id: d for d in s.scalars(select(DescriptionRow).where(DescriptionRow.learner_id == row.id))}
        if sorted(descs) != list(range(1, len(descs) + 1)):
            out.append(f"{name}: description ids are not 1..{len(descs)}")
        made = [w.description_id for w in writes if w.kind in ("add", "correct")]
        if sorted(made) != sorted(descs):
            out.append(f"{name}: {len(made)} writes made descriptions, but {len(descs)} are stored")
        for w in writes:
            if w.kind not in ("add", "correct", "undo"):
                out.append(f"{name}: write {w.version} has the unknown kind {w.kind!r}")
            elif w.kind != "undo" and w.description_id in descs and descs[w.description_id].version != w.version:
                out.append(f"{name}: description {w.description_id} says version "
                           f"{descs[w.description_id].version}, its write {w.version}")
        undone = sorted(w.description_id for w in writes if w.kind == "undo")
        if undone != sorted(d.id for d in descs.values() if d.status == "undone"):
            out.append(f"{name}: {len(undone)} undo writes, but "
                       f"{sum(d.status == 'undone' for d in descs.values())} descriptions are undone")
        exp_ids = sorted(s.scalars(select(ExperienceRow.id).where(ExperienceRow.learner_id == row.id)))
        if exp_ids != list(range(1, len(exp_ids) + 1)):
            out.append(f"{name}: experience ids are not 1..{len(exp_ids)}")
        seen: dict[str, int] = {}
        for d in sorted(descs.values(), key=lambda d: d.id):
            if d.status not in STATUSES:
                out.append(f"{name}: description {d.id} has the unknown status {d.status!r}")
            if (d.status == "replaced") != (d.replaced_by is not None):
                out.append(f"{name}: description {d.id} is {d.status} with replaced_by={d.replaced_by}")
            if d.replaced_by is not None:
                new = descs.get(d.replaced_by)
                if new is None or new.id <= d.id or new.experience_id != d.experience_id:
                    out.append(f"{name}: description {d.id} is replaced by {d.replaced_by}, which is not a later "
                               "description of the same experience")
            if d.request_id is not None:
                if d.request_id in seen:
                    out.append(f"{name}: request id {d.request_id!r} stored twice "
                               f"(descriptions {seen[d.request_id]} and {d.id})")
                seen[d.request_id] = d.id
            if d.experience_id not in exp_ids:
                out.append(f"{name}: description {d.id} refers to the missing experience {d.experience_id}")
        media = {(m[0], m[1]) for m in s.execute(select(MediaRow.experience_id, MediaRow.kind)
                                                 .where(MediaRow.learner_id == row.id))}
        for e in s.scalars(select(ExperienceRow).where(ExperienceRow.learner_id == row.id)):
            want = {(e.id, f"still{i}") for i in range(e.n_stills)} | ({(e.id, "clip")} if e.has_clip else set())
            have = {m for m in media if m[0] == e.id}
            if want != have:
                out.append(f"{name}: experience {e.id} lists media {sorted(k for _, k in want)}, "
                           f"the database holds {sorted(k for _, k in have)}")
        newest = s.scalar(select(func.max(ModelRow.version)).where(ModelRow.learner_id == row.id))
        if newest is not None and newest > row.version:
            out.append(f"{name}: a model of version {newest}, newer than the learner (version {row.version})")
        return out


def _sqlite_setup(engine: Engine) -> None:
    """WAL journal, synchronous=FULL, foreign keys, a busy timeout; writes take the lock at BEGIN."""

    @event.listens_for(engine, "connect")
    def _connect(dbapi_conn: Any, _record: Any) -> None:
        dbapi_conn.isolation_level = None  # the store says BEGIN itself (below)
        cur = dbapi_conn.cursor()
        cur.execute(f"PRAGMA busy_timeout={_BUSY_MS}")
        cur.execute("PRAGMA journal_mode=WAL")
        cur.execute("PRAGMA synchronous=FULL")
        cur.execute("PRAGMA foreign_keys=ON")
        cur.close()

    @event.listens_for(engine, "begin")
    def _begin(conn: Any) -> None:
        write = conn.get_execution_options().get("langboot_write", False)
        conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")
