"""The FastAPI application: a JSON API over served models, and one page.

Short inference (typed instructions, rescoring, a word's prior) runs on the event
loop's thread: the limits bound each to a few milliseconds, less than a hand-off to a
thread would cost. Slow work runs in the thread pool (Graphviz drawings, scene pictures,
actions executed in the physics world, one at a time behind the world's lock) and
recognition in worker processes.

The app only converts requests, calls langboot and renders the answers:
instruction following (eq. 2, :func:`langboot.tasks.follow_instruction`), recognition
and N-best rescoring in context (eq. 3, :func:`langboot.tasks.rescore`), the learned
network (:mod:`langboot.report.figures`). Every request is checked against
:class:`~langboot.service.limits.ServiceLimits` before any of that work starts.
"""

from __future__ import annotations

import base64
import contextlib
import itertools
import json
import secrets
from collections.abc import AsyncIterator, Awaitable, Callable, Sequence
from importlib import resources
from typing import Annotated, Any

import numpy as np
import pydantic_core
from fastapi import Depends, FastAPI, File, Form, HTTPException, Path, Query, Request, UploadFile
from fastapi.exceptions import RequestValidationError
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

import langboot
from langboot.errors import ExternalToolError, UnknownValueError
from langboot.service import schemas as S
from langboot.service.limits import ServiceLimits
from langboot.service.physics import PHYSICS_INSTALL, PhysicsActor
from langboot.service.recognition import RecognitionPool, audio_info
from langboot.service.registry import ModelRegistry, ServedModel, UnknownModelError
from langboot.service.scene import SceneRenderer, SvgSceneRenderer
from langboot.tasks import TableObject, follow_instruction, rescore
from langboot.tasks.instruct import InstructionResult

STATIC = resources.files("langboot.service") / "static"
JSON_TYPES = ("application/json",)
UPLOAD_TYPES = ("multipart/form-data",)
ERRORS: dict[int | str, dict[str, Any]] = {
    400: {"model": S.ErrorResponse, "description": "Malformed request (e.g. JSON that does not parse)."},
    404: {"model": S.ErrorResponse, "description": "Unknown model or word."},
    413: {"model": S.ErrorResponse, "description": "Request body over the size limit."},
    415: {"model": S.ErrorResponse, "description": "Wrong content type."},
    422: {"model": S.ErrorResponse, "description": "Invalid field, unknown value, or over a limit."},
    503: {"model": S.ErrorResponse, "description": "Too many recordings waiting, or the recognizer is missing."},
}


class ApiError(Exception):
    """An error answered as ``{"error": {status, code, message, field}}``."""

    def __init__(self, status: int, code: str, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.status, self.code, self.message, self.field = status, code, message, field

    def response(self) -> JSONResponse:
        """The error as a JSON response (``{"error": {...}}``; 503 adds ``Retry-After``)."""
        body = {"error": {"status": self.status, "code": self.code, "message": self.message, "field": self.field}}
        headers = {"Retry-After": "5"} if self.status == 503 else None
        return JSONResponse(body, status_code=self.status, headers=headers)


class BodyLimitMiddleware:
    """Refuse bodies over the limit (413) before they are read.

    From ``Content-Length`` when the client sends one; otherwise while the body streams
    in, as soon as it passes the limit. Uploads (multipart) may be up to
    ``max_body_bytes``, everything else up to ``max_json_bytes``.
    """

    def __init__(self, app: ASGIApp, limits: ServiceLimits) -> None:
        self.app = app
        self.limits = limits

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope["headers"])
        ctype = headers.get(b"content-type", b"").decode("latin-1").lower()
        limit = self.limits.max_body_bytes if ctype.startswith(UPLOAD_TYPES) else self.limits.max_json_bytes
        declared = headers.get(b"content-length")
        if declared is not None:
            try:
                size = int(declared)
            except ValueError:
                await ApiError(400, "bad_content_length", "the Content-Length header is not a number")\
                    .response()(scope, receive, send)
                return
            if size > limit:
                await _too_large(size, limit).response()(scope, receive, send)
                return
        received = 0

        async def limited() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    # An HTTPException passes through FastAPI's body parsing unchanged.
                    raise HTTPException(413, _too_large(received, limit).message)
            return message

        await self.app(scope, limited, send)


def _too_large(size: int, limit: int) -> ApiError:
    return ApiError(413, "request_too_large", f"the request body is {size} bytes; the limit is {limit} bytes")


def _content_type(allowed: tuple[str, ...]) -> Callable[[Request], Awaitable[None]]:
    # async: FastAPI runs a plain-def dependency in its thread pool, a hand-off per
    # request (and a GIL contest with the loop) for a header check of microseconds.
    async def check(request: Request) -> None:
        got = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if got not in allowed:
            raise ApiError(415, "unsupported_media_type",
                           f"this endpoint takes {' or '.join(allowed)}; got {got or 'no content type'!r}")
    return check


ModelName = Annotated[str, Path(description="A served model's name (GET /api/models).", max_length=40)]
json_body = Depends(_content_type(JSON_TYPES))
upload_body = Depends(_content_type(UPLOAD_TYPES))


def _validation_error(exc: RequestValidationError) -> ApiError:
    errors = exc.errors()
    first = errors[0] if errors else {}
    loc = [str(x) for x in first.get("loc", ()) if x != "body"]
    if first.get("type") == "json_invalid":
        return ApiError(400, "malformed_json", f"the request body is not valid JSON: {first.get('msg', '')}")
    msg = first.get("msg", "invalid request")
    return ApiError(422, "invalid_field", f"{'.'.join(loc) or 'body'}: {msg}", ".".join(loc) or None)


def _object_name(o: TableObject) -> S.TableObjectOut:
    return S.TableObjectOut(name=str(o), features=dict(o.features))


#: Object names parsed per model, kept for the next request (a table is typed again and
#: again); emptied when it reaches this size.
_MAX_PARSED_OBJECTS = 4096


class Service:
    """What the route functions share: models, limits, the recognizer pool, the scene renderer."""

    def __init__(self, registry: ModelRegistry, limits: ServiceLimits, recognition: RecognitionPool | None,
                 renderer: SceneRenderer) -> None:
        self.registry = registry
        self.limits = limits
        self.recognition = recognition
        self.renderer = renderer
        self.pending_audio = 0
        self.pending_act = 0
        self._parsed: dict[tuple[str, str], TableObject] = {}

    def model(self, name: str) -> ServedModel:
        """The served model ``name``.

        Raises
        ------
        ApiError
            404 for an unknown model.
        """
        try:
            return self.registry[name]
        except UnknownModelError as exc:
            raise ApiError(404, "unknown_model", str(exc), "model") from None

    def objects(self, served: ServedModel, objects: Sequence[S.ObjectIn], field: str = "objects") -> list[TableObject]:
        """Parse the objects of a request against the model's values.

        Raises
        ------
        ApiError
            422 when there are none, too many, or an unknown value.
        """
        if len(objects) > self.limits.max_objects:
            raise ApiError(422, "too_many_objects",
                           f"{field}: {len(objects)} objects; at most {self.limits.max_objects} fit on the table",
                           field)
        if not objects:
            raise ApiError(422, "no_objects", f"{field}: the table is empty; give at least one object", field)
        schema = served.model.schema_
        out = []
        for i, o in enumerate(objects):
            try:
                if isinstance(o, str):
                    if len(o) > 200:
                        raise ValueError(f"object names are at most 200 characters; got {len(o)}")
                    out.append(self._parse(served, o))
                else:
                    nodes = tuple(served.feature_values)
                    unknown = sorted(set(o) - set(nodes))
                    if unknown:
                        raise UnknownValueError("object feature", unknown[0], nodes)
                    missing = [n for n in nodes if n not in o]
                    if missing:
                        raise ValueError(f"the object does not say its {', '.join(missing)}")
                    for n in nodes:
                        schema[n].encode(o[n])
                    out.append(TableObject.from_mapping(o, nodes))
            except UnknownValueError as exc:
                raise ApiError(422, "unknown_value", f"{field}[{i}]: {exc}", f"{field}[{i}]") from None
            except ValueError as exc:
                raise ApiError(422, "invalid_object", f"{field}[{i}]: {exc}", f"{field}[{i}]") from None
        return out

    def _parse(self, served: ServedModel, text: str) -> TableObject:
        """``TableObject.parse`` of a name, remembered per model (only names that parse)."""
        key = (served.name, text)
        obj = self._parsed.get(key)
        if obj is None:
            obj = TableObject.parse(text, served.model.schema_)
            if len(self._parsed) >= _MAX_PARSED_OBJECTS:
                self._parsed.clear()
            self._parsed[key] = obj
        return obj

    def instruction(self, text: str) -> str:
        """Check an instruction's text (non-empty, within the length limit).

        Raises
        ------
        ApiError
            422 otherwise.
        """
        if len(text) > self.limits.max_instruction:
            raise ApiError(422, "instruction_too_long",
                           f"instruction: {len(text)} characters; the limit is {self.limits.max_instruction}",
                           "instruction")
        if not text.strip():
            raise ApiError(422, "empty_instruction", "instruction: the instruction is empty; say what to do, "
                           "e.g. 'grasp the ball'", "instruction")
        return text

    def follow(self, served: ServedModel, objects: list[TableObject], text: str) -> dict[str, Any]:
        """Follow ``text`` with ``objects`` on the table (eq. 2): the response as JSON values.

        The fields of :class:`~langboot.service.schemas.InstructResponse` (the tests check
        every answer against it); plain values, not pydantic models, because building
        and validating some 40 models per answer cost as much as the inference.

        Raises
        ------
        ApiError
            422 for an invalid instruction.
        """
        try:
            result = follow_instruction(served.model, objects, text)
        except ValueError as exc:
            raise ApiError(422, "invalid_instruction", f"instruction: {exc}", "instruction") from None
        return _instruct_response(served.name, text, objects, result)


def _reason(result: InstructionResult) -> str | None:
    if not result.impossible:
        return None
    if result.refusal is not None:
        return result.refusal
    if result.inconsistent:
        return "the words contradict each other under the model (their probability is 0)"
    return "impossible in this context: no action on any object on the table fits the words"


def _instruct_response(model: str, text: str, objects: list[TableObject],
                       result: InstructionResult) -> dict[str, Any]:
    names = [str(o) for o in objects]
    choices = [
        {"rank": k + 1, "action": c.action, "object": names[c.object_index], "object_index": c.object_index,
         "p": c.probability}
        for k, c in enumerate(result.choices)
    ]
    return {
        "model": model, "instruction": text, "words": list(result.words),
        "out_of_vocabulary": list(result.out_of_vocabulary), "mapped": {k: list(v) for k, v in result.mapped.items()},
        "ignored": list(result.ignored), "suggestions": {k: list(v) for k, v in result.suggestions.items()},
        "refusal": result.refusal, "impossible": result.impossible,
        "reason": _reason(result), "evidence_probability": result.evidence_probability,
        "objects": [{"name": n, "features": dict(o.features)} for n, o in zip(names, objects, strict=True)],
        "choices": choices, "best": None if result.impossible else choices[0],
    }


def _summary(served: ServedModel) -> dict[str, Any]:
    m = served.model
    return {"name": served.name, "description": served.description, "with_affordances": m.with_affordances,
            "n_examples": m.n_examples_, "n_words": len(m.vocabulary), "n_arcs": len(m.structure_.arcs)}


def _network_svg(served: ServedModel) -> bytes:
    from langboot.report.figures import GraphvizRenderer, network_graph

    graph = network_graph(served.model, title=f"{served.name}: the learned network")
    return GraphvizRenderer().render(graph.source, "svg")


def _word_info(served: ServedModel, word: str) -> S.WordInfo:
    model = served.model
    schema = model.schema_
    if word not in schema or schema[word].kind != "word":
        known = model.vocabulary
        raise ApiError(404, "unknown_word", str(UnknownValueError("word", word, known, context="of the model")),
                       "word")
    parents = list(model.structure_.parents_of(word))
    cpt = model.network_.cpt(word)  # shape (card(p1), ..., card(pk), 2)
    present = np.where(cpt.sum(axis=-1) > 0, cpt[..., 1], np.nan)
    values = {p: list(schema[p].values) for p in parents}
    if not parents:
        rows, cols, mat = ["(no parents)"], [word], present.reshape(1, 1)
    else:
        cols = values[parents[-1]]
        head = parents[:-1]
        # Row-major over the head parents, as the CPT's axes are laid out.
        rows = [", ".join(f"{p}={v}" for p, v in zip(head, combo, strict=True))
                for combo in itertools.product(*(values[p] for p in head))] if head else \
            [f"p({word} | {parents[-1]})"]
        mat = present.reshape(-1, len(cols))
    usage = float(model.engine.query((), {word: 1}).evidence_probability[0])
    return S.WordInfo(
        model=served.name, word=word, parents=parents, parent_values=values, rows=rows, columns=cols,
        matrix=[[None if np.isnan(v) else float(v) for v in row] for row in mat], usage=usage,
    )


def create_app(
    registry: ModelRegistry,
    *,
    limits: ServiceLimits | None = None,
    recognition: RecognitionPool | None = None,
    renderer: SceneRenderer | None = None,
    actor: PhysicsActor | None = None,
    warm_recognizer: bool = False,
) -> FastAPI:
    """The web application serving ``registry``'s models.

    Parameters
    ----------
    registry : ModelRegistry
        The named models (loaded once, read-only).
    limits : ServiceLimits, optional
    recognition : RecognitionPool, optional
        Recognizer workers; by default one pocketsphinx worker process.
    renderer : SceneRenderer, optional
        Draws the table (default: :class:`SvgSceneRenderer`; ``langboot serve`` uses
        the physics world's camera when it is installed).
    actor : PhysicsActor, optional
        Executes instructions in the physics world (``POST .../act``); without it that
        endpoint answers 503.
    warm_recognizer : bool
        Start the recognizer workers at start-up instead of on the first recording.
    """
    limits = limits or ServiceLimits()
    recognition = recognition or RecognitionPool()
    service = Service(registry, limits, recognition, renderer or SvgSceneRenderer())

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        if warm_recognizer:
            import anyio.to_thread

            await anyio.to_thread.run_sync(recognition.warm, sorted({m.model.vocabulary for m in registry.values()}))
        yield
        recognition.close()
        for part in (service.renderer, actor):
            close = getattr(part, "close", None)
            if close is not None:
                close()

    app = FastAPI(
        title="langboot",
        version=langboot.__version__,
        description="A robot that learned what words mean follows typed and spoken instructions on a table of "
                    "objects (Salvi et al., IEEE TSMC-B 2012). Limits: see `GET /api/limits`.",
        docs_url=None, redoc_url=None, lifespan=lifespan,
    )
    app.state.service = service
    try:
        RecognitionPool.check_available()
        speech_available = True
    except ExternalToolError:
        speech_available = False
    app.add_middleware(BodyLimitMiddleware, limits=limits)

    @app.exception_handler(ApiError)
    async def _api_error(request: Request, exc: ApiError) -> JSONResponse:
        return exc.response()

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        return _validation_error(exc).response()

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        codes = {404: "not_found", 405: "method_not_allowed", 413: "request_too_large"}
        return ApiError(exc.status_code, codes.get(exc.status_code, "http_error"), str(exc.detail)).response()

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        return ApiError(500, "internal_error", f"the service failed: {type(exc).__name__}: {exc}").response()

    @app.exception_handler(ExternalToolError)
    async def _tool(request: Request, exc: ExternalToolError) -> JSONResponse:
        return ApiError(503, "tool_unavailable", str(exc)).response()

    # -- pages ------------------------------------------------------------------------
    app.mount("/static", StaticFiles(directory=str(STATIC)), name="static")

    @app.get("/", include_in_schema=False)
    def index() -> FileResponse:
        return FileResponse(str(STATIC / "index.html"), media_type="text/html")

    docs_assets = _swagger_assets()
    if docs_assets is not None:
        app.mount("/docs-assets", StaticFiles(directory=docs_assets), name="docs-assets")

    @app.get("/docs", include_in_schema=False)
    def docs() -> HTMLResponse:
        if docs_assets is None:  # without the bundle, the docs would load Swagger UI from the internet
            return HTMLResponse("<p>Interactive docs need swagger-ui-bundle; the schema is at "
                                "<a href='/openapi.json'>/openapi.json</a>.</p>")
        return get_swagger_ui_html(openapi_url="/openapi.json", title="langboot API",
                                   swagger_js_url="/docs-assets/swagger-ui-bundle.js",
                                   swagger_css_url="/docs-assets/swagger-ui.css",
                                   swagger_favicon_url="/static/favicon.svg")

    # -- service ----------------------------------------------------------------------
    @app.get("/api/health", response_model=S.Health, tags=["service"])
    async def health() -> S.Health:
        return S.Health(status="ok", models=list(registry), speech=speech_available, physics=actor is not None,
                        renderer=service.renderer.name)

    @app.get("/api/limits", tags=["service"])
    def get_limits() -> dict:
        """The limits every request is checked against before work starts."""
        return limits.to_dict()

    @app.get("/api/models", response_model=list[S.ModelSummary], tags=["models"])
    def list_models() -> list[dict]:
        """The served models, the default first."""
        return [_summary(m) for m in registry.values()]

    @app.get("/api/models/{model}", response_model=S.ModelInfo, responses=ERRORS, tags=["models"])
    def model_info(model: ModelName) -> dict:
        served = service.model(model)
        return {**_summary(served), "features": {k: list(v) for k, v in served.feature_values.items()},
                "actions": list(served.actions), "vocabulary": list(served.model.vocabulary),
                "renderer": service.renderer.name}

    # -- the table --------------------------------------------------------------------
    @app.get("/api/models/{model}/random-scene", response_model=S.RandomScene, responses=ERRORS, tags=["table"])
    def random_scene(
        model: ModelName,
        n: Annotated[int, Query(ge=1, description="Number of objects.")] = 5,
        seed: Annotated[int | None, Query(ge=0, lt=2**63, description="Seed; drawn and returned if absent.")] = None,
    ) -> S.RandomScene:
        """Distinct objects drawn uniformly from the model's feature combinations (seeded)."""
        if n > limits.max_random_objects:
            raise ApiError(422, "too_many_objects",
                           f"n: {n} objects; a random scene has at most {limits.max_random_objects}", "n")
        served = service.model(model)
        seed = secrets.randbits(63) if seed is None else seed
        rng = np.random.default_rng(seed)
        values = served.feature_values
        kinds = list(itertools.product(*values.values()))
        picked = rng.choice(len(kinds), size=min(n, len(kinds)), replace=False)
        objs = [TableObject(tuple(zip(values, kinds[int(k)], strict=True))) for k in picked]
        return S.RandomScene(seed=seed, objects=[_object_name(o) for o in objs])

    @app.post("/api/models/{model}/scene", response_model=S.SceneResponse, responses=ERRORS, tags=["table"],
              dependencies=[json_body])
    def scene(model: ModelName, body: S.SceneRequest) -> S.SceneResponse:
        """A picture of the table, the chosen object marked."""
        served = service.model(model)
        objects = service.objects(served, body.objects)
        if body.highlight is not None and not 0 <= body.highlight < len(objects):
            raise ApiError(422, "invalid_field", f"highlight: {body.highlight} is not the index of an object on "
                           f"the table (0..{len(objects) - 1})", "highlight")
        if body.action is not None and body.action not in served.actions:
            raise ApiError(422, "unknown_value", f"action: {UnknownValueError('action', body.action, served.actions)}",
                           "action")
        img = service.renderer.render(objects, served.feature_values, highlight=body.highlight, action=body.action)
        return S.SceneResponse(renderer=service.renderer.name, media_type=img.media_type, image=img.data_url(),
                               alt=img.alt)

    # -- instructions -----------------------------------------------------------------
    @app.post("/api/models/{model}/instruct", response_model=S.InstructResponse, responses=ERRORS,
              tags=["instructions"], dependencies=[json_body])
    async def instruct(model: ModelName, body: S.InstructRequest) -> Response:
        """Rank every (action, object) pair on the table for a typed instruction (eq. 2)."""
        # Run on the event loop, not in a thread: the limits bound this work to a few
        # milliseconds, and a thread hand-off would cost about as much as the work itself.
        served = service.model(model)
        text = service.instruction(body.instruction)
        objects = service.objects(served, body.objects)
        # Plain JSON values serialized once (pydantic's serializer), no model built.
        return Response(pydantic_core.to_json(service.follow(served, objects, text)), media_type="application/json")

    @app.post("/api/models/{model}/speech", response_model=S.SpeechResponse, responses=ERRORS,
              tags=["instructions"], dependencies=[upload_body])
    async def speech(
        model: ModelName,
        audio: Annotated[UploadFile, File(description="A WAV or FLAC recording (any rate, any channels).")],
        objects: Annotated[str, Form(description='The objects on the table, as a JSON list, e.g. '
                                                 '["yellow small circle", "green2 small box"].')],
    ) -> S.SpeechResponse:
        """Recognize a spoken instruction, rescore the N-best list with the table (eq. 3), follow the winner."""
        served = service.model(model)
        try:
            listed = json.loads(objects)
        except json.JSONDecodeError as exc:
            raise ApiError(400, "malformed_json", f"objects: not valid JSON ({exc})", "objects") from None
        if not isinstance(listed, list) or not all(isinstance(o, str | dict) for o in listed):
            raise ApiError(422, "invalid_field", "objects: must be a JSON list of object names or mappings",
                           "objects")
        table = service.objects(served, listed)
        data = await audio.read()
        from langboot.speech.audio import AudioError

        try:
            duration, _ = audio_info(data)
        except AudioError as exc:
            raise ApiError(422, "bad_audio", f"audio: {exc}", "audio") from None
        if duration > limits.max_audio_seconds:
            raise ApiError(422, "audio_too_long",
                           f"audio: {duration:.1f} s of audio; the limit is {limits.max_audio_seconds:g} s", "audio")
        if service.pending_audio >= limits.max_pending_audio:
            raise ApiError(503, "busy", f"{service.pending_audio} recordings are waiting for the recognizer (the "
                           f"limit is {limits.max_pending_audio}); try again in a few seconds")
        service.pending_audio += 1  # one event loop: no lock needed
        try:
            rec = await recognition.recognize(data, served.model.vocabulary)
        except AudioError as exc:
            raise ApiError(422, "bad_audio", f"audio: {exc}", "audio") from None
        finally:
            service.pending_audio -= 1
        # Rescoring is bounded by the limits (N-best x objects) like a typed instruction: on the loop too.
        return _speech_response(service, served, table, rec)

    @app.post("/api/models/{model}/act", response_model=S.ActResponse, responses=ERRORS, tags=["instructions"],
              dependencies=[json_body])
    async def execute(model: ModelName, body: S.ActRequest) -> S.ActResponse:
        """Follow a typed instruction in the physics world: choose, execute, check the requested effect."""
        served = service.model(model)
        text = service.instruction(body.instruction)
        objects = service.objects(served, body.objects)
        if actor is None:
            raise ApiError(503, "physics_unavailable", f"this service has no physics world; install it with "
                           f"{PHYSICS_INSTALL} and start langboot serve with --scene physics (or auto)")
        from langboot.service.physics import physical_table

        try:
            physical_table(objects)
        except ValueError as exc:
            raise ApiError(422, "invalid_table", f"objects: {exc}", "objects") from None
        if service.pending_act >= limits.max_pending_act:
            raise ApiError(503, "busy", f"{service.pending_act} actions are waiting for the physics world (the "
                           f"limit is {limits.max_pending_act}); try again in a few seconds")
        import anyio.to_thread

        service.pending_act += 1
        try:
            done = await anyio.to_thread.run_sync(lambda: actor.act(served.model, objects, text, seed=body.seed))
        finally:
            service.pending_act -= 1
        r = done.result
        index = None if r.object is None else r.table.index(r.object)
        return S.ActResponse(
            model=served.name, instruction=text, refused=r.refused, action=r.action,
            object=None if index is None else str(objects[index]), object_index=index, p=r.probability,
            requested=sorted(r.requested), true_effect=r.true_effect, event=r.event, achieved=r.achieved,
            animation=None if done.animation is None else
            f"data:image/gif;base64,{base64.b64encode(done.animation).decode('ascii')}",
            frames=done.frames, mapped={k: list(v) for k, v in r.mapped.items()}, ignored=list(r.ignored),
            suggestions={k: list(v) for k, v in r.suggestions.items()}, refusal=r.refusal,
        )

    # -- what words mean --------------------------------------------------------------
    @app.get("/api/models/{model}/words", response_model=list[S.WordSummary], responses=ERRORS, tags=["words"])
    def words(model: ModelName) -> list[S.WordSummary]:
        """Every word of the vocabulary with its parents in the learned network."""
        served = service.model(model)
        st = served.model.structure_
        return [S.WordSummary(word=w, parents=list(st.parents_of(w))) for w in served.model.vocabulary]

    @app.get("/api/models/{model}/words/{word}", response_model=S.WordInfo, responses=ERRORS, tags=["words"])
    async def word(model: ModelName, word: Annotated[str, Path(max_length=64)]) -> S.WordInfo:
        """A word's parents and its CPT p(word said | parents), laid out as a heatmap."""
        return _word_info(service.model(model), word)

    @app.get("/api/models/{model}/network.svg", responses={**ERRORS, 200: {"content": {"image/svg+xml": {}}}},
             response_class=Response, tags=["words"])
    def network(model: ModelName) -> Response:
        """The learned network drawn by Graphviz (affordance nodes filled, words white)."""
        served = service.model(model)
        svg = served.cached("network.svg", lambda: _network_svg(served))
        return Response(svg, media_type="image/svg+xml")

    @app.get("/api/compare", response_model=S.CompareResponse, responses=ERRORS, tags=["words"])
    def compare(first: Annotated[str, Query(max_length=40)], second: Annotated[str, Query(max_length=40)]) -> dict:
        """Two models side by side: their arcs and every word's parents."""
        a, b = _comparable(service, first, second)
        from langboot.report.figures import arc_differences

        diff = arc_differences(a.model, b.model)
        sa, sb = a.model.structure_, b.model.structure_
        return {
            "first": a.name, "second": b.name, "arcs_both": diff["both"], "arcs_only_first": diff["first"],
            "arcs_only_second": diff["second"],
            "words": [{"word": w, "first": list(sa.parents_of(w)), "second": list(sb.parents_of(w)),
                       "same": sa.parents_of(w) == sb.parents_of(w)} for w in a.model.vocabulary],
        }

    @app.get("/api/compare.svg", responses={**ERRORS, 200: {"content": {"image/svg+xml": {}}}},
             response_class=Response, tags=["words"])
    def compare_svg(first: Annotated[str, Query(max_length=40)], second: Annotated[str, Query(max_length=40)]
                    ) -> Response:
        """The arcs of two models in one drawing: in both, only in the first, only in the second."""
        a, b = _comparable(service, first, second)
        from langboot.report.figures import GraphvizRenderer, comparison_graph

        def draw() -> bytes:
            g = comparison_graph(a.model, b.model, a.model.schema_, (a.name, b.name))
            return GraphvizRenderer().render(g.source, "svg")

        return Response(a.cached(f"compare:{b.name}", draw), media_type="image/svg+xml")

    return app


def _comparable(service: Service, first: str, second: str) -> tuple[ServedModel, ServedModel]:
    a, b = service.model(first), service.model(second)
    if a.model.schema_.names != b.model.schema_.names:
        raise ApiError(422, "incomparable_models", f"models {a.name!r} and {b.name!r} have different nodes; only "
                       "models over the same schema can be compared", "second")
    return a, b


def _speech_response(service: Service, served: ServedModel, table: list[TableObject], rec: dict) -> S.SpeechResponse:
    nbest = [(" ".join(h["words"]), float(h["prob"])) for h in rec["nbest"] if h["words"]]
    recognition = S.RecognitionOut(words=rec["words"], duration=rec["duration"],
                                   nbest=[{"words": w, "p": p} for w, p in nbest])
    if not nbest:
        return S.SpeechResponse(model=served.name, recognition=recognition, rescored=[], winner=None,
                                changed_by_context=False, instruction=None)
    result = rescore(served.model, table, nbest)
    total = sum(h.score for h in result.hypotheses)
    rescored = [
        S.HypothesisOut(rank=k + 1, words=h.hypothesis.text, asr_p=h.hypothesis.probability,
                        out_of_vocabulary=list(h.out_of_vocabulary), per_object=list(h.per_object), score=h.score,
                        p_context=h.score / total if total > 0 else 0.0)
        for k, h in enumerate(result.hypotheses)
    ]
    best = result.best
    winner = best.hypothesis.text if best is not None else None
    instruction = None
    if winner is not None:
        instruction = S.InstructResponse.model_validate(service.follow(served, table, winner))
    return S.SpeechResponse(model=served.name, recognition=recognition, rescored=rescored, winner=winner,
                            changed_by_context=winner is not None and winner != nbest[0][0], instruction=instruction)


def _swagger_assets() -> str | None:
    """The folder of Swagger UI's files from the swagger-ui-bundle package, if installed."""
    try:
        from swagger_ui_bundle import swagger_ui_path
    except ImportError:
        return None
    return str(swagger_ui_path)


__all__ = ["ApiError", "BodyLimitMiddleware", "create_app"]
