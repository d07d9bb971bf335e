"""The served models: their list and what each knows (tag ``models``)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from langboot.service import schemas as S
from langboot.service.deps import ModelName, RegistryDep, RendererDep, ServiceDep
from langboot.service.errors import ERRORS
from langboot.service.registry import ServedModel

router = APIRouter(prefix="/api/models", tags=["models"])


def summary(served: ServedModel) -> dict[str, Any]:
    """A served model in a few numbers (the fields of :class:`~langboot.service.schemas.ModelSummary`)."""
    m = served.model
    return {"name": served.name, "description": served.description, "with_affordances": m.with_affordances,
            "n_examples": m.n_examples_, "n_words": len(m.vocabulary), "n_arcs": len(m.structure_.arcs)}


@router.get("", response_model=list[S.ModelSummary])
def list_models(registry: RegistryDep) -> list[dict]:
    """The served models, the default first."""
    return [summary(m) for m in registry.values()]


@router.get("/{model}", response_model=S.ModelInfo, responses=ERRORS)
def model_info(model: ModelName, service: ServiceDep, renderer: RendererDep) -> dict:
    """A served model in full: its features and their values, actions, vocabulary and scene renderer."""
    served = service.model(model)
    return {**summary(served), "features": {k: list(v) for k, v in served.feature_values.items()},
            "actions": list(served.actions), "vocabulary": list(served.model.vocabulary), "renderer": renderer.name}


__all__ = ["router", "summary"]
