"""The exploration loop in the physics world, its learning curve and ``langboot explore`` (camera off, tiny runs)."""

from __future__ import annotations

import json
import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: headless rendering
pytest.importorskip("mujoco")

from langboot.experiments.explore import (  # noqa: E402
    ExploreSettings,
    curve_points,
    effect_error,
    explore_physics,
    measured_concepts,
    run_curve,
)
from langboot.tasks.explore import EFFECT_NODE, AffordanceBelief  # noqa: E402
from tests.helpers import cli_json, run_cli  # noqa: E402

OBJECTS = ("small yellow ball", "big blue box", "medium green2 box")
TINY = dict(n_experiments=6, n_initial=3, objects=OBJECTS)


@pytest.fixture(scope="module")
def runs():
    return {s: explore_physics(ExploreSettings(seed=4, strategy=s, **TINY)) for s in ("info", "random")}


def test_the_loop_is_deterministic_given_the_seed(runs):
    again = explore_physics(ExploreSettings(seed=4, strategy="info", **TINY))
    assert again.trials == runs["info"].trials and again.events == runs["info"].events
    assert again.scores == runs["info"].scores
    assert len(again) == 6 and again.chosen_by == ("initial",) * 3 + ("info",) * 3


def test_strategies_share_the_initial_experiments_and_outcomes(runs):
    a, b = runs["info"], runs["random"]
    assert a.trials[:3] == b.trials[:3] and a.records[:3] == b.records[:3]
    assert all(str(t.object) in {"yellow small circle", "blue big box", "green2 medium box"} for t in a.trials)


def test_info_chooses_the_best_scored_trial(runs):
    from langboot.experiments.physics import ACTIONS
    from langboot.tasks.explore import trials
    from langboot.tasks.objects import TableObject

    run = runs["info"]
    cands = trials([TableObject.from_mapping(o.features()) for o in run.settings.kinds()], ACTIONS)
    for i in range(3, 6):
        belief = AffordanceBelief.fit(run.records[:i], estimator=run.settings.estimator())
        s = belief.scores(cands, "info")
        assert run.scores[i] == pytest.approx(float(s.max()), rel=1e-12)
        assert run.n_tied[i] == int((s >= s.max() * (1 - 1e-9)).sum())
        assert run.records[i][EFFECT_NODE] in ("still", "rises", "falls", "rolls", "slides")


def test_the_run_converts_to_physics_experiments(runs):
    pe = runs["random"].physics_experiments()
    assert len(pe) == 6 and pe.descriptors is None and pe.settings.camera is False
    assert pe.truth[0].keys() == {"Action", "Color", "Shape", "Size", "ObjVel", "ObjHandVel", "HandVel", "Contact"}
    assert pe.concepts == runs["random"].concepts


def test_effect_error_is_zero_against_its_own_predictions_and_one_minus_p_against_a_certainty(runs):
    belief = AffordanceBelief.fit(runs["random"].records)
    measured = measured_concepts()
    assert len(measured) == 18
    own = effect_error(belief, measured)["predicted"]
    mirror = {tuple(k.split("/")): v for k, v in own.items()}
    assert effect_error(belief, mirror)["mean_tv"] == pytest.approx(0.0, abs=1e-12)
    sure = {k: {"still": 1.0} for k in mirror}
    e = effect_error(belief, sure)
    assert e["mean_tv"] == pytest.approx(sum(1 - p["still"] for p in own.values()) / 18)


def test_curve_points_and_the_curve_rows(runs):
    assert curve_points(150, 10, 6) == list(range(10, 151, 10))
    assert curve_points(25, 10, 12) == [20, 25]
    rows = run_curve(runs["info"], [3, 6])
    assert [r["n"] for r in rows] == [3, 6] and all(0 <= r["mean_tv"] <= 1 for r in rows)
    assert rows[-1]["falls_seen"] == sum(e == "drop" for e in runs["info"].events)


def test_settings_reject_bad_values():
    with pytest.raises(ValueError, match="strategy of ExploreSettings must be one of info, entropy, random"):
        ExploreSettings(strategy="greedy")
    with pytest.raises(ValueError, match="n_initial of ExploreSettings must be >= 1 for a model-based strategy"):
        ExploreSettings(n_initial=0)
    with pytest.raises(ValueError, match="structure_score of ExploreSettings must be one of"):
        ExploreSettings(structure_score="aic")


def test_cli_explore_writes_the_authors_layout(tmp_path):
    out = tmp_path / "explored"
    doc = cli_json("explore", "--experiments", 4, "--initial", 2, "--every", 2, "--seed", 1, "-o", out)
    assert [e["chosen_by"] for e in doc["experiments"]] == ["initial", "initial", "info", "info"]
    assert [r["n"] for r in doc["curve"]] == [2, 4]
    assert len((out / "config" / "affdata.txt").read_text().splitlines()) == 5
    saved = json.loads((out / "physics" / "explore.json").read_text())
    assert saved["experiments"] == doc["experiments"]
    assert len(json.loads((out / "physics" / "outcomes.json").read_text())["events"]) == 4
    r = run_cli("explore", "--experiments", 3, "--initial", 2, "--strategy", "random")
    assert r.exit_code == 0, r.output
    assert "What the robot chose (random, seed 0)" in r.stdout


def test_cli_explore_curve_and_bad_strategy():
    doc = cli_json("explore", "--curve", "--experiments", 3, "--initial", 2, "--every", 3, "--seeds", "0",
                   "--strategies", "info,random", "--random-also", "bic")
    groups = {(r["strategy"], r["structure_score"]) for r in doc["summary"]}
    assert groups == {("info", "bdeu"), ("random", "bdeu"), ("random", "bic")}
    # Same seed: both strategies start from the same two experiments.
    a, b = (next(c for c in doc["choices"] if c["strategy"] == s) for s in ("info", "random"))
    assert sum(a["cells"].values()) == sum(b["cells"].values()) == 3
    r = run_cli("explore", "--strategy", "greedy")
    assert r.exit_code == 2 and "greedy" in r.output
