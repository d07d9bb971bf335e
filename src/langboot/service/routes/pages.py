"""The page (``/``, its static files) and the interactive API docs (``/docs``), served locally."""

from __future__ import annotations

from importlib import resources

from fastapi import APIRouter, FastAPI
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import FileResponse, HTMLResponse
from fastapi.staticfiles import StaticFiles

STATIC = resources.files("langboot.service") / "static"

router = APIRouter(include_in_schema=False)


def swagger_assets() -> str | None:
    """The folder of Swagger UI's files from the swagger-ui-bundle package, if installed."""
    try:
        from swagger_ui_bundle import swagger_ui_path
    except ImportError:
        return None
    return str(swagger_ui_path)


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
    """Swagger UI from the swagger-ui-bundle package (nothing loaded from the internet)."""
    if swagger_assets() is None:  # without the bundle, the docs would load Swagger UI from the internet
        return HTMLResponse("<p>Interactive docs need swagger-ui-bundle; the schema is at "
                            "<a href='/openapi.json'>/openapi.json</a>.</p>")
    return get_swagger_ui_html(openapi_url="/openapi.json", title="langboot API",
                               swagger_js_url="/docs-assets/swagger-ui-bundle.js",
                               swagger_css_url="/docs-assets/swagger-ui.css",
                               swagger_favicon_url="/static/favicon.svg")


__all__ = ["STATIC", "mount_static", "router", "swagger_assets"]
