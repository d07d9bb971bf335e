"""The state one app's routes share, and the request checks that need it.

One :class:`Service` per app, kept in ``app.state.service`` by
:func:`langboot.service.app.create_app` and handed to the routes by
:mod:`langboot.service.deps`: the served models, the limits, the recognizer pool, the
scene renderer, the physics actor, and the counters of waiting work.
"""

from __future__ import annotations

from collections.abc import Sequence

from langboot.errors import ExternalToolError, UnknownValueError
from langboot.service import schemas as S
from langboot.service.errors import ApiError
from langboot.service.limits import ServiceLimits
from langboot.service.physics import PhysicsActor
from langboot.service.recognition import RecognitionPool
from langboot.service.registry import ModelRegistry, ServedModel, UnknownModelError
from langboot.service.scene import SceneRenderer
from langboot.tasks import TableObject

#: Object names parsed per model, kept for the next request (a table is typed again and
#: again); emptied when it reaches this size.
_MAX_PARSED_OBJECTS = 4096


def speech_available() -> bool:
    """Whether recordings can be recognized here (pocketsphinx and soundfile import)."""
    try:
        RecognitionPool.check_available()
    except ExternalToolError:
        return False
    return True


class Service:
    """What the route functions share: models, limits, the recognizer pool, the scene renderer.

    Parameters
    ----------
    registry : ModelRegistry
        The served models.
    limits : ServiceLimits
        The bounds every request is checked against.
    recognition : RecognitionPool or None
        The recognizer workers (None: a service without speech).
    renderer : SceneRenderer or None
        Draws the table.
    actor : PhysicsActor, optional
        Executes instructions in the physics world; None answers ``POST .../act`` with 503.
    speech : bool
        Whether recognition is available (``GET /api/health``).
    """

    def __init__(self, registry: ModelRegistry, limits: ServiceLimits, recognition: RecognitionPool | None,
                 renderer: SceneRenderer | None, *, actor: PhysicsActor | None = None, speech: bool = False) -> None:
        self.registry = registry
        self.limits = limits
        self.recognition = recognition
        self.renderer = renderer
        self.actor = actor
        self.speech = speech
        self.pending_audio = 0
        self.pending_act = 0
        self._parsed: dict[tuple[str, str], TableObject] = {}

    def model(self, name: str) -> ServedModel:
        """The served model ``name``.

        Raises
        ------
        ApiError
            404 for an unknown model.
        """
        try:
            return self.registry[name]
        except UnknownModelError as exc:
            raise ApiError(404, "unknown_model", str(exc), "model") from None

    def objects(self, served: ServedModel, objects: Sequence[S.ObjectIn], field: str = "objects") -> list[TableObject]:
        """Parse the objects of a request against the model's values.

        Raises
        ------
        ApiError
            422 when there are none, too many, or an unknown value.
        """
        if len(objects) > self.limits.max_objects:
            raise ApiError(422, "too_many_objects",
                           f"{field}: {len(objects)} objects; at most {self.limits.max_objects} fit on the table",
                           field)
        if not objects:
            raise ApiError(422, "no_objects", f"{field}: the table is empty; give at least one object", field)
        schema = served.model.schema_
        out = []
        for i, o in enumerate(objects):
            try:
                if isinstance(o, str):
                    if len(o) > 200:
                        raise ValueError(f"object names are at most 200 characters; got {len(o)}")
                    out.append(self._parse(served, o))
                else:
                    nodes = tuple(served.feature_values)
                    unknown = sorted(set(o) - set(nodes))
                    if unknown:
                        raise UnknownValueError("object feature", unknown[0], nodes)
                    missing = [n for n in nodes if n not in o]
                    if missing:
                        raise ValueError(f"the object does not say its {', '.join(missing)}")
                    for n in nodes:
                        schema[n].encode(o[n])
                    out.append(TableObject.from_mapping(o, nodes))
            except UnknownValueError as exc:
                raise ApiError(422, "unknown_value", f"{field}[{i}]: {exc}", f"{field}[{i}]") from None
            except (ValueError, TypeError) as exc:  # TypeError: a value that is a list or a mapping
                raise ApiError(422, "invalid_object", f"{field}[{i}]: {str(exc)[:300]}", f"{field}[{i}]") from None
        return out

    def _parse(self, served: ServedModel, text: str) -> TableObject:
        """``TableObject.parse`` of a name, remembered per model (only names that parse)."""
        key = (served.name, text)
        obj = self._parsed.get(key)
        if obj is None:
            obj = TableObject.parse(text, served.model.schema_)
            if len(self._parsed) >= _MAX_PARSED_OBJECTS:
                self._parsed.clear()
            self._parsed[key] = obj
        return obj

    def instruction(self, text: str) -> str:
        """Check an instruction's text (non-empty, within the length limit).

        Raises
        ------
        ApiError
            422 otherwise.
        """
        if len(text) > self.limits.max_instruction:
            raise ApiError(422, "instruction_too_long",
                           f"instruction: {len(text)} characters; the limit is {self.limits.max_instruction}",
                           "instruction")
        if not text.strip():
            raise ApiError(422, "empty_instruction", "instruction: the instruction is empty; say what to do, "
                           "e.g. 'grasp the ball'", "instruction")
        return text

    def close(self) -> None:
        """Stop the recognizer workers, and close the renderer and the actor if they can be closed."""
        if self.recognition is not None:
            self.recognition.close()
        for part in (self.renderer, self.actor):
            close = getattr(part, "close", None)
            if close is not None:
                close()


__all__ = ["Service", "speech_available"]
