"""What words mean: the vocabulary, a word's CPT, the learned network (tag ``words``)."""

from __future__ import annotations

import itertools
from typing import Annotated

import numpy as np
from fastapi import APIRouter, Path, Response

from langboot.errors import UnknownValueError
from langboot.service import schemas as S
from langboot.service.deps import ModelName, ServiceDep
from langboot.service.errors import ERRORS, SVG_RESPONSES, ApiError
from langboot.service.registry import ServedModel

router = APIRouter(prefix="/api/models/{model}", tags=["words"], responses=ERRORS)


def word_info(served: ServedModel, word: str) -> S.WordInfo:
    """A word's parents and its CPT p(word said | parents), laid out as a heatmap.

    Raises
    ------
    ApiError
        404 when ``word`` is not a word of the model.
    """
    model = served.model
    schema = model.schema_
    if word not in schema or schema[word].kind != "word":
        known = model.vocabulary
        raise ApiError(404, "unknown_word", str(UnknownValueError("word", word, known, context="of the model")),
                       "word")
    parents = list(model.structure_.parents_of(word))
    cpt = model.network_.cpt(word)  # shape (card(p1), ..., card(pk), 2)
    present = np.where(cpt.sum(axis=-1) > 0, cpt[..., 1], np.nan)
    values = {p: list(schema[p].values) for p in parents}
    if not parents:
        rows, cols, mat = ["(no parents)"], [word], present.reshape(1, 1)
    else:
        cols = values[parents[-1]]
        head = parents[:-1]
        # Row-major over the head parents, as the CPT's axes are laid out.
        rows = [", ".join(f"{p}={v}" for p, v in zip(head, combo, strict=True))
                for combo in itertools.product(*(values[p] for p in head))] if head else \
            [f"p({word} | {parents[-1]})"]
        mat = present.reshape(-1, len(cols))
    usage = float(model.engine.query((), {word: 1}).evidence_probability[0])
    return S.WordInfo(
        model=served.name, word=word, parents=parents, parent_values=values, rows=rows, columns=cols,
        matrix=[[None if np.isnan(v) else float(v) for v in row] for row in mat], usage=usage,
    )


def network_svg(served: ServedModel) -> bytes:
    """The learned network of ``served`` drawn by Graphviz, as SVG."""
    from langboot.report.figures import GraphvizRenderer, network_graph

    graph = network_graph(served.model, title=f"{served.name}: the learned network")
    return GraphvizRenderer().render(graph.source, "svg")


@router.get("/words", response_model=list[S.WordSummary])
def words(model: ModelName, service: ServiceDep) -> list[S.WordSummary]:
    """Every word of the vocabulary with its parents in the learned network."""
    served = service.model(model)
    st = served.model.structure_
    return [S.WordSummary(word=w, parents=list(st.parents_of(w))) for w in served.model.vocabulary]


@router.get("/words/{word}", response_model=S.WordInfo)
async def word(model: ModelName, word: Annotated[str, Path(max_length=64)], service: ServiceDep) -> S.WordInfo:
    """A word's parents and its CPT p(word said | parents), laid out as a heatmap."""
    return word_info(service.model(model), word)


@router.get("/network.svg", responses=SVG_RESPONSES, response_class=Response)
def network(model: ModelName, service: ServiceDep) -> Response:
    """The learned network drawn by Graphviz (affordance nodes filled, words white)."""
    served = service.model(model)
    svg = served.cached("network.svg", lambda: network_svg(served))
    return Response(svg, media_type="image/svg+xml")


__all__ = ["network_svg", "router", "word_info"]
