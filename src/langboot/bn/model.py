"""The word-affordance model of the paper: K2/BIC structure, CPTs, inference (eq. 1)."""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from langboot import limits
from langboot._estimator import EstimatorParams
from langboot._frozen import FrozenMapping
from langboot._param_validation import (
    Boolean,
    Constraint,
    InstanceOf,
    Interval,
    Options,
    Parsed,
    SequenceOf,
    validate_params,
)
from langboot.bn import persistence
from langboot.bn.accuracy import own_cells, score_posteriors
from langboot.bn.counting import CompressedData
from langboot.bn.cpt import fit_cpts, soft_word_evidence
from langboot.bn.inference import InferenceEngine, Posterior
from langboot.bn.k2 import k2_search
from langboot.bn.network import BayesNet
from langboot.bn.priors import Prior
from langboot.bn.scores import SCORES
from langboot.bn.structure import Structure
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.data.reading import Reading, read_words
from langboot.data.schema import NON_STOCHASTIC_NODES, QUERY_NODES, Schema
from langboot.data.vocabulary import normalize, tokenize
from langboot.errors import NotFittedError

if TYPE_CHECKING:
    from langboot.bn.refusal import RefusalCalibration

#: The model file version written (:mod:`langboot.bn.persistence`).
FORMAT_VERSION = persistence.FORMAT_VERSION
#: The paper's priors (docs/method.md#priors). Priors are frozen, so sharing them is safe.
PAPER_AFFORDANCE_PRIOR = Prior.bdeu(1.0)
PAPER_WORD_PRIOR = Prior.ml()


@dataclass(frozen=True)
class WordEvidence(Reading):
    """The words of an utterance as a model hears them (:class:`langboot.data.reading.Reading`).

    :meth:`from_text` keeps the paper's reading: only vocabulary words, nothing mapped.
    :meth:`WordAffordanceModel.words` reads with the lexicon too (docs/language.md).
    """

    @classmethod
    def from_text(cls, text: str | Sequence[str], vocabulary: Sequence[str]) -> WordEvidence:
        """Split an utterance (text or words) into vocabulary words and the rest, each once, in order.

        Examples
        --------
        >>> e = WordEvidence.from_text("Rises the yellow ball, please", ("rises", "yellow", "ball"))
        >>> e.words, e.out_of_vocabulary
        (('rises', 'yellow', 'ball'), ('the', 'please'))
        """
        tokens = tokenize(text) if isinstance(text, str) else [normalize(t) for t in text]
        vocab = set(vocabulary)
        words = tuple(dict.fromkeys(t for t in tokens if t in vocab))
        oov = tuple(dict.fromkeys(t for t in tokens if t not in vocab))
        return cls(words, oov, ignored=oov)

    @classmethod
    def read(cls, text: str | Sequence[str], vocabulary: Sequence[str]) -> WordEvidence:
        """Read an utterance with the lexicon (:func:`langboot.data.reading.read_words`)."""
        r = read_words(text, vocabulary)
        return cls(r.words, r.out_of_vocabulary, r.groups, r.mapped, r.ignored, r.suggestions)


def disjunction_terms(
    words: Sequence[str], groups: Sequence[Sequence[str]]
) -> tuple[tuple[int, tuple[str, ...]], ...]:
    """The signed word sets whose sum gives p(X, words, at least one word of each group).

    By inclusion-exclusion, "at least one word of G was said" is the signed sum, over the
    non-empty subsets S of G, of "every word of S was said", with sign +1 for odd and
    -1 for even subsets; the product over the groups expands into one hard-evidence
    query per choice of subsets, with the product of their signs. Exact for any model,
    also where a maximum-likelihood CPT row is all zeros: each term is the paper's hard
    evidence w = 1.

    Returns
    -------
    tuple of (sign, words)
        ``sign`` is +1 or -1; ``words`` the words given hard evidence in that term.

    Raises
    ------
    LimitExceededError
        If there would be more terms than the ``max_evidence_terms`` limit.

    Examples
    --------
    >>> disjunction_terms(["ball"], [["taps", "tapped"]])
    ((1, ('ball', 'taps')), (1, ('ball', 'tapped')), (-1, ('ball', 'taps', 'tapped')))
    """
    import itertools

    n = 1
    for g in groups:
        n *= 2 ** len(g) - 1
    limits.check("max_evidence_terms", n, "evidence terms of an utterance with word families")
    per_group = [
        [(-1 if len(s) % 2 == 0 else 1, s) for k in range(1, len(g) + 1) for s in itertools.combinations(g, k)]
        for g in groups
    ]
    out = []
    for choice in itertools.product(*per_group):
        sign = 1
        said = list(words)
        for sg, s in choice:
            sign *= sg
            said += s
        out.append((sign, tuple(dict.fromkeys(said))))
    return tuple(out)


def combine_terms(signs: np.ndarray, post: Posterior) -> Posterior:
    """One posterior from the signed terms of :func:`disjunction_terms` (one query each in ``post``).

    The joint p(X, evidence) is the signed sum of each term's posterior times its
    evidence probability; negative cells (rounding errors of a sum that is exactly
    non-negative) become 0. The result is normalised; all zeros when the evidence is
    impossible.
    """
    z = np.asarray(post.evidence_probability, dtype=np.float64)
    joint = np.maximum(np.tensordot(signs * z, post.probabilities, axes=1), 0.0)
    total = float(joint.sum())
    probs = joint / total if total > 0 else np.zeros_like(joint)
    return Posterior(post.targets, probs[None], np.array([total]), post.labels)


@functools.lru_cache(maxsize=64)
def word_evidence(
    utterances: tuple[str | tuple[str, ...], ...], vocabulary: tuple[str, ...]
) -> Mapping[str, np.ndarray]:
    """Hard evidence per word node for a batch of utterances: 1 where said, -1 (none) elsewhere.

    Only words said in at least one utterance appear. Cached, because evaluation asks
    for the same instructions after every training; so the result is immutable (a
    read-only mapping of read-only arrays): a caller cannot change a later answer.
    """
    pos = {w: k for k, w in enumerate(vocabulary)}
    present = np.zeros((len(utterances), len(vocabulary)), dtype=bool)
    for i, u in enumerate(utterances):
        for w in WordEvidence.from_text(u, vocabulary).words:
            present[i, pos[w]] = True
    out = {}
    for k, w in enumerate(vocabulary):
        if present[:, k].any():
            col = np.where(present[:, k], 1, -1)
            col.flags.writeable = False
            out[w] = col
    return FrozenMapping(out)


class WordAffordanceModel(EstimatorParams):
    """Words linked to actions, object features and effects in one Bayesian network.

    Structure by K2 (docs/method.md#k2) in the schema's node order: the non-stochastic
    nodes (Action, Color, Shape, Size) get no parents; the other affordance nodes pick
    parents among earlier affordance nodes; each word picks parents among the affordance
    nodes only. Parameters by docs/method.md#parameters.

    A scikit-learn style estimator (see :mod:`langboot._estimator`): the constructor
    only stores its keyword arguments; they are checked by :meth:`fit` against one
    declarative table (``_parameter_constraints``, also used for the settings read from
    model and BIF files), and ``fit`` records the settings it used in ``settings_``;
    :func:`sklearn.base.clone`, ``get_params``/``set_params`` and
    :func:`sklearn.utils.validation.check_is_fitted` work. ``fit(X)`` takes descriptions
    (a :class:`Dataset`, which scikit-learn can split by rows) and :meth:`score` gives the
    soft accuracy on judged instructions or held-out descriptions, so
    :func:`sklearn.metrics.check_scoring` and
    :func:`sklearn.model_selection.cross_val_score` work (docs/estimator.md). A fitted
    model is immutable in effect: every array it returns is read-only and changing its
    parameters afterwards changes nothing until the next ``fit``.

    Parameters
    ----------
    with_affordances : bool
        ``False`` is the paper's baseline: no arcs among affordance nodes and at most one
        affordance parent per word.
    structure_score : {"bic", "bdeu", "k2"}
        Family score of the structure search (the paper: BIC). Not ``score``: that is the
        name of the method scikit-learn calls (:meth:`score`).
    affordance_prior : Prior or str
        CPT prior of affordance nodes (the paper: BDeu, ESS 1). A string is read by
        :meth:`Prior.parse` (``"bdeu:1"``, ``"ml"``, ``"dirichlet:0.5"``); strings as
        defaults keep the constructor's defaults immutable values, as scikit-learn asks.
    word_prior : Prior or str
        CPT prior of word nodes (the paper: ``"ml"``, maximum likelihood with all-zero
        rows for unseen parent configurations; ``Prior.dirichlet(a)`` or
        ``Prior.bdeu(ess)`` smooth them).
    max_fan_in : int
        Fan-in limit of the affordance nodes and, with affordances, of the words.
    ess : float
        Equivalent sample size of the BDeu structure score.
    non_stochastic : sequence of str
        Affordance nodes that never get parents.

    Attributes
    ----------
    settings_ : mapping
        The parameters ``fit`` used (validated; read-only). Saved with the model.
    schema_ : Schema
    structure_ : Structure
    network_ : BayesNet
        Read-only CPTs.
    n_examples_ : int
    trained_on_confidences_ : bool
        ``fit`` was given ``word_confidences``.
    refusal_ : RefusalCalibration or None
        The refusal threshold (:meth:`calibrate_refusal`); None until calibrated.

    Examples
    --------
    Two actions; tapping makes the object move, and the descriptions say so:

    >>> from langboot.data import Dataset, Schema, Variable
    >>> schema = Schema((Variable("Action", "affordance", ("grasp", "tap")),
    ...                  Variable("ObjVel", "affordance", ("slow", "fast")),
    ...                  Variable.word("grasps"), Variable.word("rolls")))
    >>> rows = [[0, 0, 1, 0]] * 40 + [[1, 1, 0, 1]] * 40 + [[1, 0, 0, 0]] * 20
    >>> model = WordAffordanceModel().fit(Dataset(schema, rows))
    >>> model.structure_.parents_of("rolls"), model.structure_.parents_of("grasps")
    (('ObjVel',), ('Action',))
    >>> model.posterior(["Action"], words="the ball rolls").probabilities.round(3)
    array([[0.006, 0.994]])
    """

    #: What each hyperparameter may be (any one constraint of its list), as in
    #: scikit-learn's ``_parameter_constraints``: checked by :meth:`fit` and by every
    #: reader of stored settings (:mod:`langboot.bn.persistence`). The first constraint
    #: a value satisfies gives its canonical form (a prior's string becomes a Prior).
    _parameter_constraints: ClassVar[dict[str, list[Constraint]]] = {
        "with_affordances": [Boolean()],
        "structure_score": [Options(tuple(SCORES))],
        "affordance_prior": [
            InstanceOf(Prior, "a Prior"),
            Parsed(Prior.parse, "a str in Prior.parse's notation ('ml', 'bdeu:1', 'dirichlet:0.5')"),
        ],
        "word_prior": [
            InstanceOf(Prior, "a Prior"),
            Parsed(Prior.parse, "a str in Prior.parse's notation ('ml', 'bdeu:1', 'dirichlet:0.5')"),
        ],
        "max_fan_in": [Interval("int", 0, None, closed="left")],
        "ess": [Interval("real", 0, None, closed="neither")],
        "non_stochastic": [SequenceOf(str, "a sequence of node names (not a str)")],
    }

    def __init__(
        self,
        *,
        with_affordances: bool = True,
        structure_score: str = "bic",
        affordance_prior: Prior | str = "bdeu:1",
        word_prior: Prior | str = "ml",
        max_fan_in: int = 10,
        ess: float = 1.0,
        non_stochastic: Sequence[str] = NON_STOCHASTIC_NODES,
    ) -> None:
        self.with_affordances = with_affordances
        self.structure_score = structure_score
        self.affordance_prior = affordance_prior
        self.word_prior = word_prior
        self.max_fan_in = max_fan_in
        self.ess = ess
        self.non_stochastic = non_stochastic

    # -- settings ---------------------------------------------------------------------
    def _validated_params(self) -> dict[str, Any]:
        """The parameters, checked against ``_parameter_constraints`` (scikit-learn style: at
        fit time), as immutable canonical values, in the table's order.

        Raises
        ------
        InvalidParameterError
            ``the parameter X of WordAffordanceModel must be Z; got W instead``.
        """
        table = self._parameter_constraints
        return validate_params(type(self).__name__, table, {name: getattr(self, name) for name in table})

    @classmethod
    def from_params(cls, params: Mapping) -> WordAffordanceModel:
        """An unfitted model from JSON settings (as written in a model file's ``settings``).

        Raises
        ------
        ModelFormatError
            Naming the invalid setting.
        """
        return cls(**persistence.settings_from_json(cls, params))

    def priors(self, schema: Schema) -> dict[str, Prior]:
        """CPT prior of every node of ``schema`` under the current parameters."""
        return self._priors(schema, self._validated_params())

    def candidates(self, schema: Schema) -> tuple[dict[str, tuple[str, ...]], dict[str, int]]:
        """Candidate parents and fan-in limits of every node (docs/method.md#candidates)."""
        return self._candidates(schema, self._validated_params())

    @staticmethod
    def _priors(schema: Schema, params: Mapping[str, Any]) -> dict[str, Prior]:
        aff, word = params["affordance_prior"], params["word_prior"]
        return {v.name: aff if v.kind == "affordance" else word for v in schema}

    @staticmethod
    def _candidates(
        schema: Schema, params: Mapping[str, Any]
    ) -> tuple[dict[str, tuple[str, ...]], dict[str, int]]:
        aff = schema.affordance_names
        with_aff, fan_in, fixed = params["with_affordances"], params["max_fan_in"], params["non_stochastic"]
        cands: dict[str, tuple[str, ...]] = {}
        fan: dict[str, int] = {}
        for i, name in enumerate(aff):
            if with_aff and name not in fixed:
                cands[name] = tuple(a for a in aff[:i] if a != name)
                fan[name] = fan_in
        for w in schema.word_names:
            cands[w] = aff
            fan[w] = fan_in if with_aff else 1
        return cands, fan

    # -- fitting ----------------------------------------------------------------------
    @staticmethod
    def _check_dataset(dataset: Any, method: str) -> Dataset:
        if not isinstance(dataset, Dataset):
            raise ValueError(
                f"the parameter dataset of WordAffordanceModel.{method} must be a langboot Dataset; "
                f"got {type(dataset).__name__} instead"
            )
        if not dataset.schema.affordance_names:
            raise ValueError("the dataset has no affordance nodes")
        if len(dataset) == 0:
            raise ValueError("cannot fit on an empty dataset")
        return dataset

    def fit(
        self, dataset: Dataset, y: None = None, *, word_confidences: np.ndarray | None = None,
    ) -> WordAffordanceModel:
        """Learn structure and parameters.

        Parameters
        ----------
        dataset : Dataset
            The descriptions: scikit-learn's ``X`` (cross-validation splits it by rows,
            see :meth:`score`).
        y : None
            Ignored: the words and the affordances are both columns of ``dataset``.
            Present for scikit-learn's API.
        word_confidences : ndarray of shape (n_examples, n_words), optional
            Probability that each word was said (e.g. recognizer posteriors) used as soft
            observations of the word nodes instead of the dataset's 0/1 presence: counts
            become expected counts. Every value must be a number in [0, 1] (no NaN).

        Returns
        -------
        self
        """
        params = self._validated_params()
        dataset = self._check_dataset(dataset, "fit")
        schema = dataset.schema
        soft = None
        if word_confidences is not None:
            soft = soft_word_evidence(word_confidences, dataset, "WordAffordanceModel.fit")
        cands, fan = self._candidates(schema, params)
        priors = self._priors(schema, params)
        # One table of counts (affordance configurations x every node's values) for the
        # whole structure search and every CPT.
        table = CompressedData(dataset.data, schema.indices(schema.affordance_names), schema.cardinalities)
        structure = k2_search(
            dataset.data,
            schema,
            candidates=cands,
            max_fan_in=fan,
            priors=priors,
            score=params["structure_score"],
            ess=params["ess"],
            soft=soft,
            table=table,
        )
        assert isinstance(structure, Structure)
        cpts = fit_cpts(dataset.data, schema, structure, priors, soft=soft, table=table)
        self._set_network(BayesNet._from_fitted(schema, structure, cpts), len(dataset), params, soft is not None)
        return self

    def score(self, X: Instructions | Dataset, y: None = None) -> float:
        """Soft prediction accuracy: the mean posterior mass on the compatible actions and objects.

        This is the method scikit-learn's tools call (:func:`sklearn.metrics.check_scoring`,
        :func:`sklearn.model_selection.cross_val_score`; docs/estimator.md).

        Parameters
        ----------
        X : Instructions or Dataset
            Judged instructions (:class:`~langboot.data.instructions.Instructions`): the
            paper's soft accuracy, the same number as
            :func:`langboot.evaluation.evaluate` ``(model, X).soft``. Or descriptions (a
            :class:`Dataset` of the model's schema, e.g. the held-out fold of a
            cross-validation): each description is an instruction whose only compatible
            action and object are those of its own experiment
            (:func:`langboot.bn.accuracy.own_cells`).
        y : None
            Ignored (the judgements are part of ``X``).

        Returns
        -------
        float in [0, 1]

        Raises
        ------
        NotFittedError
            Before :meth:`fit`.
        ValueError
            For an empty ``X``, another type, or descriptions of another schema.
        """
        self._check_fitted()
        if isinstance(X, Instructions | Dataset) and len(X) == 0:
            raise ValueError("the parameter X of WordAffordanceModel.score holds no instructions")
        if isinstance(X, Instructions):
            post = self.posterior_batch(QUERY_NODES, list(X.texts))
            compatible = X.compatible_masks(self.schema_, QUERY_NODES)
        elif isinstance(X, Dataset):
            if X.schema != self.schema_:
                raise ValueError("the parameter X of WordAffordanceModel.score must be descriptions of the "
                                 "model's schema")
            words = self.schema_.word_names
            evidence = {w: np.where(col == 1, 1, -1) for w, col in zip(words, X.word_matrix.T, strict=True)}
            post = self.posterior_batch(QUERY_NODES, [""] * len(X), evidence=evidence)
            compatible = own_cells(X, QUERY_NODES)
        else:
            raise ValueError(
                "the parameter X of WordAffordanceModel.score must be judged Instructions or a Dataset of "
                f"descriptions; got {type(X).__name__} instead"
            )
        soft, _ = score_posteriors(post.probabilities, compatible)
        return float(soft.mean())

    def fit_parameters(self, dataset: Dataset, structure: Structure) -> WordAffordanceModel:
        """Fit only the parameters (CPTs), on a given structure; returns ``self``.

        The structure search of :meth:`fit` is skipped, so ``with_affordances``,
        ``structure_score``, ``max_fan_in``, ``ess`` and ``non_stochastic`` play no part (they are
        still recorded in ``settings_``); the priors do.
        """
        params = self._validated_params()
        dataset = self._check_dataset(dataset, "fit_parameters")
        if not isinstance(structure, Structure):
            raise ValueError(
                "the parameter structure of WordAffordanceModel.fit_parameters must be a Structure; "
                f"got {type(structure).__name__} instead"
            )
        cpts = fit_cpts(dataset.data, dataset.schema, structure, self._priors(dataset.schema, params))
        self._set_network(BayesNet(dataset.schema, structure, cpts), len(dataset), params, False)
        return self

    def _set_network(self, net: BayesNet, n: int, params: Mapping[str, Any], on_confidences: bool) -> None:
        self.settings_ = FrozenMapping(params)
        self.network_ = net
        self.structure_ = net.structure
        self.schema_ = net.schema
        self.n_examples_ = n
        self.trained_on_confidences_ = bool(on_confidences)
        # A new network invalidates the refusal threshold calibrated for the old one.
        self.refusal_: RefusalCalibration | None = None
        # Built by the first query (see engine): training does not pay for inference.
        self._engine: InferenceEngine | None = None

    def calibrate_refusal(
        self, dataset: Dataset, *, false_refusal_rate: float = 0.02, n_folds: int = 5, seed: int = 0,
    ) -> WordAffordanceModel:
        """Calibrate the threshold below which requests are refused (docs/refusal.md); returns ``self``.

        Sets ``refusal_`` (:class:`~langboot.bn.refusal.RefusalCalibration`) from held-out
        descriptions of ``dataset``, the data the model was fitted on: nothing else is seen.
        Saved with the model.

        Parameters
        ----------
        dataset : Dataset
        false_refusal_rate : float in [0, 1)
            The share of the robot's own held-out descriptions that the threshold refuses.
        n_folds : int
        seed : int
        """
        from langboot.bn.refusal import calibrate

        self._check_fitted()
        dataset = self._check_dataset(dataset, "calibrate_refusal")
        if dataset.schema != self.schema_:
            raise ValueError("the parameter dataset of calibrate_refusal must have the model's schema")
        self.refusal_ = calibrate(self, dataset, false_refusal_rate=false_refusal_rate, n_folds=n_folds,
                                  seed=seed)
        return self

    def with_experience(self, dataset: Dataset, experiences: Dataset, *, weight: int = 1) -> WordAffordanceModel:
        """A copy whose affordance CPTs also count new experiences; the rest is this model.

        The robot's own executed actions teach it what its actions do (a missed grasp of a
        big object), but come without descriptions: the affordance nodes' CPTs are refitted,
        on the structure already learned, from the affordance columns of ``dataset`` (the
        data the model was trained on) plus ``experiences``, each counted ``weight`` times
        (the descriptions per experience in ``dataset``, so that one new experience weighs
        as much as one old one). The word CPTs and the structure are kept; so is the
        refusal calibration, whose likelihoods follow the new affordance CPTs.

        Parameters
        ----------
        dataset : Dataset
            The training data (the model's schema).
        experiences : Dataset
            Over the affordance nodes only (``Experiments.dataset``).
        weight : int >= 1
        """
        self._check_fitted()
        dataset = self._check_dataset(dataset, "with_experience")
        aff = self.schema_.affordance_names
        if tuple(experiences.schema.names) != tuple(aff):
            raise ValueError("the parameter experiences of with_experience must hold the affordance nodes "
                             f"{', '.join(aff)}, in that order")
        if isinstance(weight, bool) or not isinstance(weight, int) or weight < 1:
            raise ValueError(f"the parameter weight of with_experience must be a positive integer; got {weight!r}")
        rows = np.concatenate([dataset.columns(aff), np.repeat(experiences.data, weight, axis=0)])
        sub = self.schema_.subschema(aff)
        structure = Structure.from_parents({n: self.structure_.parents_of(n) for n in aff}, sub)
        params = dict(self.settings_)
        cpts = dict(self.network_.cpts)
        cpts.update(fit_cpts(rows, sub, structure, self._priors(sub, params)))
        out = type(self)(**self.get_params())
        out._set_network(BayesNet(self.schema_, self.structure_, cpts), self.n_examples_ + len(experiences) * weight,
                         params, self.trained_on_confidences_)
        out.refusal_ = self.refusal_
        return out

    def _check_fitted(self) -> None:
        if not hasattr(self, "network_"):
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet; call fit(dataset) or load a model file"
            )

    def __sklearn_is_fitted__(self) -> bool:
        return hasattr(self, "network_")

    @property
    def engine(self) -> InferenceEngine:
        """The exact inference engine of the fitted network.

        Raises
        ------
        NotFittedError
            Before :meth:`fit`.
        """
        self._check_fitted()
        engine = getattr(self, "_engine", None)
        if engine is None or engine.net is not self.network_:
            # Two threads may both build it: the same engine, so either one is right.
            engine = self._engine = InferenceEngine(self.network_)
        return engine

    @property
    def vocabulary(self) -> tuple[str, ...]:
        """The word nodes, in schema order.

        Raises
        ------
        NotFittedError
            Before :meth:`fit`.
        """
        self._check_fitted()
        return self.schema_.word_names

    # -- inference --------------------------------------------------------------------
    def words(self, text: str | Sequence[str]) -> WordEvidence:
        """Read an utterance: its vocabulary words, the families its other known forms stand
        for, and the words it ignores, with suggestions (docs/language.md).

        A form outside the vocabulary that the lexicon knows ("tap", "pick up", "lifted")
        stands for every word of its family that this model has: the evidence is that at
        least one of them was said (see :meth:`posterior_words`, docs/language.md#disjunction).
        """
        return WordEvidence.read(text, self.vocabulary)

    def posterior(
        self,
        targets: Sequence[str],
        *,
        words: str | Sequence[str] = (),
        evidence: Mapping[str, str | int] | None = None,
        soft_evidence: Mapping[str, Sequence[float]] | None = None,
    ) -> Posterior:
        """Posterior over ``targets`` given words said (hard evidence w = 1, docs/method.md#evidence).

        Words are read by :meth:`words`: forms outside the vocabulary that stand for a
        family of words enter as "at least one of them was said" (:meth:`posterior_words`).

        Returns
        -------
        Posterior
            One query; read-only arrays, labelled with the targets' values.
        """
        self._check_fitted()
        return self.posterior_words(targets, self.words(words), evidence=evidence, soft_evidence=soft_evidence)

    def posterior_words(
        self,
        targets: Sequence[str],
        reading: Reading,
        *,
        evidence: Mapping[str, str | int] | None = None,
        soft_evidence: Mapping[str, Sequence[float]] | None = None,
    ) -> Posterior:
        """Posterior over ``targets`` given a reading: hard evidence on its words and, for
        each of its groups, the evidence that at least one word of the group was said.

        The disjunctions are exact: p(X, words, groups) is the signed sum of the
        hard-evidence queries of :func:`disjunction_terms`, computed in one batch; the
        posterior is that sum normalised, its ``evidence_probability`` the normalising
        constant. Without groups this is one hard-evidence query, as in the paper.

        Raises
        ------
        LimitExceededError
            If the groups need more terms than the ``max_evidence_terms`` limit.
        """
        self._check_fitted()
        ev: dict[str, str | int] = dict(evidence or {})
        if not reading.groups:
            for w in reading.words:
                ev[w] = 1
            return self.engine.query(targets, ev, soft_evidence)
        terms = disjunction_terms(reading.words, reading.groups)
        B = len(terms)
        batch: dict[str, np.ndarray] = {k: np.array([self.schema_.encode(k, v) if isinstance(v, str) else int(v)] * B)
                                        for k, v in ev.items()}
        for w in dict.fromkeys(w for _, t in terms for w in t):
            batch[w] = np.array([1 if w in t else -1 for _, t in terms])
        soft = {k: np.repeat(np.asarray(v, dtype=np.float64)[None, :], B, axis=0)
                for k, v in (soft_evidence or {}).items()}
        post = self.engine.query_batch(targets, batch, soft, n_queries=B)
        return combine_terms(np.array([sg for sg, _ in terms], dtype=np.float64), post)

    def posterior_batch(
        self,
        targets: Sequence[str],
        utterances: Sequence[str | Sequence[str]],
        *,
        evidence: Mapping[str, np.ndarray] | None = None,
        word_confidences: np.ndarray | None = None,
    ) -> Posterior:
        """Posteriors for many utterances in one contraction.

        Parameters
        ----------
        utterances : sequence of str or word lists, length B
            Words said; vocabulary words become hard evidence w = 1, others are ignored
            (report them with :meth:`words`).
        evidence : mapping node -> int array of shape (B,), optional
            Extra hard evidence (-1 = none).
        word_confidences : ndarray of shape (B, n_words), optional
            Instead of hard presence, the probability ``c`` that each word was said
            (e.g. recognizer word posteriors; NaN = no evidence on that word). Each word
            enters as soft evidence with likelihood ``[1 - c, 1]``: with probability
            ``c`` the word was said (hard evidence w = 1), otherwise nothing is known of
            it (marginalised), which keeps the paper's convention that words not said
            are not evidence of absence (docs/method.md#soft-evidence). ``c = 1`` is the hard case.

        Returns
        -------
        Posterior
            B queries; read-only arrays, labelled with the targets' values.
        """
        self._check_fitted()
        B = len(utterances)
        ev = {k: np.asarray(v) for k, v in (evidence or {}).items()}
        soft: dict[str, np.ndarray] = {}
        vocab = self.vocabulary
        if word_confidences is not None:
            c = np.asarray(word_confidences, dtype=np.float64)
            if c.shape != (B, len(vocab)):
                raise ValueError(f"word_confidences must have shape {(B, len(vocab))}; got {c.shape}")
            if ((c < 0) | (c > 1)).any():
                raise ValueError("word_confidences must lie in [0, 1] (or be NaN for no evidence)")
            for k, w in enumerate(vocab):
                col = np.nan_to_num(c[:, k], nan=0.0)
                if not col.any():
                    continue
                soft[w] = np.stack([1 - col, np.ones(B)], axis=1)
        else:
            key = tuple(u if isinstance(u, str) else tuple(u) for u in utterances)
            ev = {**word_evidence(key, vocab), **ev}
        return self.engine.query_batch(targets, ev, soft, n_queries=B)

    # -- persistence (langboot.bn.persistence) -----------------------------------------
    def to_dict(self) -> dict:
        """The fitted model as JSON values (its settings are the ones ``fit`` used).

        See :func:`langboot.bn.persistence.model_to_dict`.
        """
        return persistence.model_to_dict(self)

    @classmethod
    def from_dict(cls, d: Mapping) -> WordAffordanceModel:
        """The model of :meth:`to_dict` (a model file's content), checked.

        See :func:`langboot.bn.persistence.model_from_dict`.

        Raises
        ------
        ModelFormatError
            If it is not a langboot model, has a ``format_version`` this langboot does not
            read, or an invalid field (named in the message).
        """
        return persistence.model_from_dict(cls, d)

    def to_bif(self, name: str = "langboot") -> str:
        """The network as BIF text, for pgmpy and pyAgrum (see :mod:`langboot.bn.bif`).

        Unseen parent configurations become constraint nodes: add
        :meth:`bif_evidence` to every query there to get this model's posteriors. The
        settings are written as ``langboot_*`` properties
        (:func:`langboot.bn.persistence.model_to_bif`).
        """
        self._check_fitted()
        return persistence.model_to_bif(self, name)

    def bif_evidence(self) -> dict[str, str]:
        """The evidence that the BIF export needs in every query (constraint node -> ``"seen"``)."""
        from langboot.bn.bif import bif_evidence

        self._check_fitted()
        return bif_evidence(self)

    def write_bif(self, path: str | Path, name: str = "langboot") -> None:
        """Write :meth:`to_bif` to ``path`` (atomically)."""
        self._check_fitted()
        persistence.write_model_bif(self, path, name)

    @classmethod
    def from_bif(cls, path: str | Path) -> WordAffordanceModel:
        """A fitted model from a BIF file (:func:`langboot.bn.persistence.model_from_bif`).

        The settings, number of examples and confidence flag come from the
        ``langboot_*`` properties that :meth:`to_bif` writes; a file from another tool
        has none, and gets the constructor's defaults as settings and
        ``n_examples_ = 0``.

        Raises
        ------
        DataFormatError
            Malformed file (with file and line) or invalid langboot property.
        """
        return persistence.model_from_bif(cls, path)

    def save(self, path: str | Path) -> None:
        """Write the model as JSON (atomically; :func:`langboot.bn.persistence.save_model`)."""
        persistence.save_model(self, path)

    @classmethod
    def load(cls, path: str | Path) -> WordAffordanceModel:
        """Read a model file written by :meth:`save` (JSON; never unpickled or evaluated).

        Files of every format version in
        :data:`langboot.bn.persistence.READABLE_VERSIONS` are read.

        Raises
        ------
        ModelFormatError
            For a missing, non-regular, non-JSON or invalid file.
        LimitExceededError
            For a file, nesting depth or network over a :mod:`langboot.limits` limit.
        """
        return persistence.load_model(cls, path)
