"""Request and response bodies of the JSON API (pydantic models: they make the OpenAPI docs)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

#: An object on the table: "green2 small box", or {"Color": "green2", "Shape": "box", "Size": "small"}.
ObjectIn = str | dict[str, str]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ErrorDetail(BaseModel):
    """What went wrong: HTTP status, a stable code, a message naming the field, the field."""
    status: int = Field(description="The HTTP status.")
    code: str = Field(description="A stable, machine-readable name of the error.")
    message: str = Field(description="What was wrong, naming the field and the value received.")
    field: str | None = Field(None, description="The request field at fault, when there is one.")


class ErrorResponse(BaseModel):
    """The body of every error response: ``{"error": ErrorDetail}``."""
    error: ErrorDetail


class InstructRequest(_Strict):
    """A typed instruction and the objects on the table (``POST /models/{name}/instruct``)."""
    objects: list[ObjectIn] = Field(
        description="The objects on the table (at most the service's max_objects).",
        examples=[["yellow small circle", "green2 small box", {"Color": "blue", "Shape": "circle", "Size": "big"}]],
    )
    instruction: str = Field(description="What to do, as typed (at most max_instruction characters).",
                             examples=["grasp the ball"])


class ActRequest(_Strict):
    """An instruction for the physics robot to carry out on the objects on the table."""
    objects: list[ObjectIn] = Field(description="The objects on the table (the physics world has one of each kind, "
                                                "at most 7).")
    instruction: str
    seed: int = Field(0, ge=0, lt=2**63, description="Seeds the executed action's noise.")


class SceneRequest(_Strict):
    """Objects to draw, optionally marking the one an action is done on."""
    objects: list[ObjectIn]
    highlight: int | None = Field(None, description="0-based index of the object to mark (the robot's choice).")
    action: str | None = Field(None, description="The action drawn above the marked object.")


class ExamplesRequest(_Strict):
    """The objects on the table, for example instructions that fit them."""
    objects: list[ObjectIn]


class ExampleOut(BaseModel):
    """An example instruction, in words the model knows, and what the robot does for it."""
    instruction: str
    action: str
    object: str
    object_index: int = Field(description="0-based index of the object on the table.")
    p: float = Field(description="p(action, object | words), as in an instruction's choices.")


class ExamplesResponse(BaseModel):
    """Example instructions for a table, each made of words of the model's vocabulary."""
    model: str
    names: dict[str, dict[str, str]] = Field(
        description="For each feature or action value, the word of the vocabulary that names it best, "
                    "e.g. {'Shape': {'circle': 'ball'}}; a value no word names is left out.")
    examples: list[ExampleOut]


class TableObjectOut(BaseModel):
    """An object on the table: its name and feature values."""
    name: str = Field(description="'color size shape', the paper's way of naming an object.")
    features: dict[str, str]


class ChoiceOut(BaseModel):
    """One ranked (action, object) pair with p(a, F_o | W_s) (eq. 2)."""
    rank: int
    action: str
    object: str
    object_index: int
    p: float = Field(description="p(action, object features | words) (eq. 2); not renormalised over the table.")


class InstructResponse(BaseModel):
    """The ranked (action, object) pairs for an instruction, or the verdict that nothing fits."""
    model: str
    instruction: str
    words: list[str] = Field(description="Words of the instruction used as evidence.")
    out_of_vocabulary: list[str] = Field(description="Words that are not the model's words (mapped or ignored).")
    mapped: dict[str, list[str]] = Field(description="Each form outside the vocabulary that the lexicon knows -> "
                                                     "the model's words it stood for (docs/language.md).")
    ignored: list[str] = Field(description="Every word that gave no evidence: unknown words and function words.")
    suggestions: dict[str, list[str]] = Field(description="Each ignored word that is not a function word -> close "
                                                          "matches among the words the model knows.")
    refusal: str | None = Field(description="Why the instruction was refused without inference (no known word "
                                            "names an action, an object or an effect), or null.")
    verdict: str = Field(description='"possible", "impossible here" (nothing on this table), "impossible" (the '
                               'words contradict the robot\'s experience) or "not understood" (docs/refusal.md).')
    impossible: bool = Field(description="True when the robot refuses the request (any verdict but possible).")
    reason: str | None = Field(description="Why the request is impossible, when it is.")
    evidence_probability: float = Field(description="p(words) under the model; 0 means the words contradict it.")
    objects: list[TableObjectOut]
    choices: list[ChoiceOut] = Field(description="Every (action, object) pair, best first.")
    best: ChoiceOut | None


class ActResponse(BaseModel):
    """What the physics robot did (or why it refused) and the effect it perceived."""
    model: str
    instruction: str
    refused: bool = Field(description="The model found the request impossible on this table: nothing was executed.")
    verdict: str = Field(default="possible", description='The judgement of the request: "possible", "impossible '
                         'here", "impossible" or "not understood" (docs/refusal.md).')
    reason: str | None = Field(default=None, description="Why, in words (the verdict's reason).")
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
    mapped: dict[str, list[str]] = Field(description="As in the instruct response.")
    ignored: list[str] = Field(description="As in the instruct response.")
    suggestions: dict[str, list[str]] = Field(description="As in the instruct response.")
    refusal: str | None = Field(description="As in the instruct response.")


class HypothesisOut(BaseModel):
    """One N-best hypothesis rescored with the objects in context (eq. 3)."""
    rank: int
    words: str
    asr_p: float = Field(description="p(W^j): the recognizer's probability, normalised over the N-best list.")
    out_of_vocabulary: list[str]
    per_object: list[float] = Field(description="prod_w p(w | X_o) for each object on the table.")
    score: float = Field(description="sum_o prod_w p(w | X_o) * p(W^j) (eq. 3).")
    p_context: float = Field(description="score renormalised over the list.")
    verdict: str | None = Field(None, description="With a calibrated model, whether the robot could carry the "
                                                  "hypothesis out on this table ('possible', 'impossible here', "
                                                  "...); None otherwise.")


class RecognitionOut(BaseModel):
    """The recognizer's output for a recording: 1-best words, duration, N-best list."""
    words: list[str] = Field(description="The recognizer's 1-best words.")
    duration: float = Field(description="Seconds of audio.")
    nbest: list[dict] = Field(description="The N-best list: {'words': str, 'p': float}, best first.")


class SpeechResponse(BaseModel):
    """A spoken instruction: the recognition, its N-best list rescored in context, the winner."""
    model: str
    recognition: RecognitionOut
    rescored: list[HypothesisOut] = Field(description="The N-best list in the recognizer's order, with eq. 3 scores.")
    winner: str | None = Field(description="The hypothesis to act on: the highest-scoring one that is possible on "
                                           "the table (with a calibrated model), else the highest score; None when "
                                           "none fits.")
    best_by_score: str | None = Field(None, description="The hypothesis of the highest score (eq. 3), possible "
                                                        "or not; None when every score is 0.")
    changed_by_context: bool = Field(description="True when the winner is not the recognizer's 1-best.")
    instruction: InstructResponse | None = Field(description="What the robot does for the winner.")


class ModelSummary(BaseModel):
    """A served model: name, description, topology and size."""
    name: str
    description: str
    with_affordances: bool
    n_examples: int
    n_words: int
    n_arcs: int


class ModelInfo(ModelSummary):
    """A served model in full: its features, actions, vocabulary and scene renderer."""
    features: dict[str, list[str]] = Field(description="Values of each object feature (Color, Shape, Size).")
    actions: list[str]
    vocabulary: list[str]
    renderer: str = Field(description="How the scene is drawn ('svg', or the physics camera).")


class RandomScene(BaseModel):
    """A random table of objects and the seed that draws it again."""
    seed: int = Field(description="The seed that draws this scene again.")
    objects: list[TableObjectOut]


class SceneResponse(BaseModel):
    """A drawing of the table (a data: URL) and its description in words."""
    renderer: str
    media_type: str
    image: str = Field(description="The picture as a data: URL.")
    alt: str = Field(description="The picture in words.")


class WordSummary(BaseModel):
    """A word and its parents in the network."""
    word: str
    parents: list[str]


class WordInfo(BaseModel):
    """A word's parents and CPT: p(word | parents) per parent configuration, as a heatmap."""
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
    """A word's parents in two models, and whether they are the same."""
    word: str
    first: list[str]
    second: list[str]
    same: bool


class CompareResponse(BaseModel):
    """The arcs of two models: in both, only in the first, only in the second; per word."""
    first: str
    second: str
    arcs_both: list[tuple[str, str]]
    arcs_only_first: list[tuple[str, str]]
    arcs_only_second: list[tuple[str, str]]
    words: list[WordComparison]


class Health(BaseModel):
    """Whether the service is up, which models it serves and which optional parts work."""
    status: str
    models: list[str]
    speech: bool
    physics: bool
    renderer: str
