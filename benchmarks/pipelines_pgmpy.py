"""The METHOD pipeline built with pgmpy (1.1.2): K2/BIC structure, CPTs, exact inference.

What it takes to make pgmpy follow METHOD exactly (see METHOD §10):

* pgmpy has no K2 search. ``HillClimbSearch`` with a decomposable score, when it may only
  *add* arcs from a node's K2 candidates, is K2 run on all families at once: adding a
  parent changes only that family's score, so every family goes through the same
  sequence of greedy additions as in K2, whatever the interleaving. Its generator of
  legal operations is therefore replaced by one that yields only those additions
  (no removals or reversals, which K2 does not make), respects each node's own fan-in
  limit, and yields the candidates in K2 order: ``max`` keeps the first of exactly tied
  operations, so the earliest candidate wins a tie (pgmpy's own generator iterates a
  set, i.e. hash order). The stopping rule is K2's: stop unless the best gain is > 0
  (``epsilon`` = the smallest positive double).
* The score is METHOD's BIC: the log-likelihood under the CPT fitted with the node's own
  prior (BDeu, ESS 1, for affordance nodes; none for words) minus
  ``0.5 q (r - 1) log N``. pgmpy's ``BIC`` uses maximum likelihood for every node, so a
  ``StructureScore`` subclass computes it from pgmpy's ``state_counts``.
* CPTs: ``BayesianEstimator`` with a BDeu prior (ESS 1) for affordance nodes. For words,
  METHOD's maximum likelihood with all-zero rows for unseen parent configurations:
  pgmpy's ``MaximumLikelihoodEstimator`` fills those with uniform rows, so the word
  CPTs are normalised from pgmpy's ``state_counts`` here.
* pgmpy's ``check_model`` (called by every inference engine) refuses all-zero rows,
  which are part of the model: the engine is built without that check.
* ``VariableElimination`` prunes unobserved leaves (barren nodes), which is wrong when a
  leaf has all-zero rows (summing it out gives 0 there, not 1). Every word whose CPT has
  an all-zero row gets a virtual-evidence child with likelihood ``[1, 1]`` that is always
  observed: the word is then an ancestor of evidence and is not pruned, and the factor
  it contributes is exactly its row sum. Words whose rows all sum to 1 sum out to 1, so
  pruning those is exact.
* pgmpy drops a factor whose variables are all observed: a word without parents that was
  never said in training (possible on small samples) is silently ignored as evidence
  instead of making it impossible. Such words are detected before the query.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
from _common import QUERY, Inputs, Result, Stopwatch, accuracies, canonical
from scipy.special import xlogy

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from pgmpy.estimators import BaseEstimator, BayesianEstimator, HillClimbSearch, StructureScore
    from pgmpy.factors.discrete import TabularCPD
    from pgmpy.inference import VariableElimination
    from pgmpy.models import DiscreteBayesianNetwork

SMALLEST_POSITIVE = 5e-324
VIRTUAL = "__ve_"


class MethodBIC(StructureScore):
    """METHOD §3 BIC family score with the node's own CPT prior.

    Parameters
    ----------
    data : DataFrame
    bdeu_nodes : dict node -> equivalent sample size
        Nodes whose CPT has a BDeu prior; every other node uses maximum likelihood.
    order : sequence of node names
        Parents are sorted by it before counting, so a parent set always gives the same
        float (and the same cache entry) whatever order it was built in.
    """

    def __init__(self, data: pd.DataFrame, bdeu_nodes: dict[str, float], order, **kwargs) -> None:
        super().__init__(data, **kwargs)
        self.bdeu_nodes = dict(bdeu_nodes)
        self.rank = {n: i for i, n in enumerate(order)}
        self.n = len(data)

    def local_score(self, variable, parents):
        parents = sorted(parents, key=self.rank.__getitem__)
        counts = np.asarray(self.state_counts(variable, parents, reindex=False), dtype=float)
        r = len(self.state_names[variable])
        q = int(np.prod([len(self.state_names[p]) for p in parents]))
        a = self.bdeu_nodes[variable] / (q * r) if variable in self.bdeu_nodes else 0.0
        nj = counts.sum(axis=0, keepdims=True)  # dropped (unseen) columns contribute 0
        theta = np.where(counts > 0, (counts + a) / (nj + r * a), 1.0)
        return float(xlogy(counts, theta).sum()) - 0.5 * q * (r - 1) * math.log(self.n)


class ForwardHillClimb(HillClimbSearch):
    """Hill climbing that may only add arcs from K2 candidates, in K2 order."""

    def __init__(self, data: pd.DataFrame, candidates, fan_in, order, **kwargs) -> None:
        super().__init__(data, **kwargs)
        self.k2_candidates = dict(candidates)
        self.k2_fan_in = dict(fan_in)
        self.k2_order = tuple(order)
        self.rank = {n: i for i, n in enumerate(order)}

    def _legal_operations(self, model, score, structure_score, tabu_list, max_indegree,
                          forbidden_edges, required_edges):
        for child in self.k2_order:
            cands = self.k2_candidates.get(child, ())
            old = sorted(model.get_parents(child), key=self.rank.__getitem__)
            if not cands or len(old) >= self.k2_fan_in[child]:
                continue
            base = score(child, tuple(old))
            for parent in cands:
                if parent in old:
                    continue
                new = tuple(sorted(old + [parent], key=self.rank.__getitem__))
                yield ("+", (parent, child)), score(child, new) - base + structure_score("+")


class UncheckedVariableElimination(VariableElimination):
    """``VariableElimination`` without ``check_model``, which refuses all-zero CPT rows."""

    def __init__(self, model) -> None:  # noqa: D107 - deliberately skips Inference.__init__
        self.model = model
        self.variables = model.nodes()


def learn_structure(inputs: Inputs, with_affordances: bool) -> dict[str, tuple[str, ...]]:
    cands, fan = inputs.candidates(with_affordances)
    bdeu = {a: 1.0 for a in inputs.affordances}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        search = ForwardHillClimb(inputs.frame, cands, fan, inputs.names, state_names=inputs.values)
        score = MethodBIC(inputs.frame, bdeu, inputs.names, state_names=inputs.values)
        dag = search.estimate(
            scoring_method=score, epsilon=SMALLEST_POSITIVE, show_progress=False,
            max_indegree=None, tabu_length=0,
        )
    return canonical({n: tuple(dag.get_parents(n)) for n in dag.nodes()}, inputs.names)


def fit_model(inputs: Inputs, structure: dict[str, tuple[str, ...]]) -> tuple[DiscreteBayesianNetwork, list[str]]:
    """CPTs (METHOD §4) and virtual-evidence children for words with all-zero rows.

    Returns the model and the words that got a virtual-evidence child.
    """
    model = DiscreteBayesianNetwork()
    model.add_nodes_from(inputs.names)
    model.add_edges_from((p, n) for n, ps in structure.items() for p in ps)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = BayesianEstimator(model, inputs.frame, state_names=inputs.values)
        cpds = []
        for a in inputs.affordances:
            cpds.append(est.estimate_cpd(a, prior_type="BDeu", equivalent_sample_size=1))
        needs_virtual = []
        for w in inputs.words:
            ps = list(structure[w])
            # The base-class counter, with the parents in this order: shape (r, q).
            counts = np.asarray(BaseEstimator.state_counts(est, w, ps, reindex=True), dtype=float)
            nj = counts.sum(axis=0, keepdims=True)
            values = np.divide(counts, nj, out=np.zeros_like(counts), where=nj > 0)
            cpds.append(TabularCPD(
                w, len(inputs.values[w]), values, evidence=ps or None,
                evidence_card=[len(inputs.values[p]) for p in ps] or None,
                state_names={x: list(inputs.values[x]) for x in [w, *ps]},
            ))
            if (nj == 0).any():
                needs_virtual.append(w)
        model.add_cpds(*cpds)
        for w in needs_virtual:
            v = VIRTUAL + w
            model.add_edge(w, v)
            # P(v = observed | w) = 1 for both values of w: likelihood [1, 1].
            model.add_cpds(TabularCPD(
                v, 2, [[1.0, 1.0], [0.0, 0.0]], evidence=[w], evidence_card=[2],
                state_names={v: ["observed", "other"], w: list(inputs.values[w])},
            ))
    return model, needs_virtual


def posteriors(inputs: Inputs, model, needs_virtual) -> np.ndarray:
    """Posterior over (Action, Color, Shape, Size) for each instruction, shape (53, 3, 4, 2, 3)."""
    engine = UncheckedVariableElimination(model)
    # pgmpy drops factors whose variables are all observed, so a word without parents
    # that has probability 0 of being said (never said in training) is silently ignored
    # as evidence (METHOD §10): detect it here.
    never = {
        w for w in inputs.words
        if not model.get_parents(w)
        if model.get_cpds(w).get_values()[inputs.values[w].index(w)].sum() == 0
    }
    out = np.zeros((len(inputs.instruction_words),) + tuple(len(inputs.values[q]) for q in QUERY))
    for i, words in enumerate(inputs.instruction_words):
        if never.intersection(words):
            continue  # evidence of probability zero: all-zero posterior
        evidence = {VIRTUAL + w: "observed" for w in needs_virtual}
        evidence.update({w: w for w in words})  # hard evidence w = present (METHOD §5)
        with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
            warnings.simplefilter("ignore")
            f = engine.query(list(QUERY), evidence=evidence, show_progress=False)
        vals = np.asarray(f.values, dtype=float)
        vals = np.transpose(vals, [f.variables.index(q) for q in QUERY])
        for axis, q in enumerate(QUERY):  # align pgmpy's state order with the schema's
            idx = [f.state_names[q].index(v) for v in inputs.values[q]]
            vals = np.take(vals, idx, axis=axis)
        # pgmpy normalises 0/0 to NaN when the evidence is impossible: report zeros.
        out[i] = np.where(np.isfinite(vals).all(), vals, 0.0)
    return out


def run(inputs: Inputs, with_affordances: bool = True) -> Result:
    sw = Stopwatch()
    structure = learn_structure(inputs, with_affordances)
    sw.lap("structure")
    model, needs_virtual = fit_model(inputs, structure)
    sw.lap("parameters")
    post = posteriors(inputs, model, needs_virtual)
    soft, hard = accuracies(post, inputs.compatible)
    sw.lap("evaluation")
    return Result(structure, post, soft, hard, sw.seconds, sw.cpu_seconds)
