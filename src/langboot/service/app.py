"""The FastAPI application: a JSON API over served models, and one page.

Built as FastAPI's "bigger applications" are: one router per feature
(:mod:`langboot.service.routes`), the state they share in ``app.state.service``
(:mod:`langboot.service.state`) handed to them as dependencies
(:mod:`langboot.service.deps`), one JSON shape for every error
(:mod:`langboot.service.errors`), and the body-size limit as middleware
(:mod:`langboot.service.middleware`).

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

import contextlib
import functools
from collections.abc import AsyncIterator

from fastapi import FastAPI

import langboot
from langboot.service.errors import EXCEPTION_HANDLERS, ApiError
from langboot.service.headers import SecureApp
from langboot.service.limits import ServiceLimits
from langboot.service.middleware import BodyLimitMiddleware
from langboot.service.physics import PhysicsActor
from langboot.service.recognition import RecognitionPool
from langboot.service.registry import ModelRegistry
from langboot.service.routes import ROUTERS
from langboot.service.routes.pages import mount_static
from langboot.service.scene import SceneRenderer, SvgSceneRenderer
from langboot.service.state import Service, speech_available
from langboot.service.teach import TeachService

DESCRIPTION = ("A robot that learned what words mean follows typed and spoken instructions on a table of "
               "objects (Salvi et al., IEEE TSMC-B 2012). Limits: see `GET /api/limits`.")


@contextlib.asynccontextmanager
async def lifespan(app: FastAPI, *, warm_recognizer: bool = False) -> AsyncIterator[None]:
    """Start the recognizer workers (when ``warm_recognizer``); on the way out, stop them and close the scene."""
    service: Service = app.state.service
    teach = getattr(app.state, "teach", None)
    if teach is not None:  # the learners' models served from the start (instruct works before any teaching)
        import anyio.to_thread

        await anyio.to_thread.run_sync(teach.serve_all)
    if warm_recognizer and service.recognition is not None:
        import anyio.to_thread

        vocabularies = sorted({m.model.vocabulary for m in service.registry.values()})
        await anyio.to_thread.run_sync(service.recognition.warm, vocabularies)
    yield
    service.close()
    if teach is not None:
        teach.teacher.store.close()


def create_app(
    registry: ModelRegistry,
    *,
    limits: ServiceLimits | None = None,
    recognition: RecognitionPool | None = None,
    renderer: SceneRenderer | None = None,
    actor: PhysicsActor | None = None,
    warm_recognizer: bool = False,
    teach: TeachService | None = None,
    access_log: bool = False,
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
    teach : TeachService, optional
        Teach mode's sessions over a teaching store (``/teach``, ``/api/teach``); without
        it those routes answer 503. Its registry must be ``registry``.
    access_log : bool
        Log one line per request to the ``langboot.service.access`` logger (no bodies).

    Every response carries the security headers of :mod:`langboot.service.headers`
    (Content-Security-Policy, X-Content-Type-Options, Referrer-Policy, X-Frame-Options),
    errors and static files included.
    """
    limits = limits or ServiceLimits()
    service = Service(registry, limits, recognition or RecognitionPool(), renderer or SvgSceneRenderer(),
                      actor=actor, speech=speech_available())
    app = SecureApp(access_log=access_log, title="langboot", version=langboot.__version__, description=DESCRIPTION,
                    docs_url=None, redoc_url=None, exception_handlers=EXCEPTION_HANDLERS,
                    lifespan=functools.partial(lifespan, warm_recognizer=warm_recognizer))
    app.state.service = service
    app.state.teach = teach
    app.add_middleware(BodyLimitMiddleware, limits=limits)
    mount_static(app)
    for router in ROUTERS:
        app.include_router(router)
    return app


__all__ = ["ApiError", "BodyLimitMiddleware", "create_app", "lifespan"]
