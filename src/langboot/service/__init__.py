"""The web service: a FastAPI app over named, read-only models, and one page.

``langboot serve`` runs it under uvicorn. Layer: above :mod:`langboot.report` and the
application layer, below :mod:`langboot.cli`; it converts requests, calls langboot and
renders the answers. Needs the ``web`` extra (``pip install 'langboot[web]'``).
"""

from langboot.service.limits import ServiceLimits
from langboot.service.registry import ModelRegistry, ServedModel, UnknownModelError

WEB_INSTALL = "pip install 'langboot[web]'"

__all__ = ["WEB_INSTALL", "ModelRegistry", "ServedModel", "ServiceLimits", "UnknownModelError", "create_app"]


def create_app(*args, **kwargs):
    """:func:`langboot.service.app.create_app` (imported on use: FastAPI is an optional extra)."""
    from langboot.service.app import create_app as _create_app

    return _create_app(*args, **kwargs)
