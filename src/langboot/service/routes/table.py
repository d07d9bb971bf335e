"""The table: random scenes and pictures of a scene (tag ``table``)."""

from __future__ import annotations

import itertools
import secrets
from typing import Annotated

import numpy as np
from fastapi import APIRouter, Query

from langboot.errors import UnknownValueError
from langboot.service import schemas as S
from langboot.service.deps import LimitsDep, ModelName, RendererDep, ServiceDep, json_body
from langboot.service.errors import ERRORS, ApiError
from langboot.tasks import TableObject

router = APIRouter(prefix="/api/models/{model}", tags=["table"], responses=ERRORS)


def object_out(o: TableObject) -> S.TableObjectOut:
    """An object on the table as the API shows it: its name and its features."""
    return S.TableObjectOut(name=str(o), features=dict(o.features))


@router.get("/random-scene", response_model=S.RandomScene)
def random_scene(
    model: ModelName,
    service: ServiceDep,
    limits: LimitsDep,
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
    return S.RandomScene(seed=seed, objects=[object_out(o) for o in objs])


@router.post("/scene", response_model=S.SceneResponse, dependencies=[json_body])
def scene(model: ModelName, body: S.SceneRequest, service: ServiceDep, renderer: RendererDep) -> S.SceneResponse:
    """A picture of the table, the chosen object marked."""
    served = service.model(model)
    objects = service.objects(served, body.objects)
    if body.highlight is not None and not 0 <= body.highlight < len(objects):
        raise ApiError(422, "invalid_field", f"highlight: {body.highlight} is not the index of an object on "
                       f"the table (0..{len(objects) - 1})", "highlight")
    if body.action is not None and body.action not in served.actions:
        raise ApiError(422, "unknown_value", f"action: {UnknownValueError('action', body.action, served.actions)}",
                       "action")
    img = renderer.render(objects, served.feature_values, highlight=body.highlight, action=body.action)
    return S.SceneResponse(renderer=renderer.name, media_type=img.media_type, image=img.data_url(), alt=img.alt)


__all__ = ["object_out", "router"]
