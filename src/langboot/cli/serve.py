"""``langboot serve``: the web app (FastAPI under uvicorn)."""

from pathlib import Path
from typing import Annotated

import typer

from langboot.cli import app
from langboot.cli._common import console, handle_errors
from langboot.errors import ExternalToolError, MissingExtraError


@app.command()
@handle_errors
def serve(
    model: Annotated[
        list[str] | None,
        typer.Option("--model", "-m", help="NAME=PATH of a model file written by 'langboot learn' (repeatable)."),
    ] = None,
    data: Annotated[
        Path | None, typer.Option("--data", help="Learn at start-up from a bayesian_net/ folder (all four models).")
    ] = None,
    host: Annotated[str, typer.Option(help="Address to listen on (127.0.0.1: this machine only).")] = "127.0.0.1",
    port: Annotated[int, typer.Option(min=0, max=65535, help="Port to listen on.")] = 8000,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the embedded demo world (without --model/--data).")] = 0,
    asr_workers: Annotated[int, typer.Option(min=1, help="Recognizer worker processes.")] = 1,
    asr_nice: Annotated[int, typer.Option(min=0, max=19, help="Niceness of the recognizer workers (19: typed "
                                                              "instructions first; 0: recordings as urgent).")] = 19,
    stream_search: Annotated[
        str, typer.Option(help="When a recording streamed from the page is searched: batch (at Stop, the same "
                               "result as uploading it) or live (while it is spoken: less work at Stop).")
    ] = "batch",
    scene: Annotated[
        str, typer.Option(help="How the table is shown: auto (the physics world's camera when installed, else "
                               "a drawing), physics, or svg.")
    ] = "auto",
    request_timeout: Annotated[
        float, typer.Option(min=0.1, help="Seconds a request may take to arrive whole (headers and body); "
                                          "a slower client gets 408 and is disconnected.")
    ] = 10.0,
    max_connections: Annotated[
        int, typer.Option(min=1, help="Open connections at most (also kept below the open-file limit); beyond it "
                                      "the connection waiting longest for its request is closed.")
    ] = 200,
    database: Annotated[
        str | None, typer.Option(help="Teach mode's database: a SQLAlchemy URL or an SQLite file (default "
                                      "~/.local/share/langboot/teach.sqlite; env LANGBOOT_DATABASE).",
                                 envvar="LANGBOOT_DATABASE")
    ] = None,
    token: Annotated[
        str | None, typer.Option(help="Teaching (writes under /api/teach) needs 'Authorization: Bearer TOKEN'. "
                                      "Without it a server bound beyond this machine is read-only.",
                                 envvar="LANGBOOT_TOKEN")
    ] = None,
    perception_experiments: Annotated[
        int, typer.Option(min=4, help="Physics experiments the robot explores alone before it is taught; its "
                                      "effect perception clusters them (simulated once, then cached).")
    ] = 30,
    physics_cache: Annotated[
        Path | None, typer.Option(help="Cache of simulated physics experiments (default ~/.cache/langboot/physics).")
    ] = None,
    access_log: Annotated[
        bool, typer.Option("--access-log", help="Print one line per request to standard error (client, method, "
                                                "path, status, bytes, ms; never a body or the query).")
    ] = False,
) -> None:
    """Serve the page and JSON API: put objects on the table, type or say an instruction, explore words.

    With neither --model nor --data it learns the embedded demo world at start-up.
    """
    try:
        import uvicorn

        from langboot.service import ModelRegistry, create_app
        from langboot.service.recognition import RecognitionPool
        from langboot.service.registry import demo_models, models_from_data, models_from_files
    except ImportError as exc:
        raise MissingExtraError("web", getattr(exc, "name", None) or "fastapi", needed_by="langboot serve") from None
    with console.status("loading models"):
        served = []
        if data is not None:
            served += models_from_data(data)
        served += models_from_files(model or [])
        if not served:
            served = demo_models(seed=seed)
        registry = ModelRegistry(served)
    for m in registry.values():
        console.print(f"model [bold]{m.name}[/]: {m.description}", highlight=False)
    renderer, actor = _scene(scene)
    if stream_search not in ("batch", "live"):
        raise typer.BadParameter(f"batch or live; got {stream_search!r}", param_hint="--stream-search")
    pool = RecognitionPool(n_workers=asr_workers, nice=asr_nice, stream_search=stream_search)
    teach = _teach(registry, database, token, host, actor, data, perception_experiments, physics_cache)
    web = create_app(registry, recognition=pool, renderer=renderer, actor=actor,
                     warm_recognizer=True, teach=teach, access_log=access_log)
    if access_log:
        _log_requests_to_stderr()
    console.print(f"serving on http://{host}:{port}/  (API docs: http://{host}:{port}/docs; Ctrl-C stops)",
                  highlight=False)
    from langboot.service.connections import protocol_class

    cap = connection_cap(max_connections)
    # uvicorn's own access log stays off; --access-log turns on the app's (langboot.service.headers),
    # which logs every request, the ones refused before routing included.
    # Slow or half-open clients: a deadline per request and a cap on connections
    # (langboot.service.connections); idle keep-alive connections close after 5 s.
    uvicorn.run(web, host=host, port=port, log_level="warning", access_log=False,
                http=protocol_class(request_timeout=request_timeout, max_connections=cap),  # type: ignore[arg-type]
                timeout_keep_alive=5, h11_max_incomplete_event_size=16 * 1024)


def _teach(registry, database: str | None, token: str | None, host: str, actor, data: Path | None,
           perception_experiments: int, physics_cache: Path | None):
    """Teach mode's sessions over the database (None when the teach extra is missing: /teach answers 503)."""
    try:
        from langboot.store import TeachStore
    except ImportError:
        console.print("[yellow]teach mode is off:[/] it needs pip install 'langboot[teach]'", highlight=False)
        return None
    from langboot.experiments.teach import RobotSenses, Teacher
    from langboot.service.teach import LOCAL_HOSTS, TeachService

    store = TeachStore.open(database)
    cache = physics_cache if physics_cache is not None else Path.home() / ".cache" / "langboot" / "physics"

    def senses() -> RobotSenses:
        return RobotSenses.learn(perception_experiments, cache_dir=cache)

    run = None if actor is None else actor.world.run
    teacher = Teacher(store, senses=senses, run_in_world=run)
    local = host in LOCAL_HOSTS
    service = TeachService(teacher, registry, token=token, local_only=local,
                           authors_root=data)
    console.print(f"teach mode: {store.url} ({service.policy}; the page: /teach)", highlight=False)
    return service
def _log_requests_to_stderr() -> None:
    """Send the service's access log (one line per request) to standard error, each line timestamped."""
    import logging
    import sys

    from langboot.service.headers import ACCESS_LOGGER

    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(asctime)s %(message)s"))
    logger = logging.getLogger(ACCESS_LOGGER)
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    logger.propagate = False


#: File descriptors kept for the process itself (models, the recognizer's pipes, logs).
RESERVED_FDS = 64


def connection_cap(requested: int) -> int:
    """``requested``, kept below the process's open-file limit less :data:`RESERVED_FDS`."""
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_NOFILE)
    if soft == resource.RLIM_INFINITY:
        return requested
    return max(1, min(requested, soft - RESERVED_FDS))


def _scene(kind: str):
    """(renderer, actor) for ``--scene``: the physics world's, or the SVG drawing's (no actor)."""
    from langboot.service.physics import (
        PhysicsActor,
        PhysicsSceneRenderer,
        SharedWorld,
        physics_available,
    )

    if kind not in ("auto", "physics", "svg"):
        raise typer.BadParameter(f"must be auto, physics or svg; got {kind!r}", param_hint="'--scene'")
    if kind == "svg":
        return None, None
    if not physics_available():
        if kind == "physics":
            raise MissingExtraError("physics", "mujoco", needed_by="--scene physics")
        return None, None
    world = SharedWorld()
    try:
        with console.status("starting the physics world"):
            world.start()
    except ExternalToolError as exc:
        if kind == "physics":
            raise
        console.print(f"[yellow]the scene is drawn instead:[/] {exc}", highlight=False)
        return None, None
    return PhysicsSceneRenderer(world), PhysicsActor(world)
