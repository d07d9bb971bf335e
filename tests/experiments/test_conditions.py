"""The paper's four conditions: one function, one frozen result, the numbers of before the refactor."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from langboot.data.conditions import Topology
from langboot.experiments import ConditionsResult, paper_conditions

GOLDEN = json.loads((Path(__file__).parents[1] / "golden" / "before_refactor.json").read_text())


@pytest.fixture(scope="session")
def conditions(corpus) -> ConditionsResult:
    return paper_conditions(corpus)


def test_table6_is_unchanged(conditions):
    # Recorded from the code before the application layer existed (tests/golden/
    # before_refactor.json, `table6`); printed as 0.9009 0.9434 0.6375 0.8113 /
    # 0.6848 0.7170 0.4496 0.6981. Same code path, so equal to the last bit.
    for c in conditions.scores:
        want = GOLDEN["table6"][c.descriptions][c.topology.value]
        assert (c.soft, c.hard) == (want["soft"], want["hard"]), c
    printed = [round(conditions.get(d, t).__getattribute__(m), 4)
               for t in Topology for d in ("labeled", "recognized") for m in ("soft", "hard")]
    assert printed == [0.9009, 0.9434, 0.6375, 0.8113, 0.6848, 0.7170, 0.4496, 0.6981]


def test_score_setting_reaches_every_network(corpus):
    bdeu = paper_conditions(corpus, structure_score="bdeu")
    assert bdeu.structure_score == "bdeu"
    for c in bdeu.scores:
        want = GOLDEN["table6_bdeu"][c.descriptions][c.topology.value]
        assert (c.soft, c.hard) == (want["soft"], want["hard"]), c
    assert {m.structure_score for m in bdeu.models.values()} == {"bdeu"}


def test_result_is_frozen_with_a_pandas_view(conditions):
    with pytest.raises(dataclasses.FrozenInstanceError):
        conditions.structure_score = "k2"  # type: ignore[misc]
    f = conditions.frame()
    assert list(f.columns) == ["descriptions", "topology", "soft", "hard", "n_arcs"]
    assert len(f) == 4
    wide = conditions.table()
    assert wide.loc["with_affordances", ("labeled", "soft")] == conditions.get("labeled", "with_affordances").soft
    assert list(wide.index) == ["with_affordances", "without_affordances"]
