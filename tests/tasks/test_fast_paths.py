"""The refusal judgement's precomputed tables give the answers of the computations they replace.

``judge`` keeps p(x), the per-word maxima, the feature codes and the affordance scores
per model, and reads the table's scores from flat lists. On requests and tables drawn
from a seeded generator, the table's scores are, to the bit, S indexed at each pair with
p(x) recomputed for the request (the computation before), and a model that answers
eq. 2 from the core joint (the web service's) gets the library's judgements to the bit.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from langboot.bn import WordAffordanceModel
from langboot.bn.refusal import config_log_likelihoods, content_words
from langboot.data import Schema
from langboot.data.lexicon import WORD_FORMS
from langboot.tasks import TableObject, follow_instruction
from langboot.tasks.feasibility import _likelihoods, judge


@pytest.fixture(scope="module")
def model(simulation, descriptions):
    data = descriptions.dataset(Schema.paper(), simulation.records)
    return WordAffordanceModel().fit(data).calibrate_refusal(data)


@pytest.fixture(scope="module")
def served(model):
    """The same model answering from the core joint, as the web service's models do."""
    twin = copy.deepcopy(model)
    twin.engine.core_joint = True
    return twin


def cases(model, n: int, seed: int) -> list[tuple[list[TableObject], str]]:
    """Random tables (1-6 objects) and requests (vocabulary words, lexicon forms, unknown tokens)."""
    rng = np.random.default_rng(seed)
    schema = model.schema_
    forms = sorted(f for f in WORD_FORMS if f not in model.vocabulary)
    pool = list(model.vocabulary) * 2 + forms + ["please", "xq", "thing"]
    out = []
    for _ in range(n):
        objs = [TableObject(tuple((f, str(rng.choice(schema[f].values))) for f in ("Color", "Shape", "Size")))
                for _ in range(int(rng.integers(1, 7)))]
        words = [str(rng.choice(pool)) for _ in range(int(rng.integers(1, 6)))]
        out.append((objs, " ".join(words)))
    return out


def test_the_table_scores_are_S_indexed_at_each_pair_to_the_bit(model):
    twin, wl, _ = _likelihoods(model)
    schema = model.schema_
    n_actions = schema["Action"].cardinality
    checked = 0
    for objs, text in cases(model, 80, seed=11):
        ev = model.words(text)
        if ev.groups:
            continue
        j = judge(model, ev.words, objs)
        cw = content_words(ev.words)
        if not cw:
            continue
        # Before: p(x) recomputed for the request, S indexed pair by pair.
        norm = sum(float(wl.best[wl.index(w)]) for w in cw)
        L = config_log_likelihoods(twin, [cw])[0]
        S = L - norm if math.isfinite(norm) else np.full(L.shape, -np.inf)
        if not math.isfinite(norm):
            assert j.score == -math.inf
            continue
        want = tuple(tuple(float(S[(a,) + tuple(schema.encode(n, o.value(n)) for n in ("Color", "Shape", "Size"))])
                           for a in range(n_actions)) for o in objs)
        assert j.table_scores == want
        rows = [(v, -k, -a, k) for k, row in enumerate(want) for a, v in enumerate(row)]
        top = max(rows)
        assert j.score == top[0] and j.best_pair == (schema["Action"].values[-top[2]], top[3])
        assert j.best_score == float(S.max())
        checked += 1
    assert checked >= 30


def test_the_services_judgements_are_the_librarys_to_the_bit(model, served):
    """A model answering eq. 2 from the core joint (the web service's) is judged by the
    same smoothed twin, by the contraction: every field of every judgement is equal."""
    verdicts = set()
    for objs, text in cases(model, 120, seed=12):
        a, b = follow_instruction(model, objs, text), follow_instruction(served, objs, text)
        assert dataclasses_equal_but_nan(a.judgement, b.judgement), text
        assert [(c.action, c.object_index, c.feasible, c.afforded) for c in a.choices] == \
            [(c.action, c.object_index, c.feasible, c.afforded) for c in b.choices], text
        assert [c.probability for c in a.choices] == pytest.approx([c.probability for c in b.choices], rel=1e-9)
        assert (a.verdict, a.impossible, a.reason) == (b.verdict, b.impossible, b.reason)
        verdicts.add(a.verdict)
    # The generator reaches every verdict, so each branch is compared.
    assert verdicts == {"possible", "impossible here", "impossible", "not understood"}


def dataclasses_equal_but_nan(x, y) -> bool:
    """Equal field by field, NaN equal to NaN (a request with nothing to judge scores NaN)."""
    import dataclasses

    for f in dataclasses.fields(x):
        u, v = getattr(x, f.name), getattr(y, f.name)
        if not (u == v or (isinstance(u, float) and math.isnan(u) and math.isnan(v))):
            return False
    return True
