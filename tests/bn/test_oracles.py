"""langboot against independent oracles: pgmpy, pyAgrum and a slow K2 written here.

What is checked, and how each oracle is kept from its known pitfalls (METHOD §10):

* **Posteriors, pgmpy.** The BIF export (``langboot.bn.bif``) of the network learned
  on the authors' labeled (and recognized) descriptions is read by
  ``pgmpy.readwrite.BIFReader``; ``check_model()`` must pass, and pgmpy's stock exact
  ``VariableElimination`` must give the posteriors over (Action, Color, Shape, Size) of
  the 53 instructions that ``evaluate(...).posteriors`` gives, to 1e-9, with the
  evidence the export documents (``bif_evidence``: every constraint node ``seen_X`` =
  ``seen``). The all-zero rows of maximum-likelihood word CPTs (unseen parent
  configurations, METHOD §4) are written as those constraint nodes: the exported
  network is a proper Bayesian network, so pgmpy's pruning of unobserved leaves (words
  not said) is exact there. The CPTs pgmpy read are checked against langboot's (the
  constrained node's CPT times the constraint's ``seen`` column is langboot's CPT,
  exactly). A control test shows that without the documented evidence the numbers
  differ. Impossible evidence (probability 0) comes out of pgmpy as 0/0 = NaN; langboot
  reports it as an all-zero posterior with ``impossible`` set: both are checked.
* **Posteriors, pyAgrum.** Exact ``LazyPropagation``, one thread (the default of 2
  stalls on this machine). (a) The network built in pyAgrum from langboot's own arrays
  (all-zero rows kept), with barren-node pruning off and every tensor kept
  (``setFindBarrenNodesType(0)``, ``setRelevantTensorsFinderType(0)``: pruning would
  drop words with zero rows, which is not exact there): posteriors to 1e-9. (b) The BIF
  export through ``pyagrum.loadBN``, default pruning, documented evidence: same
  variables, labels and arcs; but pyAgrum 3.3.1's file readers (BIF, and also BIFXML,
  .net, .dsl) parse probabilities in single precision (relative errors ~6e-8 although
  the file has 17 significant digits), so through the file the posteriors agree to
  single precision (1e-6); with the loaded network's CPTs refilled with the file's
  numbers in double precision (as pgmpy parsed them), to 1e-9. pyAgrum raises
  ``IncompatibleEvidence`` on evidence of probability 0; that must be exactly where
  langboot says impossible.
* **K2/BIC structure.** A deliberately slow, straightforward K2 with the BIC score
  written below from METHOD §3 alone (plain loops and dict counting on the rows read
  from the authors' files with ``csv``), on the labeled and recognized data, with
  affordances and for the baseline without. It must give the same parents and, for
  every node, the same sequence of accepted parents with the same scores (1e-9).
* **Scores.** A known-answer test of langboot's BIC (maximum likelihood), BDeu and K2
  scores against pgmpy's ``BIC``, ``BDeu`` and ``K2`` structure scores (oracle: pgmpy
  1.1.2, ``pgmpy.estimators``) on a small seeded dataset where the definitions coincide
  (every value and parent configuration seen: pgmpy's K2 and BDeu are off otherwise,
  see that test). With unseen configurations, pgmpy's BIC and the textbook formulas
  written in the test. pgmpy's BIC uses maximum likelihood, so METHOD's BIC with a BDeu
  prior has no library oracle: the slow K2 covers it. (pyAgrum is no exact oracle for
  these: its K2 and BDeu differ by ~1e-6 or more; its BIC equals langboot's in bits.)
"""

from __future__ import annotations

import csv
import itertools
import math
import warnings

import numpy as np
import pandas as pd
import pytest

from langboot.bn import Prior, WordAffordanceModel, family_score, k2_search
from langboot.bn.bif import constraint_nodes, write_bif
from langboot.bn.counting import family_counts
from langboot.data import Dataset, Schema, Variable
from langboot.evaluation import evaluate

pgmpy = pytest.importorskip("pgmpy")
gum = pytest.importorskip("pyagrum")

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from pgmpy.estimators import BIC as PgmpyBIC
    from pgmpy.estimators import K2 as PgmpyK2
    from pgmpy.estimators import BDeu as PgmpyBDeu
    from pgmpy.inference import VariableElimination
    from pgmpy.readwrite import BIFReader

pytestmark = pytest.mark.shared

QUERY = ("Action", "Color", "Shape", "Size")
NON_STOCHASTIC = ("Action", "Color", "Shape", "Size")
TOL = 1e-9


# ---------------------------------------------------------------------------------------
# Fixtures: the networks learned on the authors' data, their evaluations, BIF exports.
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module", params=["labeled", "recognized"])
def learned(request, corpus, conditions, tmp_path_factory):
    """(model, evaluation, BIF path, vocabulary words of each instruction)."""
    model = conditions.model(request.param, "with_affordances")  # K2/BIC, fitted once per session
    ev = evaluate(model, corpus.instructions)
    path = tmp_path_factory.mktemp("bif") / f"{request.param}.bif"
    write_bif(model, path)
    words = [model.words(t).words for t in corpus.instructions.texts]
    return model, ev, path, words


@pytest.fixture(scope="module")
def pgmpy_read(learned):
    """The BIF export as read by pgmpy's BIFReader (parsed once; copy before changing)."""
    return read_bif_pgmpy(learned[2])


def bif_label(value: str) -> str:
    """Value names as langboot's BIF export writes them (``-`` -> ``absent``)."""
    return "absent" if value == "-" else value


def bif_labels(model, node: str) -> list[str]:
    if node in constraint_nodes(model):
        return ["seen", "unseen"]
    return [bif_label(v) for v in model.schema_[node].values]


def bif_parents(model, node: str) -> list[str]:
    """Parents in the export: a constraint node has the parents of the node it marks."""
    constraints = constraint_nodes(model)
    return list(model.structure_.parents_of(constraints.get(node, node)))


# ---------------------------------------------------------------------------------------
# pgmpy
# ---------------------------------------------------------------------------------------
def read_bif_pgmpy(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return BIFReader(str(path)).get_model()


def pgmpy_cpt(pg_model, node: str, model) -> np.ndarray:
    """pgmpy's CPT of ``node`` as langboot's layout: (parent cards..., card), schema values."""
    cpd = pg_model.get_cpds(node)
    parents = bif_parents(model, node)
    arr = np.asarray(cpd.get_values(), dtype=float)  # (card, product of evidence cards)
    ev = list(cpd.variables[1:])
    arr = arr.reshape([cpd.variable_card] + [cpd.cardinality[1 + k] for k in range(len(ev))])
    arr = np.moveaxis(arr, 0, -1)  # (evidence..., card)
    arr = np.transpose(arr, [ev.index(p) for p in parents] + [len(ev)])
    for axis, name in enumerate(parents + [node]):
        arr = np.take(arr, [cpd.state_names[name].index(v) for v in bif_labels(model, name)], axis=axis)
    return arr


def pgmpy_posteriors(pg_model, model, instruction_words, *, documented_evidence: bool = True) -> np.ndarray:
    """Joint posteriors over QUERY by pgmpy's stock engine, shape (n_instructions, 3, 4, 2, 3); NaN where 0/0."""
    engine = VariableElimination(pg_model)  # runs check_model
    extra = model.bif_evidence() if documented_evidence else {}
    out = []
    for words in instruction_words:
        evidence = {w: w for w in words} | extra  # hard evidence w = present (METHOD §5)
        with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
            warnings.simplefilter("ignore")
            f = engine.query(list(QUERY), evidence=evidence, joint=True, show_progress=False)
        vals = np.transpose(np.asarray(f.values, dtype=float), [f.variables.index(q) for q in QUERY])
        for axis, q in enumerate(QUERY):
            vals = np.take(vals, [f.state_names[q].index(v) for v in bif_labels(model, q)], axis=axis)
        out.append(vals)
    return np.stack(out)


def test_pgmpy_reads_the_bif_export_and_its_check_model_passes(learned, pgmpy_read):
    model = learned[0]
    pg_model = pgmpy_read
    constraints = constraint_nodes(model)
    # The network has unseen configurations (all-zero rows), so constraint nodes are written.
    assert constraints and all(c.startswith("seen_") for c in constraints)
    assert model.bif_evidence() == {c: "seen" for c in constraints}
    assert pg_model.check_model()
    assert set(pg_model.nodes()) == set(model.schema_.names) | set(constraints)
    assert set(pg_model.edges()) == set(model.structure_.arcs) | {
        (p, c) for c, x in constraints.items() for p in model.structure_.parents_of(x)
    }
    marked = {x: c for c, x in constraints.items()}
    for node in model.schema_.names:
        got = pgmpy_cpt(pg_model, node, model)
        np.testing.assert_allclose(got.sum(axis=-1), 1.0, rtol=0, atol=1e-12, err_msg=node)  # normalised
        if node in marked:
            seen = pgmpy_cpt(pg_model, marked[node], model)
            assert set(np.unique(seen)) == {0.0, 1.0}
            np.testing.assert_array_equal(seen[..., 0] == 0, model.network_.cpts[node].sum(axis=-1) == 0)
            got = got * seen[..., :1]
        np.testing.assert_array_equal(got, model.network_.cpts[node], err_msg=node)


def test_pgmpy_exact_inference_gives_langboot_posteriors(learned, pgmpy_read):
    model, ev, _, words = learned
    got = pgmpy_posteriors(pgmpy_read, model, words)
    nan = np.isnan(got).any(axis=(1, 2, 3, 4))
    np.testing.assert_array_equal(nan, ev.impossible, err_msg="impossible instructions differ")
    assert np.all(ev.posteriors[ev.impossible] == 0)
    np.testing.assert_allclose(got[~nan], ev.posteriors[~nan], rtol=0, atol=TOL)


def test_pgmpy_writes_the_network_back_as_ours(learned, pgmpy_read, tmp_path):
    """Round trip langboot -> BIF -> pgmpy -> pgmpy's BIFWriter -> langboot: the same
    network, bit for bit, up to the order of nodes and parents (pgmpy's writer drops the
    kind properties; the reader recognises words and constraint nodes by their shape)."""
    from pgmpy.readwrite import BIFWriter

    from langboot.bn.bif import read_bif

    model = learned[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        BIFWriter(pgmpy_read).write_bif(str(tmp_path / "pgmpy.bif"))
    net = read_bif(tmp_path / "pgmpy.bif").network
    # pgmpy's writer puts the variables (and parents) in its own order: compare by name
    assert {v.name: v for v in net.schema} == {v.name: v for v in model.schema_}
    for node in model.schema_.names:
        ours, theirs = model.structure_.parents_of(node), net.structure.parents_of(node)
        assert set(theirs) == set(ours), node
        axes = [theirs.index(p) for p in ours] + [len(ours)]
        np.testing.assert_array_equal(np.transpose(net.cpts[node], axes), model.network_.cpts[node], err_msg=node)


def test_pgmpy_without_the_documented_evidence_differs(learned, pgmpy_read):
    """Control: the constraint evidence is needed (without it the unseen configurations
    keep their mass, METHOD §4, §10)."""
    model, ev, _, words = learned
    naive = pgmpy_posteriors(pgmpy_read, model, words, documented_evidence=False)
    ok = ~np.isnan(naive).any(axis=(1, 2, 3, 4)) & ~ev.impossible
    assert np.abs(naive[ok] - ev.posteriors[ok]).max() > 1e-3


# ---------------------------------------------------------------------------------------
# pyAgrum
# ---------------------------------------------------------------------------------------
def pyagrum_from_langboot(model) -> gum.BayesNet:
    """The network built directly in pyAgrum from langboot's CPT arrays (doubles)."""
    bn = gum.BayesNet("langboot")
    for v in model.schema_:
        bn.add(gum.LabelizedVariable(v.name, v.name, bif_labels(model, v.name)))
    for node, parents in model.structure_:
        for p in parents:
            bn.addArc(p, node)
    for node, _parents in model.structure_:
        fill_pyagrum_cpt(bn, node, model.network_.cpts[node], bif_parents(model, node))
    return bn


def fill_pyagrum_cpt(bn, node: str, cpt: np.ndarray, parents: list[str]) -> None:
    """Fill pyAgrum's CPT of ``node`` from an array in langboot's layout (parents..., node)."""
    p = bn.cpt(node)
    axes = [*parents, node]  # pyAgrum stores reversed(p.names)
    p.fillWith(np.transpose(cpt, [axes.index(x) for x in list(p.names)[::-1]]).ravel().tolist())


def pyagrum_cpt(bn, node: str, model) -> np.ndarray:
    p = bn.cpt(node)
    arr = np.asarray(p.toarray(), dtype=float)  # axes: reversed(p.names)
    names = list(p.names)[::-1]
    return np.transpose(arr, [names.index(x) for x in [*bif_parents(model, node), node]])


def pyagrum_posteriors(bn, instruction_words, extra=None, *, prune: bool) -> tuple[np.ndarray, np.ndarray]:
    """Joint posteriors over QUERY by LazyPropagation; and which raised
    ``IncompatibleEvidence`` (evidence of probability 0)."""
    gum.setNumberOfThreads(1)
    ie = gum.LazyPropagation(bn)
    ie.setNumberOfThreads(1)
    if not prune:
        ie.setFindBarrenNodesType(0)  # FIND_NO_BARREN_NODES
        ie.setRelevantTensorsFinderType(0)  # FIND_ALL
    ie.addJointTarget(set(QUERY))
    out = np.zeros((len(instruction_words), 3, 4, 2, 3))
    incompatible = np.zeros(len(instruction_words), dtype=bool)
    for i, ws in enumerate(instruction_words):
        ie.eraseAllEvidence()
        ie.setEvidence({w: w for w in ws} | dict(extra or {}))  # hard evidence w = present
        try:
            ie.makeInference()
            p = ie.jointPosterior(set(QUERY))
        except gum.IncompatibleEvidence:
            incompatible[i] = True
            continue
        arr = np.asarray(p.toarray(), dtype=float)
        names = list(p.names)[::-1]
        out[i] = np.transpose(arr, [names.index(q) for q in QUERY])
    return out, incompatible


def test_pyagrum_lazy_propagation_gives_langboot_posteriors(learned):
    """The network built in pyAgrum from the same doubles (zero rows, no pruning): 1e-9."""
    model, ev, _, words = learned
    bn = pyagrum_from_langboot(model)
    for node in model.schema_.names:
        np.testing.assert_array_equal(pyagrum_cpt(bn, node, model), model.network_.cpts[node], err_msg=node)
    got, incompatible = pyagrum_posteriors(bn, words, prune=False)
    np.testing.assert_array_equal(incompatible, ev.impossible, err_msg="impossible instructions differ")
    np.testing.assert_allclose(got, ev.posteriors, rtol=0, atol=TOL)


def test_pyagrum_loads_the_bif_export_and_agrees(learned, pgmpy_read):
    """``pyagrum.loadBN`` reads the export (constraint nodes and all); with the documented
    evidence and pyAgrum's default pruning its posteriors are langboot's, to single
    precision through pyAgrum's reader and to 1e-9 with the file's numbers in double."""
    model, ev, path, words = learned
    bn = gum.loadBN(str(path))
    constraints = constraint_nodes(model)
    assert set(bn.names()) == set(model.schema_.names) | set(constraints)
    for node in bn.names():
        var = bn.variable(node)
        assert [var.label(i) for i in range(var.domainSize())] == bif_labels(model, node)
        assert {bn.variable(p).name() for p in bn.parents(node)} == set(bif_parents(model, node))
        want = pgmpy_cpt(pgmpy_read, node, model)  # the file's numbers, parsed in double
        got = pyagrum_cpt(bn, node, model)
        np.testing.assert_array_equal(got == 0, want == 0, err_msg=node)
        np.testing.assert_allclose(got, want, rtol=2e-7, atol=0, err_msg=node)  # single precision
    evidence = model.bif_evidence()
    got, incompatible = pyagrum_posteriors(bn, words, evidence, prune=True)
    np.testing.assert_array_equal(incompatible, ev.impossible, err_msg="impossible instructions differ")
    np.testing.assert_allclose(got, ev.posteriors, rtol=0, atol=1e-6)
    for node in bn.names():  # the same loaded network, its CPTs in double precision
        fill_pyagrum_cpt(bn, node, pgmpy_cpt(pgmpy_read, node, model), bif_parents(model, node))
    got, incompatible = pyagrum_posteriors(bn, words, evidence, prune=True)
    np.testing.assert_array_equal(incompatible, ev.impossible, err_msg="impossible instructions differ")
    np.testing.assert_allclose(got, ev.posteriors, rtol=0, atol=TOL)


# ---------------------------------------------------------------------------------------
# K2 with the BIC score, slowly, from METHOD §3 (independent of langboot's code).
# ---------------------------------------------------------------------------------------
def read_rows(root, name):
    """Node names, their values, and the examples as lists of value indices (plain csv)."""
    values: dict[str, list[str]] = {}
    with open(root / "config" / "networkDefinition.txt", newline="") as fh:
        for fields in csv.reader(fh, delimiter="\t"):
            fields = [f for f in fields if f != ""]
            if fields:
                values[fields[0]] = fields[1:]
    with open(root / "data" / f"{name}_aff_bag.txt", newline="") as fh:
        reader = csv.reader(fh, delimiter="\t")
        header = next(reader)
        rows = [[values[h].index(x) for h, x in zip(header, fields, strict=True)] for fields in reader if fields]
    return header, values, rows


def slow_bic(rows, child, parents, r, q, a, n):
    """METHOD §3 BIC: log-likelihood under the CPT fitted with pseudo count ``a`` in every
    cell, minus 0.5 * q * (r - 1) * log(N)."""
    counts: dict[tuple, list[int]] = {}
    for row in rows:
        key = tuple(row[p] for p in parents)
        if key not in counts:
            counts[key] = [0] * r
        counts[key][row[child]] += 1
    ll = 0.0
    for cell in counts.values():
        n_j = sum(cell)
        for n_jk in cell:
            if n_jk > 0:
                ll += n_jk * math.log((n_jk + a) / (n_j + r * a))
    return ll - 0.5 * q * (r - 1) * math.log(n)


def slow_k2(names, values, rows, with_affordances):
    """K2 (Cooper & Herskovits 1992) as METHOD §3 says it, one node after another.

    Returns node -> list of (accepted parent, score after accepting it), starting with
    (None, score without parents).
    """
    n = len(rows)
    card = {x: len(values[x]) for x in names}
    col = {x: i for i, x in enumerate(names)}
    affordances = [x for x in names if set(values[x]) != {"-", x}]  # words: values '-', word
    result = {}
    for node in names:
        if node in affordances:
            if node in NON_STOCHASTIC or not with_affordances:
                candidates, limit = [], 0
            else:
                candidates, limit = affordances[: affordances.index(node)], 10
            a_total = 1.0  # affordance CPTs: BDeu prior, equivalent sample size 1
        else:
            candidates, limit = list(affordances), (10 if with_affordances else 1)
            a_total = 0.0  # word CPTs: maximum likelihood

        def score(parents, node=node, a_total=a_total):
            q = 1
            for p in parents:
                q *= card[p]
            a = a_total / (q * card[node])
            return slow_bic(rows, col[node], [col[p] for p in parents], card[node], q, a, n)

        parents: list[str] = []
        best = score(parents)
        steps = [(None, best)]
        while len(parents) < limit:
            chosen, chosen_score = None, best
            for c in candidates:  # in order; strict '>' keeps the earliest of exact ties
                if c in parents:
                    continue
                s = score(parents + [c])
                if s > chosen_score:
                    chosen, chosen_score = c, s
            if chosen is None:  # no candidate increases the score
                break
            parents.append(chosen)
            best = chosen_score
            steps.append((chosen, best))
        result[node] = steps
    return result


@pytest.mark.parametrize(
    ("which", "with_affordances"),
    [("labeled", True), ("recognized", True), ("labeled", False), ("recognized", False)],
)
def test_k2_bic_structure_matches_slow_reference(shared_data, corpus, which, with_affordances):
    ds = corpus.get(which)
    names, values, rows = read_rows(shared_data, corpus.labeled_name if which == "labeled" else corpus.recognized_name)
    assert tuple(names) == ds.schema.names
    assert rows == ds.data.tolist()
    want = slow_k2(names, values, rows, with_affordances)

    model = WordAffordanceModel(with_affordances=with_affordances, structure_score="bic").fit(ds)
    got_parents = {n: set(ps) for n, ps in model.structure_}
    want_parents = {n: {p for p, _ in steps[1:]} for n, steps in want.items()}
    assert got_parents == want_parents

    # The same additions in the same order, with the same scores.
    cands, fan = model.candidates(ds.schema)
    _, trace = k2_search(
        ds.data, ds.schema, candidates=cands, max_fan_in=fan, priors=model.priors(ds.schema),
        score="bic", return_trace=True,
    )
    for node, steps in want.items():
        if node not in trace.steps:  # nodes without candidates: score never needed
            assert len(steps) == 1, node
            continue
        got = trace.steps[node]
        assert [p for p, _ in got] == [p for p, _ in steps], node
        np.testing.assert_allclose([s for _, s in got], [s for _, s in steps], rtol=TOL, atol=0, err_msg=node)


# ---------------------------------------------------------------------------------------
# Scores: known answers from pgmpy where the definitions coincide.
# ---------------------------------------------------------------------------------------
SMALL_SCHEMA = Schema(
    (
        Variable("A", "affordance", ("a0", "a1", "a2")),
        Variable("B", "affordance", ("b0", "b1")),
        Variable("C", "affordance", ("c0", "c1", "c2", "c3")),
    )
)


def small_dataset(*, complete: bool) -> tuple[Dataset, pd.DataFrame, dict[str, list[str]]]:
    """Seeded examples of A (3 values), B (2), C (4).

    ``complete=True``: all 24 joint configurations once, then 36 seeded examples, so every
    value and every parent configuration of every family is seen. ``complete=False``: 30
    seeded examples where (a2, b1) and the value c3 never occur.
    """
    rng = np.random.default_rng(20120301)
    if complete:
        grid = np.array(list(itertools.product(range(3), range(2), range(4))))
        extra = np.stack([rng.integers(0, 3, 36), rng.integers(0, 2, 36), rng.integers(0, 4, 36)], axis=1)
        extra[:, 2] = np.where(rng.random(36) < 0.7, (extra[:, 0] + extra[:, 1]) % 4, extra[:, 2])
        data = np.concatenate([grid, extra])
    else:
        a = rng.integers(0, 3, 30)
        b = np.where(a == 2, 0, rng.integers(0, 2, 30))
        c = np.minimum((a + b + rng.integers(0, 2, 30)) % 4, 2)
        data = np.stack([a, b, c], axis=1)
    ds = Dataset(SMALL_SCHEMA, data)
    states = {v.name: list(v.values) for v in SMALL_SCHEMA}
    frame = pd.DataFrame({v.name: [v.values[i] for i in data[:, k]] for k, v in enumerate(SMALL_SCHEMA)})
    return ds, frame, states


def families():
    for child in SMALL_SCHEMA.names:
        others = [x for x in SMALL_SCHEMA.names if x != child]
        for k in range(len(others) + 1):
            yield from ((child, ps) for ps in itertools.combinations(others, k))


def langboot_scores(ds, child, parents) -> dict[str, float]:
    schema = ds.schema
    cards = schema.cardinalities
    counts = family_counts(
        ds.data, [schema.index(child)], [schema.index(p) for p in parents], cards, cards[schema.index(child)]
    )
    return {
        "bic": float(family_score(counts, "bic", n_examples=len(ds), prior=Prior.ml())[0]),
        "k2": float(family_score(counts, "k2")[0]),
        "bdeu": float(family_score(counts, "bdeu", ess=1.0)[0]),
        "bdeu2.5": float(family_score(counts, "bdeu", ess=2.5)[0]),
    }


def test_scores_match_pgmpy_known_answers():
    """Oracle: pgmpy 1.1.2 ``BIC``, ``K2``, ``BDeu`` (ESS 1 and 2.5) ``local_score``.

    On data where every value and parent configuration is seen. (pgmpy 1.1.2 is not a
    valid oracle otherwise: its ``K2`` adds lgamma(r) for each unseen parent
    configuration and its ``BDeu`` loses the terms of a child value never seen, both
    from counting with ``reindex=False``; the next test covers those cases.)
    """
    ds, frame, states = small_dataset(complete=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        oracles = {
            "bic": PgmpyBIC(frame, state_names=states),
            "k2": PgmpyK2(frame, state_names=states),
            "bdeu": PgmpyBDeu(frame, equivalent_sample_size=1.0, state_names=states),
            "bdeu2.5": PgmpyBDeu(frame, equivalent_sample_size=2.5, state_names=states),
        }
    for child, parents in families():
        ours = langboot_scores(ds, child, parents)
        for name, oracle in oracles.items():
            want = oracle.local_score(child, list(parents))
            assert ours[name] == pytest.approx(want, rel=1e-12, abs=1e-12), (name, child, parents)


def test_scores_with_unseen_configurations_match_textbook_formulas():
    """Unseen parent configurations and an unseen value: pgmpy's BIC (oracle) and the
    Cooper-Herskovits / BDeu formulas over the full count table, written here."""
    ds, frame, states = small_dataset(complete=False)
    card = {v.name: v.cardinality for v in SMALL_SCHEMA}
    col = {n: i for i, n in enumerate(SMALL_SCHEMA.names)}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bic = PgmpyBIC(frame, state_names=states)
    rows = ds.data.tolist()
    for child, parents in families():
        r = card[child]
        configs = list(itertools.product(*(range(card[p]) for p in parents)))
        q = len(configs)
        table = {j: [0] * r for j in configs}
        for row in rows:
            table[tuple(row[col[p]] for p in parents)][row[col[child]]] += 1
        k2 = sum(math.lgamma(r) - math.lgamma(sum(c) + r) + sum(math.lgamma(x + 1) for x in c)
                 for c in table.values())

        def bdeu(ess, q=q, r=r, table=table):
            return sum(
                math.lgamma(ess / q) - math.lgamma(ess / q + sum(c))
                + sum(math.lgamma(ess / (q * r) + x) - math.lgamma(ess / (q * r)) for x in c)
                for c in table.values()
            )

        ours = langboot_scores(ds, child, parents)
        assert ours["bic"] == pytest.approx(bic.local_score(child, list(parents)), rel=1e-12), (child, parents)
        assert ours["k2"] == pytest.approx(k2, rel=1e-12), (child, parents)
        assert ours["bdeu"] == pytest.approx(bdeu(1.0), rel=1e-12), (child, parents)
        assert ours["bdeu2.5"] == pytest.approx(bdeu(2.5), rel=1e-12), (child, parents)
