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
    web = create_app(registry, recognition=pool, renderer=renderer, actor=actor, warm_recognizer=True)
    console.print(f"serving on http://{host}:{port}/  (API docs: http://{host}:{port}/docs; Ctrl-C stops)",
                  highlight=False)
    from langboot.service.connections import protocol_class

    cap = connection_cap(max_connections)
    # No access log: one line per request is CPU on the event loop that serves the others.
    # Slow or half-open clients: a deadline per request and a cap on connections
    # (langboot.service.connections); idle keep-alive connections close after 5 s.
    uvicorn.run(web, host=host, port=port, log_level="warning", access_log=False,
                http=protocol_class(request_timeout=request_timeout, max_connections=cap),  # type: ignore[arg-type]
                timeout_keep_alive=5, h11_max_incomplete_event_size=16 * 1024)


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
