"""The service itself: is it up, what can it do, which limits apply (tag ``service``)."""

from __future__ import annotations

from fastapi import APIRouter

from langboot._json import to_jsonable
from langboot.service import schemas as S
from langboot.service.deps import LimitsDep, RendererDep, ServiceDep

router = APIRouter(prefix="/api", tags=["service"])


@router.get("/health", response_model=S.Health)
async def health(service: ServiceDep, renderer: RendererDep) -> S.Health:
    """Whether the service is up, which models it serves, and whether speech and the physics world work."""
    return S.Health(status="ok", models=list(service.registry), speech=service.speech,
                    physics=service.actor is not None, renderer=renderer.name)


@router.get("/limits")
def get_limits(limits: LimitsDep) -> dict:
    """The limits every request is checked against before work starts."""
    return to_jsonable(limits)


__all__ = ["router"]
