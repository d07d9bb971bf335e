"""The METHOD pipeline built with pyAgrum (3.3.1): K2/BIC structure, CPTs, exact inference.

What it takes to make pyAgrum follow METHOD (see METHOD §10):

* ``BNLearner.useK2`` with the order given as node *ids* (a list of names is silently
  ignored). The learner gets a template network so that every value of the schema is
  known, in schema order, even when unseen. One thread (``setNumberOfThreads(1)``): the
  default of 2 stalls on this machine; ``BNLearner.pseudoCount`` ignores the learner's
  setting, so the global one (``pyagrum.setNumberOfThreads(1)``) is set too.
* METHOD §3 constraints: Action, Color, Shape, Size (and, for the baseline, every
  affordance node) get ``addNoParentNode``; words get ``addNoChildrenNode`` (no word is
  another word's parent); the fan-in limit is ``setMaxIndegree`` (1 for the baseline).
* Score: pyAgrum's BIC (in bits: a positive factor 1/ln 2, which changes no decision).
  For words it is METHOD's BIC (maximum likelihood). For the four stochastic affordance
  nodes METHOD's BIC uses the log-likelihood under the BDeu-fitted CPT, while pyAgrum's
  BIC with a BDeu prior adds the prior to the counts themselves (a different number), so
  structure search runs without a prior: plain ML-BIC for those four nodes. This is the
  one place the pipeline is not METHOD word for word; ``run.py`` checks that the
  structure is the same on the data benchmarked.
* CPTs: ``learnParameters`` with ``useBDeuPrior(1)`` gives the affordance CPTs (pseudo
  count 1/(q r) per cell, as METHOD §4). pyAgrum refuses maximum likelihood when a
  parent configuration is unseen, so word CPTs are normalised from the learner's raw
  counts (``pseudoCount`` without prior), keeping the all-zero rows.
* ``LazyPropagation`` with barren-node pruning off (``setFindBarrenNodesType(0)``) and
  all tensors kept (``setRelevantTensorsFinderType(0)``); one thread. Impossible
  evidence is reported as an all-zero posterior; pyAgrum raises ``IncompatibleEvidence``
  for it, except when it sits on a word without parents (never said in training, as in
  small samples), which it silently ignores: such words are detected before the query.
"""

from __future__ import annotations

import numpy as np
import pyagrum as gum
from _common import NON_STOCHASTIC, QUERY, Inputs, Result, Stopwatch, accuracies, canonical

FIND_NO_BARREN_NODES = 0
FIND_ALL = 0

# The learner's and the engine's setNumberOfThreads(1) are not enough: pseudoCount
# ignores the learner's setting and uses the global default (2 threads), which stalls
# here (~15 ms per call instead of ~0.05 ms). Set it globally too.
gum.setNumberOfThreads(1)


def template(inputs: Inputs) -> gum.BayesNet:
    """An empty network with the schema's variables and values, in schema order."""
    bn = gum.BayesNet("langboot")
    for n in inputs.names:
        bn.add(gum.LabelizedVariable(n, n, list(inputs.values[n])))
    return bn


def _learner(inputs: Inputs, tmpl: gum.BayesNet) -> gum.BNLearner:
    learner = gum.BNLearner(inputs.frame, tmpl)
    learner.setNumberOfThreads(1)
    return learner


def learn_structure(inputs: Inputs, with_affordances: bool, tmpl: gum.BayesNet):
    learner = _learner(inputs, tmpl)
    learner.useScoreBIC()
    learner.useNoPrior()
    learner.useK2([learner.idFromName(n) for n in inputs.names])
    learner.setMaxIndegree(10 if with_affordances else 1)
    for a in inputs.affordances:
        if a in NON_STOCHASTIC or not with_affordances:
            learner.addNoParentNode(a)
    for w in inputs.words:
        learner.addNoChildrenNode(w)
    dag = learner.learnDAG()
    names = {learner.idFromName(n): n for n in inputs.names}
    structure = {names[i]: tuple(names[p] for p in dag.parents(i)) for i in dag.nodes()}
    return canonical(structure, inputs.names), dag, learner


def fit_model(inputs: Inputs, dag, learner: gum.BNLearner) -> gum.BayesNet:
    learner.useBDeuPrior(1.0)
    bn = learner.learnParameters(dag)
    learner.useNoPrior()
    for w in inputs.words:
        parents = [bn.variable(p).name() for p in bn.parents(w)]
        counts = learner.pseudoCount([w, *parents])  # raw counts, no prior
        cpt = bn.cpt(w)
        arr = _reorder(counts, cpt)
        nj = arr.sum(axis=-1, keepdims=True)
        cpt.fillWith(np.divide(arr, nj, out=np.zeros_like(arr), where=nj > 0).ravel().tolist())
    return bn


def _reorder(counts, cpt) -> np.ndarray:
    """Counts as an array with the axes of ``cpt.toarray()`` (node on the last axis)."""
    arr = np.asarray(counts.toarray(), dtype=float)  # axes: reversed(counts.names)
    src = list(counts.names)[::-1]
    dst = list(cpt.names)[::-1]
    return np.transpose(arr, [src.index(x) for x in dst])


def posteriors(inputs: Inputs, bn: gum.BayesNet) -> np.ndarray:
    """Posterior over (Action, Color, Shape, Size) per instruction, shape (53, 3, 4, 2, 3)."""
    ie = gum.LazyPropagation(bn)
    ie.setNumberOfThreads(1)
    ie.setFindBarrenNodesType(FIND_NO_BARREN_NODES)
    ie.setRelevantTensorsFinderType(FIND_ALL)
    ie.addJointTarget(set(QUERY))
    # Evidence of probability 0 on a word without parents (never said in training, e.g.
    # in a small sample) sits in a separate part of the network, and pyAgrum silently
    # ignores it (METHOD §10): detect it here.
    never = {
        w for w in inputs.words
        if not bn.parents(w) and bn.cpt(w)[{w: w}] == 0
    }
    out = np.zeros((len(inputs.instruction_words),) + tuple(len(inputs.values[q]) for q in QUERY))
    for i, words in enumerate(inputs.instruction_words):
        if never.intersection(words):
            continue  # evidence of probability zero: all-zero posterior
        ie.eraseAllEvidence()
        ie.setEvidence({w: w for w in words})  # hard evidence w = present (METHOD §5)
        try:
            ie.makeInference()
            p = ie.jointPosterior(set(QUERY))
        except gum.IncompatibleEvidence:
            continue  # evidence of probability zero: all-zero posterior
        arr = np.asarray(p.toarray(), dtype=float)  # axes: reversed(p.names)
        src = list(p.names)[::-1]
        out[i] = np.transpose(arr, [src.index(q) for q in QUERY])
    return out


def run(inputs: Inputs, with_affordances: bool = True) -> Result:
    sw = Stopwatch()
    tmpl = template(inputs)
    structure, dag, learner = learn_structure(inputs, with_affordances, tmpl)
    sw.lap("structure")
    bn = fit_model(inputs, dag, learner)
    sw.lap("parameters")
    post = posteriors(inputs, bn)
    soft, hard = accuracies(post, inputs.compatible)
    sw.lap("evaluation")
    return Result(structure, post, soft, hard, sw.seconds, sw.cpu_seconds)
