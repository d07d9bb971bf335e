"""Request and response bodies of the JSON API (pydantic models: they make the OpenAPI docs)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

#: An object on the table: "green2 small box", or {"Color": "green2", "Shape": "box", "Size": "small"}.
ObjectIn = str | dict[str, str]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ErrorDetail(BaseModel):
    status: int = Field(description="The HTTP status.")
    code: str = Field(description="A stable, machine-readable name of the error.")
    message: str = Field(description="What was wrong, naming the field and the value received.")
    field: str | None = Field(None, description="The request field at fault, when there is one.")


class ErrorResponse(BaseModel):
    error: ErrorDetail


class InstructRequest(_Strict):
    objects: list[ObjectIn] = Field(
        description="The objects on the table (at most the service's max_objects).",
        examples=[["yellow small circle", "green2 small box", {"Color": "blue", "Shape": "circle", "Size": "big"}]],
    )
    instruction: str = Field(description="What to do, as typed (at most max_instruction characters).",
                             examples=["grasp the ball"])


class ActRequest(_Strict):
    objects: list[ObjectIn] = Field(description="The objects on the table (the physics world has one of each kind, "
                                                "at most 7).")
    instruction: str
    seed: int = Field(0, ge=0, lt=2**63, description="Seeds the executed action's noise.")


class SceneRequest(_Strict):
    objects: list[ObjectIn]
    highlight: int | None = Field(None, description="0-based index of the object to mark (the robot's choice).")
    action: str | None = Field(None, description="The action drawn above the marked object.")


class TableObjectOut(BaseModel):
    name: str = Field(description="'color size shape', the paper's way of naming an object.")
    features: dict[str, str]


class ChoiceOut(BaseModel):
    rank: int
    action: str
    object: str
    object_index: int
    p: float = Field(description="p(action, object features | words) (eq. 2); not renormalised over the table.")


class InstructResponse(BaseModel):
    model: str
    instruction: str
    words: list[str] = Field(description="Words of the instruction used as evidence.")
    out_of_vocabulary: list[str] = Field(description="Words ignored: the model has never heard them.")
    impossible: bool = Field(description="True when nothing on the table fits (every pair has probability 0).")
    reason: str | None = Field(description="Why the request is impossible, when it is.")
    evidence_probability: float = Field(description="p(words) under the model; 0 means the words contradict it.")
    objects: list[TableObjectOut]
    choices: list[ChoiceOut] = Field(description="Every (action, object) pair, best first.")
    best: ChoiceOut | None


class ActResponse(BaseModel):
    model: str
    instruction: str
    refused: bool = Field(description="The model found the request impossible on this table: nothing was executed.")
    action: str | None
    object: str | None
    object_index: int | None
    p: float = Field(description="p(action, object | words) of the executed choice.")
    requested: list[str] = Field(description="The effects the instruction asks for (its effect words).")
    true_effect: str | None = Field(description="What really happened, as a describer would say it.")
    event: str | None = Field(description="The simulator's event (lift, drop, roll, slide, ...).")
    achieved: bool | None = Field(description="Whether the requested effect happened (None: none requested, "
                                              "or refused).")
    animation: str | None = Field(description="The executed action as an animated GIF (data: URL).")
    frames: int


class HypothesisOut(BaseModel):
    rank: int
    words: str
    asr_p: float = Field(description="p(W^j): the recognizer's probability, normalised over the N-best list.")
    out_of_vocabulary: list[str]
    per_object: list[float] = Field(description="prod_w p(w | X_o) for each object on the table.")
    score: float = Field(description="sum_o prod_w p(w | X_o) * p(W^j) (eq. 3).")
    p_context: float = Field(description="score renormalised over the list.")


class RecognitionOut(BaseModel):
    words: list[str] = Field(description="The recognizer's 1-best words.")
    duration: float = Field(description="Seconds of audio.")
    nbest: list[dict] = Field(description="The N-best list: {'words': str, 'p': float}, best first.")


class SpeechResponse(BaseModel):
    model: str
    recognition: RecognitionOut
    rescored: list[HypothesisOut] = Field(description="The N-best list in the recognizer's order, with eq. 3 scores.")
    winner: str | None = Field(description="The hypothesis that fits the table best; None when none fits.")
    changed_by_context: bool = Field(description="True when the winner is not the recognizer's 1-best.")
    instruction: InstructResponse | None = Field(description="What the robot does for the winner.")


class FeatureValues(BaseModel):
    Color: list[str]
    Shape: list[str]
    Size: list[str]


class ModelSummary(BaseModel):
    name: str
    description: str
    with_affordances: bool
    n_examples: int
    n_words: int
    n_arcs: int


class ModelInfo(ModelSummary):
    features: dict[str, list[str]] = Field(description="Values of each object feature (Color, Shape, Size).")
    actions: list[str]
    vocabulary: list[str]
    renderer: str = Field(description="How the scene is drawn ('svg', or the physics camera).")


class RandomScene(BaseModel):
    seed: int = Field(description="The seed that draws this scene again.")
    objects: list[TableObjectOut]


class SceneResponse(BaseModel):
    renderer: str
    media_type: str
    image: str = Field(description="The picture as a data: URL.")
    alt: str = Field(description="The picture in words.")


class WordSummary(BaseModel):
    word: str
    parents: list[str]


class WordInfo(BaseModel):
    model: str
    word: str
    parents: list[str]
    parent_values: dict[str, list[str]]
    rows: list[str] = Field(description="Row labels of the heatmap (configurations of all parents but the last).")
    columns: list[str] = Field(description="Column labels (values of the last parent).")
    matrix: list[list[float | None]] = Field(
        description="p(word said | parent values); None for configurations never seen in training."
    )
    usage: float = Field(description="p(word said) with no other evidence.")


class WordComparison(BaseModel):
    word: str
    first: list[str]
    second: list[str]
    same: bool


class CompareResponse(BaseModel):
    first: str
    second: str
    arcs_both: list[tuple[str, str]]
    arcs_only_first: list[tuple[str, str]]
    arcs_only_second: list[tuple[str, str]]
    words: list[WordComparison]


class Health(BaseModel):
    status: str
    models: list[str]
    speech: bool
    physics: bool
    renderer: str
