"""Example instructions for the table, in words the model knows (tag ``instructions``).

Each value of the action and of the objects' features is named by the word of the
vocabulary that tells it apart best: among the words whose parents in the learned
network include the node (and that refer to something: not "the", "robot", ...),
the one with the largest p(w said | value) - p(w said | another value), when that
is positive (a word said for everything, like "the", tells nothing apart; "slides"
is said for boxes, but seldom). An
example instruction names an action and an object on the table with those words, and
is followed (eq. 2) before it is offered, so the page can say what the robot will do.
"""

from __future__ import annotations

from typing import Any

import pydantic_core
from fastapi import APIRouter, Response

from langboot.bn.refusal import NON_REFERENTIAL
from langboot.service import schemas as S
from langboot.service.deps import ModelName, ServiceDep, json_body
from langboot.service.errors import ERRORS
from langboot.service.registry import ServedModel
from langboot.tasks import TableObject, follow_instruction

router = APIRouter(prefix="/api/models/{model}", tags=["instructions"], responses=ERRORS)

#: The nodes an instruction names, in the order an example says them (the object's features after the action).
NAMED = ("Action", "Size", "Color", "Shape")
#: Examples offered at most.
MAX_EXAMPLES = 4


def value_names(served: ServedModel) -> dict[str, dict[str, str]]:
    """For each value of :data:`NAMED`'s nodes, the vocabulary word that tells it apart best.

    Only referring words whose parents include the node compete; the name is the one
    with the largest positive p(word said | value) - p(word said | another value).
    """
    model = served.model
    schema = model.schema_
    structure = model.structure_
    out: dict[str, dict[str, str]] = {}
    for node in NAMED:
        if node not in schema.names:
            continue
        values = list(schema[node].values)
        prior = model.engine.query((node,)).probabilities[0]
        best: dict[str, tuple[float, str]] = {}
        for word in model.vocabulary:
            if word in NON_REFERENTIAL or node not in structure.parents_of(word):
                continue
            said = float(model.engine.query((word,)).probabilities[0][1])
            for k, v in enumerate(values):
                if not 0 < prior[k] < 1:
                    continue
                given = float(model.engine.query((word,), {node: v}).probabilities[0][1])
                otherwise = (said - given * prior[k]) / (1 - prior[k])
                if given - otherwise > best.get(v, (0.0, ""))[0]:
                    best[v] = (given - otherwise, word)
        out[node] = {v: best[v][1] for v in values if v in best}
    return out


def examples_for(served: ServedModel, objects: list[TableObject]) -> dict[str, Any]:
    """Up to :data:`MAX_EXAMPLES` instructions for ``objects``, each followed: the response's fields."""
    names: dict[str, dict[str, str]] = served.cached("value-names", lambda: value_names(served))  # type: ignore[assignment]
    vocabulary = set(served.model.vocabulary)
    the = ["the"] if "the" in vocabulary else []
    subject = [w for w in ("the", "robot") if w in vocabulary] if "robot" in vocabulary else []
    verbs = names.get("Action", {})
    actions = [a for a in served.actions if a in verbs]
    examples: list[dict[str, Any]] = []
    seen: set[str] = set()
    for k, obj in enumerate(objects):
        if len(examples) >= MAX_EXAMPLES or not actions:
            break
        feats = dict(obj.features)
        described = [names.get(n, {}).get(feats.get(n, "")) for n in NAMED[1:]]
        noun = [w for w in described if w]
        if not noun:
            continue
        action = actions[k % len(actions)]
        text = " ".join([*subject, verbs[action], *the, *noun])
        if text in seen:
            continue
        seen.add(text)
        result = follow_instruction(served.model, objects, text)
        if result.best is None:
            continue
        best = result.best
        examples.append({"instruction": text, "action": best.action, "object": str(best.object),
                         "object_index": best.object_index, "p": best.probability})
    return {"model": served.name, "names": names, "examples": examples}


@router.post("/examples", response_model=S.ExamplesResponse, dependencies=[json_body])
async def examples(model: ModelName, body: S.ExamplesRequest, service: ServiceDep) -> Response:
    """Example instructions for the objects on the table, in words the model knows, each with what the robot does."""
    served = service.model(model)
    objects = service.objects(served, body.objects)
    return Response(pydantic_core.to_json(examples_for(served, objects)), media_type="application/json")


__all__ = ["MAX_EXAMPLES", "NAMED", "examples_for", "router", "value_names"]
