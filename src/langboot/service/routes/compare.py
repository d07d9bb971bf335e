"""Two models side by side: their arcs and every word's parents (tag ``words``)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Response

from langboot.service import schemas as S
from langboot.service.deps import ServiceDep
from langboot.service.errors import ERRORS, SVG_RESPONSES, ApiError
from langboot.service.registry import ServedModel
from langboot.service.state import Service

router = APIRouter(prefix="/api", tags=["words"])

#: A query parameter naming a served model.
ModelQuery = Annotated[str, Query(max_length=40)]


def comparable(service: Service, first: str, second: str) -> tuple[ServedModel, ServedModel]:
    """The served models ``first`` and ``second``.

    Raises
    ------
    ApiError
        404 for an unknown model; 422 when the two have different nodes.
    """
    a, b = service.model(first), service.model(second)
    if a.model.schema_.names != b.model.schema_.names:
        raise ApiError(422, "incomparable_models", f"models {a.name!r} and {b.name!r} have different nodes; only "
                       "models over the same schema can be compared", "second")
    return a, b


@router.get("/compare", response_model=S.CompareResponse, responses=ERRORS)
def compare(first: ModelQuery, second: ModelQuery, service: ServiceDep) -> dict:
    """Two models side by side: their arcs and every word's parents."""
    a, b = comparable(service, first, second)
    from langboot.report.figures import arc_differences

    diff = arc_differences(a.model, b.model)
    sa, sb = a.model.structure_, b.model.structure_
    return {
        "first": a.name, "second": b.name, "arcs_both": diff["both"], "arcs_only_first": diff["first"],
        "arcs_only_second": diff["second"],
        "words": [{"word": w, "first": list(sa.parents_of(w)), "second": list(sb.parents_of(w)),
                   "same": sa.parents_of(w) == sb.parents_of(w)} for w in a.model.vocabulary],
    }


@router.get("/compare.svg", responses=SVG_RESPONSES, response_class=Response)
def compare_svg(first: ModelQuery, second: ModelQuery, service: ServiceDep) -> Response:
    """The arcs of two models in one drawing: in both, only in the first, only in the second."""
    a, b = comparable(service, first, second)
    from langboot.report.figures import GraphvizRenderer, comparison_graph

    def draw() -> bytes:
        g = comparison_graph(a.model, b.model, a.model.schema_, (a.name, b.name))
        return GraphvizRenderer().render(g.source, "svg")

    return Response(a.cached(f"compare:{b.name}", draw), media_type="image/svg+xml")


__all__ = ["comparable", "router"]
