"""The instruct endpoint's answer, written directly, is the one JSON of an instruction's answer.

``instruct_response`` builds its fields from the result without the generic
:func:`langboot._json.to_jsonable` (which converted every field of every choice); on
tables and instructions drawn from a seeded generator its answer equals the one built
from ``to_jsonable(result)``, as the endpoint built it before, and validates against the
response model.
"""

from __future__ import annotations

import numpy as np

from langboot._json import to_jsonable
from langboot.data.lexicon import WORD_FORMS
from langboot.tasks import TableObject, follow_instruction


def from_to_jsonable(model: str, text: str, objects, result) -> dict:
    """The endpoint's answer as it was built before: from ``to_jsonable(result)``."""
    from langboot.service.routes.instructions import reason

    d = to_jsonable(result)
    choices = [{"rank": k + 1, **{key: c[key] for key in ("action", "object", "object_index", "p")}}
               for k, c in enumerate(d["choices"])]
    shared = ("words", "out_of_vocabulary", "mapped", "ignored", "suggestions", "refusal", "verdict", "impossible")
    return {
        "model": model, "instruction": text, **{key: d[key] for key in shared},
        "reason": reason(result), "evidence_probability": d["evidence_probability"],
        "objects": [{"name": str(o), "features": dict(o.features)} for o in objects],
        "choices": choices, "best": None if result.best is None else choices[result.choices.index(result.best)],
    }


def test_the_direct_answer_is_the_to_jsonable_one(registry):
    from langboot.service import schemas as S
    from langboot.service.routes.instructions import instruct_response

    rng = np.random.default_rng(5)
    for served in registry.values():
        model = served.model
        schema = model.schema_
        pool = list(model.vocabulary) * 2 + sorted(WORD_FORMS)[:80] + ["please", "grab", "xq"]
        verdicts = set()
        for _ in range(80):
            objs = [TableObject(tuple((f, str(rng.choice(schema[f].values))) for f in ("Color", "Shape", "Size")))
                    for _ in range(int(rng.integers(1, 7)))]
            text = " ".join(str(rng.choice(pool)) for _ in range(int(rng.integers(1, 6))))
            result = follow_instruction(model, objs, text)
            got = instruct_response(served.name, text, objs, result)
            assert got == from_to_jsonable(served.name, text, objs, result), text
            assert S.InstructResponse.model_validate(got).model_dump(mode="json") == got
            verdicts.add(got["verdict"])
        assert len(verdicts) >= 3
