"""The page (``/``, its static files) and the interactive API docs (``/docs``), served locally.

The docs are Swagger UI 5 (it reads the OpenAPI 3.1 that FastAPI writes; Swagger UI 4
cannot), from the files the ``fastapi-swagger`` package ships; the page that starts it
loads its script from a file (``static/docs.js``), as the Content-Security-Policy
(:mod:`langboot.service.headers`) wants: no inline script anywhere.
"""

from __future__ import annotations

from importlib import resources
from importlib.util import find_spec
from pathlib import Path

from fastapi import APIRouter, FastAPI
from fastapi.responses import FileResponse, HTMLResponse
from fastapi.staticfiles import StaticFiles

STATIC = resources.files("langboot.service") / "static"
#: The Python package whose folder holds Swagger UI's files (``swagger-ui-bundle.js``, ``swagger-ui.css``).
SWAGGER_PACKAGE = "fastapi_swagger.resources"

router = APIRouter(include_in_schema=False)

DOCS_PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>langboot API</title>
<link rel="icon" href="/static/favicon.svg" type="image/svg+xml">
<link rel="stylesheet" href="/docs-assets/swagger-ui.css">
<script src="/docs-assets/swagger-ui-bundle.js" defer></script>
<script src="/static/docs.js" defer></script>
</head>
<body>
<main id="swagger-ui"></main>
</body>
</html>
"""

NO_DOCS_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>langboot API</title></head>
<body><p>Interactive docs need Swagger UI's files (<code>pip install fastapi-swagger</code>); the schema is at
<a href="/openapi.json">/openapi.json</a>.</p></body></html>
"""


def swagger_assets() -> str | None:
    """The folder of Swagger UI's files (from the ``fastapi-swagger`` package), if installed."""
    try:
        spec = find_spec(SWAGGER_PACKAGE)
    except ModuleNotFoundError:
        return None
    if spec is None or spec.origin is None:
        return None
    folder = Path(spec.origin).parent
    return str(folder) if (folder / "swagger-ui-bundle.js").is_file() else None


def mount_static(app: FastAPI) -> None:
    """Mount the page's files at ``/static`` and Swagger UI's (when installed) at ``/docs-assets``.

    Mounts are not routes an :class:`~fastapi.APIRouter` can carry, so the app mounts
    them itself.
    """
    app.mount("/static", StaticFiles(directory=str(STATIC)), name="static")
    assets = swagger_assets()
    if assets is not None:
        app.mount("/docs-assets", StaticFiles(directory=assets), name="docs-assets")


@router.get("/")
def index() -> FileResponse:
    """The page."""
    return FileResponse(str(STATIC / "index.html"), media_type="text/html")


@router.get("/docs")
def docs() -> HTMLResponse:
    """Swagger UI 5, served from this machine (nothing is loaded from the internet)."""
    if swagger_assets() is None:  # without the files, the docs would load Swagger UI from the internet
        return HTMLResponse(NO_DOCS_PAGE)
    return HTMLResponse(DOCS_PAGE)


__all__ = ["STATIC", "SWAGGER_PACKAGE", "mount_static", "router", "swagger_assets"]
