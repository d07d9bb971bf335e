"""The API's routers, one per feature; :data:`ROUTERS` lists them in the order the app includes them.

=====================  ==============================================================
module                 routes
=====================  ==============================================================
:mod:`.pages`          ``/`` (the page), ``/docs`` (Swagger UI, served locally)
:mod:`.health`         ``/api/health``, ``/api/limits``
:mod:`.models`         ``/api/models``, ``/api/models/{model}``
:mod:`.table`          ``.../random-scene``, ``.../scene``
:mod:`.instructions`   ``.../instruct`` (eq. 2), ``.../speech`` (eq. 3), ``.../speech/stream``
                       (a WebSocket: the recording sent while it is spoken)
:mod:`.examples`       ``.../examples`` (instructions in words the model knows)
:mod:`.act`            ``.../act`` (the physics world)
:mod:`.words`          ``.../words``, ``.../words/{word}``, ``.../network.svg``
:mod:`.compare`        ``/api/compare``, ``/api/compare.svg``
:mod:`.teach`          ``/teach`` (teach mode's page), ``/api/teach/...``
=====================  ==============================================================

A route reads the app's state through :mod:`langboot.service.deps` and raises
:class:`~langboot.service.errors.ApiError` for what the client got wrong.
"""

from __future__ import annotations

from fastapi import APIRouter

from langboot.service.routes import act, compare, examples, health, instructions, models, pages, table, teach, words

ROUTERS: tuple[APIRouter, ...] = (
    pages.router, health.router, models.router, table.router, instructions.router, examples.router, act.router,
    words.router, compare.router, teach.router,
)

__all__ = ["ROUTERS"]
