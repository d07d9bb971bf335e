"""One result convention: no result dataclass writes its own ``to_dict``; ``to_jsonable``
of each result type is strict JSON and keeps the keys the outputs have always had."""

from __future__ import annotations

import ast
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

import langboot
from langboot._json import to_jsonable

SRC = Path(langboot.__file__).parent

#: Dataclasses that keep a paired ``to_dict``/``from_dict``: they are pieces of versioned
#: file formats, and the writer stays beside the reader that checks what it reads.
FILE_FORMATS = {
    "bn/model.py:WordAffordanceModel": "the model file (format_version; written and checked beside from_dict)",
    "bn/network.py:BayesNet": "the model file's network block (schema, structure, CPTs)",
    "bn/structure.py:Structure": "the model file's parent sets",
    "bn/priors.py:Prior": "the model file's prior settings",
    "bn/refusal.py:RefusalCalibration": "the model file's refusal block (checked against the network)",
    "data/schema.py:Schema": "the model file's schema block",
    "experiments/physics.py:PhysicsExperiments": "the physics cache (its own format_version)",
}


def _is_dataclass(node: ast.ClassDef) -> bool:
    for d in node.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        if (isinstance(target, ast.Name) and target.id == "dataclass") or (
                isinstance(target, ast.Attribute) and target.attr == "dataclass"):
            return True
    return False


def _classes_with_to_dict() -> set[str]:
    found = set()
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ClassDef):
                methods = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
                if "to_dict" in methods and (_is_dataclass(node) or "from_dict" in methods):
                    found.add(f"{path.relative_to(SRC).as_posix()}:{node.name}")
    return found


def test_no_result_dataclass_defines_to_dict():
    found = _classes_with_to_dict()
    assert found - FILE_FORMATS.keys() == set(), "use langboot._json.to_jsonable and field metadata instead"
    assert FILE_FORMATS.keys() - found == set(), "the allowlist names a class that no longer has to_dict"


def test_the_walk_finds_a_to_dict():
    """The scan sees a dataclass's to_dict (else the test above could not fail)."""
    tree = ast.parse("@dataclass(frozen=True)\nclass R:\n    def to_dict(self):\n        return {}\n")
    (cls,) = [n for n in ast.walk(tree) if isinstance(n, ast.ClassDef)]
    assert _is_dataclass(cls)


@dataclass(frozen=True)
class _Result:
    __json_properties__ = ("double", ("twice", "double"), "half")

    name: str
    probability: float = field(metadata={"json": "p"})
    cache: dict = field(default_factory=dict, metadata={"json": False})
    pairs: tuple[tuple[str, int], ...] = field(default=(), metadata={"json_value": dict})
    note: str | None = field(default=None, metadata={"json_omit_none": True})

    @property
    def double(self) -> float:
        return 2 * self.probability

    def half(self) -> float:
        return self.probability / 2


def test_metadata_renames_excludes_converts_and_omits():
    assert to_jsonable(_Result("a", 0.5, {"x": 1}, (("k", 1),))) == {
        "name": "a", "p": 0.5, "pairs": {"k": 1}, "double": 1.0, "twice": 1.0, "half": 0.25}
    assert to_jsonable(_Result("a", float("nan"), note="n"))["note"] == "n"
    assert to_jsonable(_Result("a", float("nan")))["p"] is None  # strict JSON


def test_a_bad_json_property_entry_is_named():
    @dataclass
    class Bad:
        __json_properties__ = (("a", "b", "c"),)
        x: int = 0

    with pytest.raises(TypeError, match=r"Bad.__json_properties__: \('a', 'b', 'c'\)"):
        to_jsonable(Bad())


# -- every result type, built for real -------------------------------------------------


@pytest.fixture(scope="module")
def world_model(simulation, descriptions):
    from langboot.bn import WordAffordanceModel
    from langboot.data import Schema

    data = descriptions.dataset(Schema.paper(), simulation.records)
    return WordAffordanceModel().fit(data).calibrate_refusal(data)


TABLE = ["green1 big circle", "yellow medium circle", "green2 small box"]


def _results(model) -> dict[str, object]:
    from langboot.data.lexicon import PAPER_VOCABULARY
    from langboot.data.reading import read_words
    from langboot.experiments.act import ActResult, Attempt
    from langboot.experiments.demo import FollowExample
    from langboot.experiments.explore import ExploredExperiment
    from langboot.experiments.gym_agents import AgentScore, GymScores
    from langboot.experiments.paper import compare_figure
    from langboot.experiments.perception_agreement import METHODS, AgreementRow, AgreementTable
    from langboot.perception.clustering import ClusterReport, ClusterScore
    from langboot.service.limits import ServiceLimits
    from langboot.speech.corpus import BuildSettings, PassSummary, Utterance
    from langboot.speech.recognizer import Recognition
    from langboot.tasks import follow_instruction, name_effect, rescore
    from langboot.world.physics.objects import PhysicalObject

    ball, box = PhysicalObject("yellow", "circle", "small"), PhysicalObject("blue", "box", "big")
    attempt = Attempt("tap", ball, 0, 0.3, "rolls", "rolls", "roll", (("Vel", "fast"),), None, (("force", 1.5),))
    rec = Recognition(("tap", "ball"), [(("tap", "ball"), 0.75), (("tap",), 0.25)], {"tap": 0.9}, 1.5)
    rng = np.random.default_rng(0)
    scores = tuple(AgentScore(a, rng.random((3, 2)), rng.random((3, 2)) > 0.5, 1) for a in ("random", "model"))
    return {
        "instruction": follow_instruction(model, TABLE, "tap the ball"),
        "refused instruction": follow_instruction(model, TABLE, "flibber the wug"),
        "rescore": rescore(model, TABLE, [("tapping small sliding", 0.1), ("box rolls", 0.07)]),
        "naming": name_effect(model, {"Action": "tap", "Shape": "circle"}),
        "reading": read_words("make it roll plase", PAPER_VOCABULARY),
        "recognition": rec,
        "utterance": Utterance(0, "en-us", "tap the ball", rec, "key"),
        "pass": PassSummary(1, 2.5, 3, 4, 0.9, {"en-us": "mllr"}, 7),
        "build settings": BuildSettings(),
        "clusters": ClusterReport((ClusterScore("Color", 4, 5, 0.5, 0.9),)),
        "limits": ServiceLimits(),
        "figure": compare_figure("table6.labeled.with_affordances.soft", 0.9),
        "gym": GymScores(scores, (0, 5, 9), 1, 3, 2),
        "agreement": AgreementTable((AgreementRow("tap", "roll", 4, dict.fromkeys(METHODS, 2)),)),
        "act": ActResult("tap the ball", (ball, box), False, "tap", ball, 0.3, frozenset({"rolls"}),
                         "rolls", "rolls", "roll", attempts=(attempt,)),
        "follow example": FollowExample("tap the ball", "tap", "yellow small circle", 0.3, False, ()),
        "explored": ExploredExperiment("1", "tap", "yellow small circle", "random", None, 0, "roll", "rolls"),
    }


#: Keys each result's JSON has always had (the CLI's --json, the service, the report's files).
KEYS = {
    "instruction": {"words", "out_of_vocabulary", "mapped", "ignored", "suggestions", "refusal", "verdict",
                    "reason", "impossible", "exact_zero", "inconsistent", "evidence_probability", "score",
                    "threshold", "choices"},
    "rescore": {"hypotheses", "best", "best_by_score"},
    "recognition": {"words", "nbest", "confidences", "duration"},
    "utterance": {"index", "voice", "text", "key", "words", "nbest", "confidences", "duration"},
    "pass": {"pass", "seconds", "computed", "cached", "word_accuracy", "mllr", "utterances"},
    "clusters": {"Color"},
    "gym": {"env", "seeds", "episodes_per_seed", "n_objects", "n_requests", "agents", "difference", "per_seed"},
    "agreement": {"rows", "n", "share"},
    "act": {"instruction", "table", "refused", "action", "object", "probability", "requested", "perceived_effect",
            "true_effect", "event", "achieved", "perceived_achieved", "ranking", "mapped", "ignored",
            "suggestions", "refusal", "verdict", "reason", "attempts"},
    "follow example": {"instruction", "action", "object", "p", "impossible", "verdict", "reason"},
}


def test_each_result_round_trips_through_strict_json(world_model):
    for name, result in _results(world_model).items():
        data = to_jsonable(result)
        assert json.loads(json.dumps(data, allow_nan=False)) == data, name
        if name in KEYS:
            assert set(data) == KEYS[name], name


def test_the_json_keeps_the_published_keys_and_values(world_model):
    r = _results(world_model)
    ins = to_jsonable(r["instruction"])
    first = r["instruction"].choices[0]
    assert ins["choices"][0] == {"action": first.action, "object": str(first.object),
                                 "object_index": first.object_index, "p": first.probability,
                                 "feasible": first.feasible, "afforded": first.afforded}
    assert ins["verdict"] == r["instruction"].verdict and ins["impossible"] == r["instruction"].impossible
    refused = to_jsonable(r["refused instruction"])
    assert refused["reason"] == refused["refusal"] is not None and refused["choices"] == []
    res = r["rescore"]
    hyp = to_jsonable(res)["hypotheses"][0]
    assert hyp["words"] == "tapping small sliding" and hyp["asr_p"] == 0.1
    assert hyp["per_object"] == [{"object": str(o), "p": p}
                                 for o, p in zip(res.objects, res.hypotheses[0].per_object, strict=True)]
    assert set(hyp) == {"words", "asr_p", "out_of_vocabulary", "per_object", "score", "verdict"}
    assert to_jsonable(r["recognition"])["nbest"] == [{"words": ["tap", "ball"], "prob": 0.75},
                                                      {"words": ["tap"], "prob": 0.25}]
    assert to_jsonable(r["clusters"]) == {"Color": {"n_true": 4, "n_found": 5, "ari": 0.5, "agreement": 0.9}}
    act = to_jsonable(r["act"])
    assert act["table"] == ["small yellow ball", "big blue box"] and act["achieved"] is True
    assert act["attempts"][0]["readings"] == {"Vel": "fast"} and act["attempts"][0]["params"] == {"force": 1.5}
    gym = r["gym"]
    assert to_jsonable(gym)["difference"] == {"mean": gym.difference()[0], "ci95": gym.difference()[1]}
    assert to_jsonable(gym)["agents"][0]["mean_reward"] == gym.scores[0].mean


def test_a_recognition_reads_back_from_its_json():
    from langboot.speech.recognizer import Recognition

    for rec in (Recognition(("a",), [(("a",), 1.0)], None, 2.0, "too long"), Recognition(("a", "b"))):
        assert Recognition.from_dict(json.loads(json.dumps(to_jsonable(rec)))) == rec
