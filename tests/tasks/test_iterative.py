"""IterativeLearner on N-best lists alone: no transcript is ever given to it.

The lists are generated from a simulated world: every description is heard as its true
bag and three corruptions of it (one or two words dropped or replaced by a random other
word of the vocabulary), in a random order, with random recognizer probabilities. The
learner gets the lists, the robot's affordances with the word columns zeroed, and the
experiment of each description; only the tests look at what was said.
"""

from __future__ import annotations

import numpy as np
import pytest

import langboot
from langboot import IterativeLearner, WordAffordanceModel
from langboot.tasks.context import NBest, affordance_matrix, with_words
from langboot.tasks.iterative import IterationRound

N_EXPERIMENTS = 40


def heard(data: langboot.Dataset, rng: np.random.Generator, *, truth_first: bool = False) -> list[NBest]:
    """Per description, the true bag and three corruptions (shuffled unless ``truth_first``)."""
    words = data.schema.word_names
    out = []
    for row in data.word_matrix.astype(bool):
        true = [w for w, said in zip(words, row, strict=True) if said]
        cands = [tuple(true)]
        for _ in range(3):
            h = list(true)
            for _ in range(rng.integers(1, 3)):
                if rng.random() < 0.5 and len(h) > 1:
                    h.pop(rng.integers(len(h)))
                else:
                    absent = [w for w in words if w not in h]
                    h[rng.integers(len(h))] = absent[rng.integers(len(absent))]
            cands.append(tuple(h))
        p = np.sort(rng.dirichlet(np.full(len(cands), 2.0)))[::-1]
        if not truth_first:
            cands = [cands[i] for i in rng.permutation(len(cands))]
        out.append(NBest.from_hypotheses(list(zip(cands, p, strict=True)), words))
    return out


def bag_errors(nbests: list[NBest], chosen: np.ndarray, truth: np.ndarray) -> int:
    return int(sum((nb.presence[c] != t).sum() for nb, c, t in zip(nbests, chosen, truth, strict=True)))


@pytest.fixture(scope="module")
def world():
    sim = langboot.simulate(N_EXPERIMENTS, seed=3)
    data = langboot.describe(sim.records, 3, seed=3).dataset()
    groups = np.arange(len(data)) % N_EXPERIMENTS  # description-major rows
    record = with_words(data, np.zeros((len(data), len(data.schema.word_names))))  # no transcripts
    return data, record, groups


@pytest.fixture(scope="module")
def nbests(world):
    return heard(world[0], np.random.default_rng(0))


@pytest.fixture(scope="module")
def fitted(world, nbests):
    _, record, groups = world
    rounds: list[IterationRound] = []
    learner = IterativeLearner(rounds=3, lambdas=(0.0, 4.0), folds=3, seed=0)
    assert learner.fit(nbests, record, groups, callback=rounds.append) is learner
    return learner, rounds


def test_it_learns_from_lists_without_transcripts(world, nbests, fitted):
    data, record, _ = world
    learner, _ = fitted
    n = len(nbests)
    assert isinstance(learner.model_, WordAffordanceModel) and learner.model_.n_examples_ == n
    assert learner.model_.schema_ == record.schema
    assert learner.chosen_.shape == (n,)
    assert all(0 <= c < len(nb) for c, nb in zip(learner.chosen_, nbests, strict=True))
    assert [len(w) for w in learner.weights_] == [len(nb) for nb in nbests]
    assert np.allclose([w.sum() for w in learner.weights_], 1.0)
    assert (np.array([np.argmax(w) for w in learner.weights_]) == learner.chosen_).all()
    # transcripts_: the robot's own affordances with the chosen bags as words
    t = learner.transcripts_
    assert (affordance_matrix(t) == affordance_matrix(record)).all()
    chosen_bags = np.stack([nb.presence[c] for nb, c in zip(nbests, learner.chosen_, strict=True)])
    assert (t.word_matrix.astype(bool) == chosen_bags).all()
    assert set(learner.lambda_scores_) == {0.0, 4.0}
    assert learner.lambda_ == max(learner.lambda_scores_, key=learner.lambda_scores_.get)
    assert 1 <= learner.n_rounds_ <= 3
    # Only the test knows the truth: the context repaired the recognizer's first choices.
    truth = data.word_matrix.astype(bool)
    one_best = np.array([int(np.argmax(nb.asr)) for nb in nbests])
    assert learner.lambda_ > 0
    assert bag_errors(nbests, learner.chosen_, truth) < bag_errors(nbests, one_best, truth)


def test_the_callback_sees_every_round(nbests, fitted):
    learner, rounds = fitted
    assert [r.round for r in rounds] == list(range(learner.n_rounds_ + 1))
    first, last = rounds[0], rounds[-1]
    assert first.lam == 0.0 and first.changed == 0
    assert (first.chosen == [int(np.argmax(nb.asr)) for nb in nbests]).all()
    assert all(r.lam == learner.lambda_ for r in rounds[1:])  # no annealing
    for before, now in zip(rounds, rounds[1:], strict=False):
        assert (now.previous == before.chosen).all()
        assert now.changed == int((now.chosen != before.chosen).sum())
    assert last.model is learner.model_ and last.transcripts is learner.transcripts_
    assert (last.chosen == learner.chosen_).all()
    assert learner.converged_ == (last.changed == 0)
    for r in rounds:  # hard: each round learns from the chosen bags
        bags = np.stack([nb.presence[c] for nb, c in zip(nbests, r.chosen, strict=True)])
        assert (r.presence == bags).all() and (r.transcripts.word_matrix == bags).all()
    with pytest.raises(ValueError, match="read-only"):
        last.chosen[0] = 1


def test_same_seed_same_result_and_the_word_columns_are_never_read(world, nbests, fitted):
    data, _, groups = world
    learner, rounds = fitted
    # The same seed, the true transcripts in the word columns, and the experiments under
    # other ids in the same order: the same fit, round for round.
    again: list[IterationRound] = []
    other = IterativeLearner(rounds=3, lambdas=(0.0, 4.0), folds=3, seed=0).fit(
        nbests, data, groups * 7 + 100, callback=again.append)
    assert other.lambda_scores_ == learner.lambda_scores_
    assert (other.chosen_ == learner.chosen_).all()
    assert all((a == b).all() for a, b in zip(other.weights_, learner.weights_, strict=True))
    assert [r.changed for r in again] == [r.changed for r in rounds]
    assert other.model_.structure_.arcs == learner.model_.structure_.arcs


def cpts_equal(a: WordAffordanceModel, b: WordAffordanceModel) -> bool:
    names = a.schema_.names
    return a.structure_.arcs == b.structure_.arcs and all(
        np.array_equal(a.network_.cpt(v), b.network_.cpt(v)) for v in names)


@pytest.mark.parametrize("rounds", [0, 3])
def test_lists_led_by_the_truth_give_the_transcriptions_model(world, rounds):
    data, record, groups = world
    nbests = heard(data, np.random.default_rng(1), truth_first=True)
    # lam = 0 ranks by the recognizer alone, which puts the truth first
    learner = IterativeLearner(rounds=rounds, lam=0.0, folds=3).fit(nbests, record, groups)
    assert cpts_equal(learner.model_, WordAffordanceModel().fit(data))
    assert learner.transcripts_.bags() == data.bags()
    assert learner.n_rounds_ == min(rounds, 1) and learner.converged_ == (rounds > 0)


def test_soft_learns_from_expected_counts(world, nbests):
    _, record, groups = world
    rounds: list[IterationRound] = []
    learner = IterativeLearner(rounds=1, lam=2.0, soft=True, folds=3).fit(nbests, record, groups,
                                                                           callback=rounds.append)
    assert learner.model_.trained_on_confidences_
    last = rounds[-1]
    expected = np.clip(np.stack([w @ nb.presence for w, nb in zip(last.weights, nbests, strict=True)]), 0, 1)
    assert np.allclose(last.presence, expected)
    assert ((last.presence > 0) & (last.presence < 1)).any()  # not a hard choice


def test_one_best_and_context_can_be_given(world, nbests):
    _, record, groups = world
    start = np.zeros(len(nbests), dtype=np.int64)
    rounds: list[IterationRound] = []
    IterativeLearner(rounds=0, lam=1.0).fit(nbests, record, groups, one_best=start, callback=rounds.append)
    assert (rounds[0].chosen == 0).all()
    own = IterativeLearner(rounds=1, lam=2.0, folds=3).fit(nbests, record, groups,
                                                            context=affordance_matrix(record))
    default = IterativeLearner(rounds=1, lam=2.0, folds=3).fit(nbests, record, groups)
    assert (own.chosen_ == default.chosen_).all()


def test_parameters_and_inputs_are_checked(world, nbests):
    _, record, groups = world
    bad = IterativeLearner(rounds=-1)  # the constructor only stores
    with pytest.raises(ValueError, match="the parameter rounds of IterativeLearner must be an int >= 0; got -1"):
        bad.fit(nbests, record, groups)
    with pytest.raises(ValueError, match="context_score of IterativeLearner must be one of"):
        IterativeLearner(context_score="bayes").fit(nbests, record, groups)
    with pytest.raises(ValueError, match="soft of IterativeLearner must be a bool"):
        IterativeLearner(soft="yes").fit(nbests, record, groups)
    learner = IterativeLearner(rounds=0, lam=1.0)
    with pytest.raises(ValueError, match=r"groups of IterativeLearner.fit must have shape \(120,\)"):
        learner.fit(nbests, record, groups[:-1])
    with pytest.raises(ValueError, match="one row per N-best list"):
        learner.fit(nbests[:-1], record, groups[:-1])
    with pytest.raises(ValueError, match="N-best list 0 has 2 word columns"):
        learner.fit([NBest(np.zeros((1, 2), dtype=bool), np.ones(1))] + nbests[1:], record, groups)
    with pytest.raises(ValueError, match=r"one_best\[0\] = 9 is not a candidate of N-best list 0"):
        learner.fit(nbests, record, groups, one_best=np.full(len(nbests), 9))
    with pytest.raises(ValueError, match="affordances of IterativeLearner.fit must be a Dataset"):
        learner.fit(nbests, record.data, groups)


def test_it_is_a_scikit_learn_estimator():
    base = pytest.importorskip("sklearn.base")
    learner = IterativeLearner(rounds=2, soft=True, seed=4)
    copy = base.clone(learner)
    assert copy.get_params() == learner.get_params() and copy is not learner
    assert set(learner.get_params()) == {"alpha", "anneal", "asr_floor", "context_score", "folds", "lam", "lambdas",
                                         "rounds", "seed", "soft", "with_affordances"}
    assert repr(learner) == "IterativeLearner(rounds=2, seed=4, soft=True)"


def test_the_documentation_page_runs_and_prints_what_it_shows():
    """docs/iterative.md: every ``pycon`` block, in order, as one doctest session."""
    import doctest
    import re
    from pathlib import Path

    page = Path(__file__).resolve().parents[2] / "docs" / "iterative.md"
    text = page.read_text(encoding="utf-8")
    blocks = re.findall(r"^```pycon\n(.*?)^```$", text, re.S | re.M)
    assert len(blocks) == 2 and text.count("```pycon") * 2 == text.count("```")
    test = doctest.DocTestParser().get_doctest("\n".join(blocks), {}, "docs/iterative.md", str(page), 0)
    runner = doctest.DocTestRunner()
    failures: list[str] = []
    runner.run(test, out=failures.append)
    assert runner.failures == 0, "".join(failures)
