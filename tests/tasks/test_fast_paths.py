"""The refusal judgement's fast paths give the answers of the computations they replace.

``judge`` keeps p(x) and the table lookups per model and, for a model whose engine
answers from the core joint (the web service's), lets the smoothed twin do so too. On
requests and tables drawn from a seeded generator: in the library's mode the table's
scores are, to the bit, S indexed at each pair with p(x) recomputed for the request (the
computation before); in the service's mode every verdict, reason and chosen pair is the
library's and the scores agree to rounding.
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


def test_the_services_answers_are_the_librarys(model, served, monkeypatch):
    from langboot.tasks import feasibility

    kept = []
    robust = feasibility._robust
    monkeypatch.setattr(feasibility, "_robust", lambda *a: kept.append(robust(*a)) or kept[-1])
    verdicts = set()
    tied = 0
    for objs, text in cases(model, 120, seed=12):
        a, b = follow_instruction(model, objs, text), follow_instruction(served, objs, text)
        ja, jb = a.judgement, b.judgement
        assert (ja.verdict, ja.reason, ja.weakest_word, ja.words, ja.threshold) == \
            (jb.verdict, jb.reason, jb.weakest_word, jb.words, jb.threshold), text
        for x, y in ((ja.score, jb.score), (ja.best_score, jb.best_score)):
            assert x == pytest.approx(y, rel=1e-9, abs=1e-12) or (math.isnan(x) and math.isnan(y)) or x == y
        assert np.allclose(ja.table_scores, jb.table_scores, rtol=1e-9, atol=1e-12) if ja.table_scores else True
        if ja.verdict != "possible" or (ja.best_pair, ja.best_anywhere) == (jb.best_pair, jb.best_anywhere):
            assert (ja.best_pair, ja.best_anywhere) == (jb.best_pair, jb.best_anywhere), text
        else:
            # A possible request's best configuration and pair (in no answer) may be another
            # of those that score the same to within rounding.
            tied += 1
            k, o = jb.best_pair[1], model.schema_["Action"].values.index(jb.best_pair[0])
            assert ja.table_scores[k][o] == pytest.approx(ja.score, rel=1e-9)
        assert [(c.action, c.object_index, c.feasible, c.afforded) for c in a.choices] == \
            [(c.action, c.object_index, c.feasible, c.afforded) for c in b.choices], text
        assert [c.probability for c in a.choices] == pytest.approx([c.probability for c in b.choices], rel=1e-9)
        assert (a.verdict, a.impossible, a.reason) == (b.verdict, b.impossible, b.reason)
        verdicts.add(a.verdict)
    # The generator reaches every verdict, so each branch is compared; most possible
    # requests keep the core joint's answer (the rest, near a tie, the contraction's).
    assert verdicts == {"possible", "impossible here", "impossible", "not understood"}
    assert sum(kept) >= 10 and not all(kept) and tied < sum(kept)
