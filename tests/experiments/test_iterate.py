"""Iterative context rescoring on a small simulated corpus with hand-made N-best lists.

The N-best lists are a fixture: each description of the demo world is heard as its true
bag and four confusions of it, where a word is swapped for another of its own kind
(taps <-> pokes, ball <-> box, ...: the confusions only the context can settle), with
random recognizer posteriors that often put a confusion first. The real speech
pipeline is exercised on a real build in ``test_iterate_speech.py``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from langboot._json import to_jsonable
from langboot.data import read_corpus
from langboot.experiments.iterate import (
    ITERATED_NAME,
    IterateSettings,
    SpokenCorpus,
    derangement,
    experiment_ids,
    impossible_instructions,
    iterate,
    nbest_oracle,
    select_lambda,
    transcript_quality,
    write_iterated,
)
from langboot.tasks.context import NBest

KINDS = (
    ("grasps", "taps", "touches", "pokes", "pushes", "picks"),
    ("green", "yellow", "blue"),
    ("ball", "box", "cube", "sphere", "square"),
    ("small", "big"),
    ("rises", "rolls", "slides", "falls", "moves", "still", "inert"),
)


def confusable(word: str) -> tuple[str, ...]:
    for group in KINDS:
        if word in group:
            return tuple(w for w in group if w != word)
    return ()


@pytest.fixture(scope="module")
def spoken() -> SpokenCorpus:
    from langboot.experiments.demo import run_demo

    demo = run_demo(seed=1, n_experiments=60)
    lab = demo.datasets["labeled"]
    words = lab.schema.word_names
    rng = np.random.default_rng(7)
    refs, hyps, nbs, one = [], [], [], []
    for bag in lab.bags():
        true = tuple(sorted(bag, key=words.index))
        swappable = [j for j, w in enumerate(true) if confusable(w)]
        cands = [true]
        for _ in range(4):
            h = list(true)
            for j in rng.choice(swappable, size=min(2, len(swappable)), replace=False):
                alt = confusable(h[j])
                h[j] = alt[rng.integers(len(alt))]
            cands.append(tuple(h))
        p = rng.dirichlet(np.full(len(cands), 2.0))
        order = np.argsort(-p)
        cands = [cands[i] for i in order]
        refs.append(true)
        hyps.append(tuple(cands))
        one.append(0)
        nbs.append(NBest.from_hypotheses(list(zip(cands, p[order], strict=True)), words))
    return SpokenCorpus(lab, tuple(refs), tuple(hyps), tuple(nbs), np.array(one),
                        experiment_ids(lab, 60), demo.instructions, demo.corpus)


@pytest.fixture(scope="module")
def real(spoken):
    return iterate(spoken, IterateSettings(rounds=3, lam=2.0))


@pytest.fixture(scope="module")
def control(spoken):
    return iterate(spoken, IterateSettings(rounds=3, lam=2.0, control=True))


def test_context_repairs_transcripts_and_the_control_does_not(real, control):
    first = real.first.transcripts.bag_errors
    assert control.first.transcripts.bag_errors == first
    assert real.last.transcripts.bag_errors < 0.7 * first
    # Swaps within a word's kind are invisible to a context of the wrong experiment.
    assert control.last.transcripts.bag_errors > real.last.transcripts.bag_errors
    # Measured: 908 -> 272 (real) and 720 (control: word frequencies alone still help a little).
    assert control.last.transcripts.bag_errors > 2 * real.last.transcripts.bag_errors
    assert real.last.learning.with_affordances["soft"] > control.last.learning.with_affordances["soft"]


def test_ratio_score_takes_the_word_prior_out_of_the_control(spoken, real, control):
    # The joint score's control helps (above) partly because p(W | X') of ANY X' holds the
    # word frequencies; the word prior alone, with no context, repairs transcripts too.
    first = real.first.transcripts.bag_errors
    prior = iterate(spoken, IterateSettings(rounds=3, lam=2.0, context_score="prior"))
    assert prior.last.transcripts.bag_errors < 0.8 * first  # measured 908 -> 592
    # The likelihood ratio p(W | X) / p(W) keeps only the context: its control does not
    # help (measured 908 -> 996), the true context still does (908 -> 668).
    ratio = iterate(spoken, IterateSettings(rounds=3, lam=2.0, context_score="ratio"))
    ratio_control = iterate(spoken, IterateSettings(rounds=3, lam=2.0, context_score="ratio", control=True))
    assert ratio_control.first.transcripts.bag_errors == first
    assert ratio_control.last.transcripts.bag_errors >= first
    assert ratio.last.transcripts.bag_errors < 0.8 * first
    assert ratio_control.last.transcripts.bag_errors > ratio.last.transcripts.bag_errors + 0.2 * first
    assert ratio.last.learning.with_affordances["soft"] > ratio_control.last.learning.with_affordances["soft"]
    assert ratio.settings.context_score == "ratio"
    # The study's goal compares the control with the iteration without context (lam = 0
    # for the ratio score: the N-best's own ranking, here the 1-best itself).
    from langboot.experiments.iterate import IterateStudy

    free = iterate(spoken, IterateSettings(rounds=3, lam=0.0, context_score="ratio"))
    assert free.last.transcripts.bag_errors == first
    g = IterateStudy({"hard": ratio, "hard-control": ratio_control, "hard-asr-only": free}, {}).goals()
    c = g["hard-control-vs-context-free"]
    assert c["score"] == "ratio" and c["context_free_run"] == "hard-asr-only"
    assert c["bag_errors"] == [ratio.last.transcripts.bag_errors, ratio_control.last.transcripts.bag_errors, first]
    assert c["context_fewer_bag_errors"] and not c["control_fewer_bag_errors"]
    assert c["soft"][0] > c["soft"][1]


def test_rounds_are_recorded_from_the_one_best(spoken, real):
    r0 = real.first
    assert r0.round == 0 and r0.lam == 0.0
    assert r0.lock_in.fixed == r0.lock_in.broken == r0.lock_in.changed == 0
    assert r0.transcripts == transcript_quality(spoken, spoken.one_best)
    assert [r.round for r in real.rounds] == list(range(len(real.rounds)))
    assert 2 <= len(real.rounds) <= 4
    if real.converged:
        assert real.last.lock_in.changed == 0
    # the bag errors split into what was fixed and what was broken
    wrong0 = sum(1 for nb, c, t in zip(spoken.nbests, spoken.one_best, spoken.labeled.word_matrix, strict=True)
                 if (nb.presence[c] != t.astype(bool)).any())
    wrong_last = round((1 - real.last.transcripts.bag_exact) * len(spoken))
    assert wrong_last == wrong0 - real.last.lock_in.fixed + real.last.lock_in.broken
    assert real.reference.refusals.n == len(impossible_instructions())


def test_refusal_gaps_name_the_wrong_transcripts(real):
    # Measured here: the transcriptions' model refuses 5, the iterated one 3; the 2 it
    # answers are explained by words heard where they were never said.
    ref, last = set(real.reference.refusals.refused_texts), set(real.last.refusals.refused_texts)
    assert {g.text for g in real.refusal_gaps} == ref - last
    assert real.refusal_gaps
    for g in real.refusal_gaps:
        assert g.configurations >= 1
        # A cell that is 0 from the true descriptions and > 0 from the transcripts needs
        # a transcript with the word where it was not said, or another parent set.
        assert any(w["false"] > 0 or set(w["parents"]) != set(w["reference_parents"]) for w in g.words.values())
    assert to_jsonable(real)["refusal_gaps"][0]["text"] == real.refusal_gaps[0].text


def test_the_nbest_oracle_is_the_ceiling_of_rescoring(spoken, real):
    # Every list of the fixture holds the true bag: the oracle finds it, and what it
    # learns is exactly the transcriptions' model.
    truth = spoken.labeled.word_matrix.astype(bool)
    chosen = nbest_oracle(spoken)
    assert all((nb.presence[c] == t).all() for nb, c, t in zip(spoken.nbests, chosen, truth, strict=True))
    orc = real.oracle
    assert orc.transcripts.bag_errors == 0 and orc.transcripts.bag_exact == 1.0
    assert orc.refusals == real.reference.refusals and orc.learning == real.reference.learning
    assert orc.structure_differences == {} and orc.n_arcs == real.reference.n_arcs
    frame = real.rounds_frame()
    assert list(frame["round"])[-2:] == ["N-best oracle", "transcriptions"]
    assert to_jsonable(real)["oracle"]["transcripts"]["bag_errors"] == 0
    # Without the true bag in the lists, the oracle still has the fewest errors any choice has.
    from dataclasses import replace

    from langboot.tasks.context import NBest

    nbs, hyps = [], []
    for nb, h, t in zip(spoken.nbests, spoken.hypotheses, truth, strict=True):
        keep = ~(nb.presence == t).all(axis=1)
        nbs.append(NBest(nb.presence[keep], nb.asr[keep]))
        hyps.append(tuple(x for x, k in zip(h, keep, strict=True) if k))
    hard = replace(spoken, nbests=tuple(nbs), hypotheses=tuple(hyps), one_best=np.zeros(len(nbs), dtype=np.int64))
    res = iterate(hard, IterateSettings(rounds=2, lam=2.0))
    best = res.oracle.transcripts.bag_errors
    assert 0 < best <= min(r.transcripts.bag_errors for r in res.rounds)
    per_utterance = [int((nb.presence != t).sum(axis=1).min()) for nb, t in zip(nbs, truth, strict=True)]
    assert best == sum(per_utterance)
    from langboot.experiments.iterate import IterateStudy

    g = IterateStudy({"hard": res}, {}).goals()["hard"]
    assert g["oracle_bag_errors"] == best
    assert g["oracle_refuses_as_well"] == (res.oracle.refusals.refused >= res.reference.refusals.refused)


def test_soft_weights_are_expected_counts(spoken):
    res = iterate(spoken, IterateSettings(rounds=1, lam=2.0, soft=True))
    assert len(res.rounds) == 2
    for w in res.weights:
        assert w.sum() == pytest.approx(1.0)
    exp = res.last.transcripts.expected_bag_errors
    assert 0 < exp and exp != res.last.transcripts.bag_errors


def test_in_sample_rescoring_trusts_its_own_errors_more(spoken, real):
    ins = iterate(spoken, IterateSettings(rounds=3, lam=2.0, folds=1))
    assert ins.last.lock_in.wrong_weight >= real.last.lock_in.wrong_weight


def test_lambda_is_chosen_on_training_experiments(spoken):
    lam, scores = select_lambda(spoken, IterateSettings(lambdas=(0.0, 1.0, 4.0)))
    assert set(scores) == {0.0, 1.0, 4.0}
    assert lam == max(scores, key=scores.get)
    # the context predicts held-out evidence better than the 1-best bags alone
    assert scores[1.0] > scores[0.0]


def test_derangement_has_no_fixed_point():
    p = derangement(10, np.random.default_rng(0))
    assert sorted(p.tolist()) == list(range(10)) and not (p == np.arange(10)).any()
    with pytest.raises(ValueError, match="at least 2 experiments"):
        derangement(1, np.random.default_rng(0))


def test_settings_are_checked():
    with pytest.raises(ValueError, match="context_score of IterateSettings must be one of"):
        IterateSettings(context_score="bayes")
    with pytest.raises(ValueError, match="asr_floor of IterateSettings must be in"):
        IterateSettings(asr_floor=2.0)
    with pytest.raises(ValueError, match="rounds of IterateSettings"):
        IterateSettings(rounds=-1)
    assert IterateSettings(anneal=4).lam_at(2.0, 1) == pytest.approx(0.5)


def test_written_corpus_works_with_data(spoken, real, tmp_path):
    out = write_iterated(real, spoken, tmp_path / "it")
    corpus = read_corpus(out)
    assert corpus.recognized_name == ITERATED_NAME
    assert corpus.recognized.bags() == real.dataset.bags()
    assert corpus.labeled.bags() == spoken.labeled.bags()
    rounds = json.loads((out / "iterate" / "result.json").read_text())["rounds"]
    assert len(rounds) == len(real.rounds)
    lines = (out / "iterate" / "weights.jsonl").read_text().splitlines()
    assert len(lines) == len(spoken)


def test_study_tables_goals_and_report_round_trip(real, control, tmp_path):
    from langboot.experiments.iterate import IterateStudy, SeedSummary, read_iterate_report

    study = IterateStudy({"hard": real, "hard-control": control},
                         {"hard": SeedSummary((0, 1), {"bag_errors": (10.0, 14.0), "lam": (2.0, 2.0),
                                                       "word_accuracy": (0.9, 0.8), "rounds": (3.0, 3.0)})},
                         impossible_corpus={"hard": real})
    goals = study.goals()
    g = goals["hard"]
    # The oracle (here the true bag, in every list) refuses what the transcriptions refuse.
    assert g["oracle_bag_errors"] == 0 and g["oracle_refuses_as_well"]
    demo = goals["demo-world-hard"]
    assert demo["oracle_refused"] == real.reference.refusals.refused and demo["oracle_bag_errors"] == 0
    assert g["bag_errors"] == [real.first.transcripts.bag_errors, real.last.transcripts.bag_errors]
    assert g["bag_error_reduction"] == pytest.approx(1 - g["bag_errors"][1] / g["bag_errors"][0])
    s0, s1, sr = g["soft"]
    assert g["soft_gap_recovered"] == pytest.approx((s1 - s0) / (sr - s0))
    assert goals["hard-control"]["bag_errors"][1] > g["bag_errors"][1]
    assert study.seeds["hard"].std("bag_errors") == pytest.approx(np.std([10, 14], ddof=1))
    path = tmp_path / "study.json"
    path.write_text(json.dumps(to_jsonable(study)))
    rep = read_iterate_report(path)
    assert rep.goals == json.loads(json.dumps(goals))
    assert list(rep.tables["rounds_hard"]["round"])[0] == "1-best"
    assert list(rep.tables["rounds_hard"]["round"])[-1] == "transcriptions"
    assert len(rep.tables["runs"]) == 3 + 3  # and the demo world: 1-best, iterated, transcriptions
    with pytest.raises(Exception, match="not a study"):
        path.write_text("{}")
        read_iterate_report(path)
