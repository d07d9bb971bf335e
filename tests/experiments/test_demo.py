"""What the model learned from the simulated world must show, on a fixed seed.

The claims are checked against the world's own rules: a node "carries" a concept when,
under the exact joint distribution of the simulated experiments
(:meth:`WorldRules.joint`), it is not independent of that concept.
"""

import itertools

import numpy as np
import pytest

from langboot.data.lexicon import EFFECT_WORD_CONCEPTS, INFLECTIONS, NON_REFERENTIAL, NOUNS, VERBS
from langboot.experiments.demo import run_demo
from langboot.world import WorldRules, effect_concept
from langboot.world.rules import EFFECT_NODES, EFFECT_VALUES


@pytest.fixture(params=[False, True], ids=["true-symbols", "perception"])
def result(request, demo_results):
    return demo_results(request.param)


def _mutual_information(joint: np.ndarray, names, node: str, indicator: np.ndarray) -> float:
    """MI between ``node`` and a binary function of the full configuration."""
    axis = names.index(node)
    others = tuple(i for i in range(joint.ndim) if i != axis)
    p_x = joint.sum(axis=others)
    p_c1_x = np.array([(np.take(joint, k, axis=axis) * np.take(indicator, k, axis=axis)).sum()
                       for k in range(joint.shape[axis])])
    p_c1 = p_c1_x.sum()
    mi = 0.0
    for px, pc1x in zip(p_x, p_c1_x, strict=True):
        for pcx, pc in ((pc1x, p_c1), (px - pc1x, 1 - p_c1)):
            if pcx > 1e-15:
                mi += pcx * np.log(pcx / (px * pc))
    return mi


def _carriers(indicator_of) -> set[str]:
    rules = WorldRules()
    names, joint = rules.joint()
    values = [("grasp", "tap", "touch"), ("green1", "green2", "yellow", "blue"), ("circle", "box"),
              ("small", "medium", "big")] + [EFFECT_VALUES[n] for n in EFFECT_NODES]
    ind = np.zeros(joint.shape)
    for idx in itertools.product(*(range(k) for k in joint.shape)):
        cfg = {n: values[i][j] for i, (n, j) in enumerate(zip(names, idx, strict=True))}
        ind[idx] = indicator_of(cfg)
    return {n for n in names if _mutual_information(joint, names, n, ind) > 1e-6}


def test_words_without_referent_get_no_parents(result):
    parents = result.models[("labeled", "with_affordances")].structure_.parents
    for w in NON_REFERENTIAL:
        assert parents[w] == (), (w, parents[w])


def test_property_words_attach_to_their_own_node(result):
    parents = result.models[("labeled", "with_affordances")].structure_.parents
    for w in ("green", "yellow", "blue"):
        assert parents[w] == ("Color",), w
    for w in ("small", "big"):
        assert parents[w] == ("Size",), w
    for nouns in NOUNS.values():
        for w in nouns:
            assert parents[w] == ("Shape",), w


def test_action_words_attach_to_nodes_carrying_their_action(result):
    parents = result.models[("labeled", "with_affordances")].structure_.parents
    for action, verbs in VERBS.items():
        carriers = _carriers(lambda cfg, a=action: cfg["Action"] == a)
        assert "Action" in carriers and "Color" not in carriers
        for v in verbs:
            for form in INFLECTIONS[v]:
                assert parents[form], form
                assert set(parents[form]) <= carriers, (form, parents[form], carriers)


def test_effect_words_attach_to_nodes_carrying_their_effect(result):
    parents = result.models[("labeled", "with_affordances")].structure_.parents
    for word, concepts in EFFECT_WORD_CONCEPTS.items():
        carriers = _carriers(lambda cfg, c=concepts: effect_concept(cfg["Action"], cfg["Shape"], cfg) in c)
        assert parents[word], word
        assert set(parents[word]) <= carriers, (word, parents[word], carriers)
        # Colour carries effects only through which objects are on the table (the
        # physics ignores it): the effect words attach to nodes that matter more.
        assert "Color" not in parents[word], word


def test_with_affordances_beats_without(result):
    w, wo = (result.conditions.get("labeled", t) for t in ("with_affordances", "without_affordances"))
    assert w.soft > wo.soft
    assert w.hard >= wo.hard
    # measured at seed 0: 0.864 (true symbols), 0.858 (perception); the exact values are
    # pinned in test_numbers_unchanged. The floor 0.1 below says "learns", not "this seed".
    assert w.soft > 0.75


def test_following_instructions_picks_sensible_actions(result):
    by_text = {e.instruction: e for e in result.examples}
    assert by_text["rises the ball"].action == "grasp" and "ball" in by_text["rises the ball"].object
    assert by_text["rolling"].action == "tap" and "ball" in by_text["rolling"].object
    assert by_text["taps the small green box"].object == "small green2 box"


def test_perception_report_present_only_with_perception(result):
    perceived = result.simulation.descriptors is not None  # run_demo(perception=True) simulates descriptors
    assert (result.cluster_report is not None) == perceived
    if not perceived:
        return
    # measured at seed 0: ARI 1.0 for every node but Size (0.917) and ObjVel (0.982), whose
    # clusters overlap most (log-normal axes and speeds); 0.85 leaves 0.07 below the worst.
    for s in result.cluster_report.scores:
        assert s.ari > 0.85, s


def test_demo_writes_the_authors_layout(tmp_path):
    import json

    from langboot.data import read_corpus
    from langboot.experiments.demo import write_demo_corpus
    from langboot.language.describer import parse_description
    from langboot.world import read_descriptors

    r = run_demo(seed=1, n_experiments=40, n_descriptions=2, perception=True)
    root = write_demo_corpus(r, tmp_path / "data")
    corpus = read_corpus(root)
    assert corpus.labeled_name == "sim_lab"
    assert corpus.labeled == r.datasets["labeled"]
    assert len(corpus.experiments.ids) == 40 and len(corpus.instructions) == len(r.instructions)
    # the experiments file holds what the robot perceived, as the authors' did
    assert corpus.experiments.dataset == r.corpus.experiments.dataset
    labeled_aff = corpus.labeled.columns(corpus.schema.affordance_names)
    assert (labeled_aff[:40] == corpus.experiments.dataset.data).all()
    sentences = (root / "data" / "sentences.txt").read_text().splitlines()
    assert [parse_description(t).bag for t in sentences] == corpus.labeled.bags()
    summary = json.loads((root / "demo.json").read_text())
    assert set(summary["clusters"]) == {"Color", "Shape", "Size", "ObjVel", "ObjHandVel", "HandVel", "Contact"}
    ids, desc = read_descriptors(root / "perception" / "descriptors.txt")
    assert len(ids) == 40 and desc.matrix().shape == (40, 27)


def test_demo_with_a_speech_pipeline_adds_a_recognized_column():
    def fake_speech(labeled, corpus):  # a recognizer that drops every "the"
        data = labeled.data.copy()
        data[:, labeled.schema.index("the")] = 0
        return type(labeled)(labeled.schema, data)

    r = run_demo(seed=2, n_experiments=60, n_descriptions=2, speech=fake_speech)
    assert r.conditions.descriptions == ("labeled", "recognized")
    assert r.corpus.recognized_name == "sim_asr"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seed": -1}, "seed of run_demo must be a non-negative integer"),
        ({"n_experiments": 0}, "n_experiments of run_demo must be a positive integer"),
        ({"n_descriptions": 2.5}, "n_descriptions of run_demo must be a positive integer"),
    ],
)
def test_bad_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        run_demo(**kwargs)


def test_affordances_help_most_where_the_robot_must_infer_the_action(result):
    """Effect-only instructions ("rises the ball") need the affordances to find the action."""
    by_kind = result.accuracy_by_kind()
    effect = by_kind["effect"]
    # measured at seed 0: 0.838 vs 0.492 (true symbols), 0.832 vs 0.488 (perception): the
    # affordances add 0.34; asking for 0.2 keeps the claim ("most") without the seed's digits.
    assert effect["with_affordances"]["soft"] > effect["without_affordances"]["soft"] + 0.2
    # property-only instructions need no inference: measured 1.000 and 0.988
    assert by_kind["property"]["with_affordances"]["soft"] > 0.95
