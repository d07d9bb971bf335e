"""Instructions carried out in the physics world: choose, execute, check the effect (tag ``instructions``).

The work runs in a thread (a few seconds of simulation, one action at a time behind the
world's lock); the number of actions waiting is bounded by ``max_pending_act``.
"""

from __future__ import annotations

import base64

from fastapi import APIRouter

from langboot.service import schemas as S
from langboot.service.deps import ActorDep, LimitsDep, ModelName, ServiceDep, json_body
from langboot.service.errors import ERRORS, ApiError
from langboot.service.physics import PHYSICS_INSTALL

router = APIRouter(prefix="/api/models/{model}", tags=["instructions"], responses=ERRORS)


@router.post("/act", response_model=S.ActResponse, dependencies=[json_body])
async def execute(model: ModelName, body: S.ActRequest, service: ServiceDep, limits: LimitsDep,
                  actor: ActorDep) -> S.ActResponse:
    """Follow a typed instruction in the physics world: choose, execute, check the requested effect."""
    served = service.model(model)
    text = service.instruction(body.instruction)
    objects = service.objects(served, body.objects)
    if actor is None:
        raise ApiError(503, "physics_unavailable", f"this service has no physics world; install it with "
                       f"{PHYSICS_INSTALL} and start langboot serve with --scene physics (or auto)")
    from langboot.service.physics import physical_table

    try:
        physical_table(objects)
    except ValueError as exc:
        raise ApiError(422, "invalid_table", f"objects: {exc}", "objects") from None
    if service.pending_act >= limits.max_pending_act:
        raise ApiError(503, "busy", f"{service.pending_act} actions are waiting for the physics world (the "
                       f"limit is {limits.max_pending_act}); try again in a few seconds")
    import anyio.to_thread

    service.pending_act += 1
    try:
        done = await anyio.to_thread.run_sync(lambda: actor.act(served.model, objects, text, seed=body.seed))
    finally:
        service.pending_act -= 1
    r = done.result
    index = None if r.object is None else r.table.index(r.object)
    return S.ActResponse(
        model=served.name, instruction=text, refused=r.refused, action=r.action,
        object=None if index is None else str(objects[index]), object_index=index, p=r.probability,
        requested=sorted(r.requested), true_effect=r.true_effect, event=r.event, achieved=r.achieved,
        animation=None if done.animation is None else
        f"data:image/gif;base64,{base64.b64encode(done.animation).decode('ascii')}",
        frames=done.frames, mapped={k: list(v) for k, v in r.mapped.items()}, ignored=list(r.ignored),
        suggestions={k: list(v) for k, v in r.suggestions.items()}, refusal=r.refusal, verdict=r.verdict,
        reason=r.reason,
    )


__all__ = ["router"]
