"""Teach mode (tag ``teach``): ``/teach`` (the page) and the JSON API under ``/api/teach``.

A learner is taught by acting (``POST .../act``), then describing what happened, typed
(``POST .../experiences/{id}/describe``) or spoken (``POST .../experiences/{id}/speech``);
each description relearns the model and says what changed. ``POST .../undo`` and
``POST .../descriptions/{id}/correct`` change what was said.

Writes are versioned: the client sends ``version``, the learner version it saw; another
client's write in between answers 409 with the ``current`` version. A ``request_id``
makes a retried write idempotent (the stored description comes back, nothing is added).
Who may write: :mod:`langboot.service.teach`. The experiences' media (the clip of the
action, the camera's still) are at ``GET .../experiences/{id}/media/{kind}``.
"""

from __future__ import annotations

import re
from dataclasses import asdict
from importlib import resources
from typing import Annotated, Any

from fastapi import APIRouter, File, Form, Path, Request, UploadFile
from fastapi.responses import FileResponse, JSONResponse, Response
from pydantic import BaseModel, ConfigDict, Field

from langboot._json import to_jsonable
from langboot.service.deps import LimitsDep, RecognitionDep, ServiceDep, json_body, read_recording, upload_body
from langboot.service.errors import ERRORS, ApiError
from langboot.service.teach import TeachDep, TeachService, TeachWriterDep, model_name

STATIC = resources.files("langboot.service") / "static"
router = APIRouter(tags=["teach"], responses=ERRORS)

Learner = Annotated[str, Path(description="A learner's name (GET /api/teach).", max_length=64,
                              pattern=r"^[A-Za-z0-9_.-]{1,64}$")]
ExperienceId = Annotated[int, Path(ge=1, le=10**9)]
MEDIA_KIND = re.compile(r"^(clip|still[0-9])$")


class LearnerIn(BaseModel):
    """A new learner."""

    model_config = ConfigDict(extra="forbid")
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]{1,64}$", description="1-64 letters, digits, '.', '_' or '-'.")
    origin: str = Field("empty", pattern="^(empty|model|authors)$",
                        description="empty; model (a served model's network: see `model`); authors (the "
                                    "authors' data the server was started with, --data).")
    model: str | None = Field(None, max_length=70, description="With origin 'model': a served model's name.")


class ActIn(BaseModel):
    """What the robot does: ``action`` on ``objects[object]``, or (both omitted) its own choice."""

    model_config = ConfigDict(extra="forbid")
    objects: list[str] = Field(min_length=1, max_length=7, description="The table, e.g. ['small yellow ball'].")
    action: str | None = Field(None, pattern="^(grasp|tap|touch)$")
    object: int | None = Field(None, ge=0, le=6, description="Index into objects of the object acted on.")
    seed: int = Field(0, ge=0, le=2**31)


class DescribeIn(BaseModel):
    """A typed description of an experience."""

    model_config = ConfigDict(extra="forbid")
    text: str = Field(min_length=1, max_length=500)
    version: int = Field(ge=0, description="The learner version the client saw (409 when it is not current).")
    request_id: str | None = Field(None, min_length=1, max_length=100,
                                   description="A retry with the same id returns the stored description.")
    word: str | None = Field(None, max_length=40, description="The word whose table to show before and after.")


class VersionIn(BaseModel):
    """A write that needs only the learner version the client saw."""

    model_config = ConfigDict(extra="forbid")
    version: int = Field(ge=0)


class CorrectIn(BaseModel):
    """The corrected text of a (misheard) description."""

    model_config = ConfigDict(extra="forbid")
    text: str = Field(min_length=1, max_length=500)
    version: int = Field(ge=0)
    word: str | None = Field(None, max_length=40)


def _store_errors(exc: Exception) -> ApiError:
    """The HTTP answer to an error of the teaching store or the session."""
    from langboot import store

    if isinstance(exc, store.StaleVersionError):
        return _Stale(exc.current, str(exc))
    if isinstance(exc, store.UnknownLearnerError | store.UnknownExperienceError):
        return ApiError(404, "not_found", str(exc))
    if isinstance(exc, store.DuplicateLearnerError):
        return ApiError(409, "duplicate_learner", str(exc), "name")
    if isinstance(exc, store.StoreSizeError):
        return ApiError(413, "too_large", str(exc), exc.field)
    if isinstance(exc, store.NothingToUndoError):
        return ApiError(409, "nothing_to_undo", str(exc))
    return ApiError(422, "invalid_request", str(exc)[:500])


class _Stale(ApiError):
    """409 with the learner's current version."""

    def __init__(self, current: int, message: str) -> None:
        super().__init__(409, "stale_version", message, "version")
        self.current = current

    def response(self) -> JSONResponse:
        """The error, with ``error.current``: the learner's version now."""
        body = {"error": {"status": self.status, "code": self.code, "message": self.message, "field": self.field,
                          "current": self.current}}
        return JSONResponse(body, status_code=409)


def _call(fn, *args, **kwargs):
    """``fn(...)`` with the store's and the session's errors as HTTP errors."""
    from langboot.errors import LangbootError

    try:
        return fn(*args, **kwargs)
    except (LangbootError, ValueError, KeyError) as exc:
        raise _store_errors(exc) from None


def _learner_json(teach: TeachService, name: str) -> dict:
    learner = teach.teacher.store.learner(name)
    model = teach.teacher.model(name)
    from langboot.experiments.teach import linked_words

    return {**asdict(learner), "model": model_name(name) if model is not None else None,
            "links": {w: list(p) for w, p in linked_words(model).items()},
            "words": [] if model is None else list(model.schema_.word_names)}


def _experience_json(e) -> dict:
    out = asdict(e)
    out.pop("descriptors", None)
    out["media"] = ([f"experiences/{e.id}/media/clip"] if e.has_clip else []) + \
        [f"experiences/{e.id}/media/still{k}" for k in range(e.n_stills)]
    return out


async def _thread(fn, *args, **kwargs):
    import anyio.to_thread

    return await anyio.to_thread.run_sync(lambda: _call(fn, *args, **kwargs))


@router.get("/teach", include_in_schema=False)
def teach_page() -> FileResponse:
    """The teach page."""
    return FileResponse(str(STATIC / "teach.html"), media_type="text/html")


@router.get("/api/teach")
async def overview(request: Request, teach: TeachDep, service: ServiceDep) -> dict:
    """The learners, who may teach here (``writable``: this request could), and what this server can do."""
    learners = await _thread(teach.teacher.store.learners)
    return {"learners": [asdict(x) for x in learners], "policy": teach.policy,
            "writable": teach.may_write(request.headers.get("authorization")),
            "physics": teach.teacher.run_in_world is not None, "speech": service.speech,
            "authors": teach.authors_root is not None,
            "models": [n for n in service.registry if not n.startswith("teach:")]}


@router.post("/api/teach/learners", status_code=201, dependencies=[json_body])
async def create_learner(body: LearnerIn, teach: TeachWriterDep, service: ServiceDep) -> dict:
    """Create a learner: empty, from a served model, or from the authors' data (``--data``)."""
    if body.origin == "model":
        if not body.model:
            raise ApiError(422, "missing_model", "model: origin 'model' needs a served model's name", "model")
        served = service.model(body.model)
        await _thread(teach.teacher.create, body.name, origin="model", model=served.model, note=served.name)
    elif body.origin == "authors":
        if teach.authors_root is None:
            raise ApiError(422, "no_authors_data", "origin: this server was started without the authors' data "
                           "(langboot serve --data DIR)", "origin")
        await _thread(teach.teacher.create, body.name, origin="authors", authors_root=teach.authors_root)
    else:
        await _thread(teach.teacher.create, body.name)
    return await _thread(_learner_json, teach, body.name)


@router.get("/api/teach/learners/{learner}")
async def learner(learner: Learner, teach: TeachDep) -> dict:
    """A learner: its version, experiences, active descriptions and what its words are linked to."""
    def read() -> dict:
        store = teach.teacher.store
        return {**_learner_json(teach, learner),
                "experiences": [_experience_json(e) for e in store.experiences(learner)],
                "descriptions": [asdict(d) for d in store.descriptions(learner)]}
    return await _thread(read)


@router.post("/api/teach/learners/{learner}/act", status_code=201, dependencies=[json_body])
async def act(learner: Learner, body: ActIn, teach: TeachWriterDep, service: ServiceDep,
              limits: LimitsDep) -> dict:
    """Act in the physics world on the objects (the robot chooses without action and object)."""
    if teach.teacher.run_in_world is None:
        raise ApiError(503, "physics_unavailable", "this service has no physics world to act in (langboot serve "
                       "--scene physics; pip install 'langboot[physics]')")
    if (body.action is None) != (body.object is None):
        raise ApiError(422, "incomplete_choice", "give both action and object, or neither (the robot chooses)",
                       "action")
    if body.object is not None and body.object >= len(body.objects):
        raise ApiError(422, "invalid_object", f"object: {body.object} is not an index of objects "
                       f"(0-{len(body.objects) - 1})", "object")
    from langboot.world.physics.objects import PhysicalObject

    try:
        table = [PhysicalObject.parse(o) for o in body.objects]
    except ValueError as exc:
        raise ApiError(422, "invalid_object", f"objects: {exc}", "objects") from None
    if len(set(table)) != len(table):
        raise ApiError(422, "invalid_table", "objects: the physics world has one object of each kind", "objects")
    if service.pending_act >= limits.max_pending_act:
        raise ApiError(503, "busy", f"{service.pending_act} actions are waiting for the physics world; try again "
                       "in a few seconds")
    service.pending_act += 1
    try:
        e = await _thread(teach.teacher.act, learner, table, action=body.action, target=body.object,
                          seed=body.seed)
    finally:
        service.pending_act -= 1
    return {"experience": _experience_json(e), "chosen_by": "robot" if body.action is None else "person"}


@router.get("/api/teach/learners/{learner}/experiences/{experience}/media/{kind}")
async def media(learner: Learner, experience: ExperienceId, kind: str, teach: TeachDep) -> Response:
    """An experience's clip (``clip``) or camera still (``still0``)."""
    if not MEDIA_KIND.match(kind):
        raise ApiError(404, "not_found", f"media {kind!r}: it is 'clip' or 'still0'..'still9'")
    from langboot.store import InvalidFieldError

    def read() -> tuple[bytes, str]:
        try:
            return teach.teacher.store.media(learner, experience, kind)
        except InvalidFieldError as exc:  # an experience without that picture
            raise ApiError(404, "not_found", str(exc).partition(": ")[2] or str(exc)) from None
    data, mime = await _thread(read)
    return Response(data, media_type=mime, headers={"Cache-Control": "private, max-age=3600"})


@router.post("/api/teach/learners/{learner}/experiences/{experience}/describe", dependencies=[json_body])
async def describe(learner: Learner, experience: ExperienceId, body: DescribeIn, teach: TeachWriterDep) -> dict:
    """Say what happened (typed): stored, the model relearned, what changed returned."""
    r = await _thread(teach.teacher.describe, learner, experience, body.text, expected_version=body.version,
                      request_id=body.request_id, word=body.word)
    return to_jsonable(r)


@router.post("/api/teach/learners/{learner}/experiences/{experience}/speech", dependencies=[upload_body])
async def describe_spoken(
    learner: Learner,
    experience: ExperienceId,
    audio: Annotated[UploadFile, File(description="A WAV or FLAC recording of the description.")],
    version: Annotated[int, Form(ge=0)],
    teach: TeachWriterDep,
    service: ServiceDep,
    limits: LimitsDep,
    recognition: RecognitionDep,
    request_id: Annotated[str | None, Form(max_length=100)] = None,
) -> dict:
    """Say what happened (spoken): recognized, the hypothesis chosen in context, stored with audio and N-best."""
    from langboot.data.vocabulary import PAPER_VOCABULARY
    data, _ = await read_recording(audio, limits)
    from langboot.speech.audio import AudioError

    await _thread(teach.teacher.store.experience, learner, experience)  # 404 before recognizing
    if service.pending_audio >= limits.max_pending_audio:
        raise ApiError(503, "busy", f"{service.pending_audio} recordings are waiting for the recognizer; try "
                       "again in a few seconds")
    service.pending_audio += 1
    try:
        rec = await recognition.recognize(data, PAPER_VOCABULARY)
    except AudioError as exc:
        raise ApiError(422, "bad_audio", f"audio: {exc}", "audio") from None
    finally:
        service.pending_audio -= 1
    nbest = [(" ".join(h["words"]), float(h["prob"])) for h in rec["nbest"] if h["words"]]
    if not nbest:
        raise ApiError(422, "nothing_heard", "audio: the recognizer heard no words; speak closer to the "
                       "microphone, or type the description", "audio")
    r = await _thread(teach.teacher.describe_spoken, learner, experience, nbest, audio=data,
                      audio_type=(audio.content_type or "audio/wav")[:60], expected_version=version,
                      request_id=request_id)
    out: dict[str, Any] = to_jsonable(r)
    out["heard"] = " ".join(rec["words"])
    out["nbest"] = [{"text": t, "p": p} for t, p in nbest]
    return out


@router.post("/api/teach/learners/{learner}/undo", dependencies=[json_body])
async def undo(learner: Learner, body: VersionIn, teach: TeachWriterDep) -> dict:
    """Undo the newest description."""
    r = await _thread(teach.teacher.undo, learner, expected_version=body.version)
    return to_jsonable(r)


@router.post("/api/teach/learners/{learner}/descriptions/{description}/correct", dependencies=[json_body])
async def correct(learner: Learner, description: ExperienceId, body: CorrectIn, teach: TeachWriterDep) -> dict:
    """Replace a description's text (a misheard one); the old one is kept, marked replaced."""
    r = await _thread(teach.teacher.correct, learner, description, body.text, expected_version=body.version,
                      word=body.word)
    return to_jsonable(r)


@router.get("/api/teach/learners/{learner}/words/{word}")
async def word_diff(learner: Learner, word: Annotated[str, Path(max_length=40)], teach: TeachDep) -> dict:
    """A word's table now and before the learner's last change."""
    return await _thread(teach.teacher.diff, learner, word)


__all__ = ["router"]
