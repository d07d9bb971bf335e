"""Active exploration: which action on which object would teach the robot most?

The robot's belief about its actions' effects is the affordance network (K2 with the
BIC score, BDeu CPTs: docs/method.md#k2, #parameters) fitted on its experience so far,
over the paper's eight affordance nodes plus one node :data:`EFFECT_NODE`: what the
description of the experiment says happened to the object (still, rises, falls,
rolls, slides: :data:`langboot.data.lexicon.CONCEPTS`). Every description holds exactly
one effect phrase ("falls" or "is falling", ...), so this node stands for the effect
words of the full model, collapsed into one variable: "falls" is then one value of a
node that K2 links to the action and the object through the other effects, instead of
a binary word node seen once in 254 examples that gets no parent at all.

For a candidate trial (an action on an object whose features F are known), the
outcome is the effect nodes (ObjVel, ObjHandVel, HandVel, Contact, Effect). Strategies
(:data:`STRATEGIES`):

``info``
    the expected information gain about the effect CPTs' parameters
    (:func:`langboot.bn.information.expected_information_gain`): large for an
    (action, object) whose CPT rows have seen little data or mixed results, small for
    one that always did the same thing;
``entropy``
    the entropy of the predicted outcome (:func:`~langboot.bn.information.predictive_entropy`):
    the robot's uncertainty about what will happen, which stays high for an outcome that
    is random in the world however often it is tried;
``random``
    every trial scores the same: uniformly random choice.

The best-scoring trial is chosen; exact ties (symmetric cases, e.g. two objects that
differ only by a colour no CPT depends on) are broken by the caller's random generator.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from langboot.bn.information import (
    dirichlet_posteriors,
    expected_information_gain,
    outcome_distribution,
    predictive_entropy,
)
from langboot.bn.model import WordAffordanceModel
from langboot.data.dataset import Dataset
from langboot.data.lexicon import CONCEPTS
from langboot.data.schema import AFFORDANCE_NODES, NON_STOCHASTIC_NODES, OBJECT_FEATURES, Schema, Variable
from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES
from langboot.tasks.objects import TableObject

#: The node of the effect concept the descriptions name.
EFFECT_NODE = "Effect"
#: What the robot observes after acting: the effect nodes and the described effect.
OUTCOME_NODES: tuple[str, ...] = tuple(n for n in AFFORDANCE_NODES if n not in NON_STOCHASTIC_NODES) + (EFFECT_NODE,)
#: How a trial is scored (module docstring).
STRATEGIES: tuple[str, ...] = ("info", "entropy", "random")
#: Scores closer than this (relative) are ties: equal in exact arithmetic, apart by rounding.
TIE_RTOL = 1e-9


def explore_schema() -> Schema:
    """The paper's eight affordance nodes, then :data:`EFFECT_NODE` (last in the K2 order)."""
    nodes = [Variable(n, "affordance", PAPER_AFFORDANCE_VALUES[n]) for n in AFFORDANCE_NODES]
    return Schema(tuple(nodes) + (Variable(EFFECT_NODE, "affordance", CONCEPTS),))


@dataclass(frozen=True)
class Trial:
    """An action on an object (the robot's choice)."""

    action: str
    object: TableObject

    def __str__(self) -> str:
        return f"{self.action} the {self.object}"


def trials(objects: Sequence[TableObject], actions: Sequence[str] = PAPER_AFFORDANCE_VALUES["Action"]) -> tuple[
        Trial, ...]:
    """Every action on every object, actions outermost."""
    return tuple(Trial(a, o) for a in actions for o in objects)


@dataclass(frozen=True, eq=False)
class AffordanceBelief:
    """The affordance network fitted on the robot's experience, with its Dirichlet posteriors.

    Build it with :meth:`fit`.

    Attributes
    ----------
    model : WordAffordanceModel
        Fitted on :attr:`data` (no word nodes).
    alphas : mapping node -> ndarray
        Dirichlet posterior of every CPT row of the outcome nodes
        (:func:`~langboot.bn.information.dirichlet_posteriors`).
    data : Dataset
        The experience, over :func:`explore_schema` (or the schema given to :meth:`fit`).
    """

    model: WordAffordanceModel
    alphas: Mapping[str, np.ndarray]
    data: Dataset

    @classmethod
    def fit(cls, records: Sequence[Mapping[str, str]], *, schema: Schema | None = None,
            estimator: WordAffordanceModel | None = None) -> AffordanceBelief:
        """Fit the network on experience records.

        Parameters
        ----------
        records : sequence of mapping node -> value
            One per experiment: the action, the object's features, the effect readings
            and the effect concept (every node of ``schema``).
        schema : Schema, optional
            Default :func:`explore_schema`.
        estimator : WordAffordanceModel, optional
            Its settings (default: the paper's, BIC + BDeu 1); it is not modified.

        Raises
        ------
        ValueError
            Without records, or for a record that lacks a node.
        """
        schema = explore_schema() if schema is None else schema
        if len(records) == 0:
            raise ValueError("AffordanceBelief.fit needs at least one experience record; got none")
        rows = []
        for i, r in enumerate(records):
            missing = [n for n in schema.names if n not in r]
            if missing:
                raise ValueError(f"experience record {i} has no value for {', '.join(missing)}")
            rows.append([r[n] for n in schema.names])
        data = Dataset.from_records(schema, rows)
        model = WordAffordanceModel(**(estimator.get_params() if estimator is not None else {})).fit(data)
        outs = [n for n in OUTCOME_NODES if n in schema]
        alphas = dirichlet_posteriors(data.data, schema, model.structure_, model.priors(schema), outs)
        return cls(model, alphas, data)

    @property
    def outcome_nodes(self) -> tuple[str, ...]:
        """The outcome nodes this belief predicts (:data:`OUTCOME_NODES` in its schema)."""
        return tuple(n for n in OUTCOME_NODES if n in self.data.schema)

    def _fixed(self, trial: Trial) -> dict[str, int]:
        schema = self.data.schema
        fixed = {"Action": schema.encode("Action", trial.action)}
        for node, value in trial.object.features:
            fixed[node] = schema.encode(node, value)
        return fixed

    def information_gain(self, trial: Trial) -> float:
        """Expected information (nats) the trial's outcome gives about the effect CPTs."""
        return expected_information_gain(self.alphas, self.model.structure_, self._fixed(trial), self.outcome_nodes)

    def entropy(self, trial: Trial) -> float:
        """Entropy (nats) of the predicted outcome of the trial."""
        return predictive_entropy(self.model.network_.cpts, self.model.structure_, self._fixed(trial),
                                  self.outcome_nodes)

    def scores(self, candidates: Sequence[Trial], strategy: str) -> np.ndarray:
        """Score of each candidate under ``strategy`` (higher: try it first); shape (n,)."""
        if strategy not in STRATEGIES:
            raise ValueError(f"the parameter strategy must be one of {', '.join(STRATEGIES)}; got {strategy!r}")
        if strategy == "random":
            return np.zeros(len(candidates))
        score = self.information_gain if strategy == "info" else self.entropy
        return np.array([score(t) for t in candidates], dtype=np.float64)

    def effect_distribution(self, action: str, features: Mapping[str, str],
                            average_over: Mapping[str, Sequence[str]] | None = None) -> dict[str, float]:
        """P(Effect | action, features), the model's prediction.

        Parameters
        ----------
        action : str
        features : mapping node -> value
            Some or all of the object features (e.g. only Shape and Size).
        average_over : mapping node -> values, optional
            For each object feature not in ``features``, the values to average over
            with equal weight (default: all its values). The features are the
            experimenter's choice, not drawn from the robot's own experience, so
            they are averaged, not weighted by how often the robot chose them.

        Returns
        -------
        dict concept -> probability
        """
        schema = self.data.schema
        average_over = dict(average_over or {})
        rest = [n for n in OBJECT_FEATURES if n not in features]
        grids = [average_over.get(n, schema[n].values) for n in rest]
        axis = self.outcome_nodes.index(EFFECT_NODE)
        total = np.zeros(schema[EFFECT_NODE].cardinality)
        combos = list(itertools.product(*grids))
        for combo in combos:
            obj = TableObject(tuple((n, {**features, **dict(zip(rest, combo, strict=True))}[n])
                                    for n in OBJECT_FEATURES))
            joint = outcome_distribution(self.model.network_.cpts, self.model.structure_,
                                         self._fixed(Trial(action, obj)), self.outcome_nodes)
            total += joint.sum(axis=tuple(i for i in range(joint.ndim) if i != axis))
        total /= len(combos)
        return dict(zip(schema[EFFECT_NODE].values, total.tolist(), strict=True))


def choose(scores: np.ndarray, rng: np.random.Generator) -> int:
    """Index of the best score; exact ties (up to :data:`TIE_RTOL`) are broken by ``rng``.

    Examples
    --------
    >>> choose(np.array([0.1, 0.5, 0.5]), np.random.default_rng(0)) in (1, 2)
    True
    """
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim != 1 or len(scores) == 0:
        raise ValueError(f"the parameter scores of choose must be a non-empty vector; got shape {scores.shape}")
    if not np.isfinite(scores).all():
        raise ValueError("the parameter scores of choose must be finite")
    best = scores.max()
    tied = np.flatnonzero(scores >= best - TIE_RTOL * max(abs(best), 1e-300))
    return int(tied[0] if len(tied) == 1 else rng.choice(tied))
