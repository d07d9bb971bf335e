"""The word-affordance model of the paper: K2/BIC structure, CPTs, inference (eq. 1)."""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import langboot
from langboot import limits
from langboot._estimator import EstimatorParams
from langboot._frozen import FrozenMapping
from langboot._io import write_text_atomic
from langboot.bn.counting import CompressedData
from langboot.bn.cpt import fit_cpts, soft_word_evidence
from langboot.bn.inference import InferenceEngine, Posterior
from langboot.bn.k2 import k2_search
from langboot.bn.network import BayesNet
from langboot.bn.priors import Prior
from langboot.bn.scores import SCORES
from langboot.bn.structure import Structure
from langboot.data.dataset import Dataset
from langboot.data.reading import Reading, read_words
from langboot.data.schema import NON_STOCHASTIC_NODES, Schema
from langboot.data.vocabulary import normalize, tokenize
from langboot.errors import LimitExceededError, ModelFormatError, NotFittedError

if TYPE_CHECKING:
    from langboot.bn.refusal import RefusalCalibration

FORMAT_VERSION = 1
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
    only stores its keyword arguments; they are checked by :meth:`fit`, which records
    the settings it used in ``settings_``; :func:`sklearn.base.clone`,
    ``get_params``/``set_params`` and :func:`sklearn.utils.validation.check_is_fitted`
    work. A fitted model is immutable in effect: every array it returns is read-only
    and changing its parameters afterwards changes nothing until the next ``fit``.

    Parameters
    ----------
    with_affordances : bool
        ``False`` is the paper's baseline: no arcs among affordance nodes and at most one
        affordance parent per word.
    score : {"bic", "bdeu", "k2"}
        Family score of the structure search (the paper: BIC).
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

    def __init__(
        self,
        *,
        with_affordances: bool = True,
        score: str = "bic",
        affordance_prior: Prior | str = "bdeu:1",
        word_prior: Prior | str = "ml",
        max_fan_in: int = 10,
        ess: float = 1.0,
        non_stochastic: Sequence[str] = NON_STOCHASTIC_NODES,
    ) -> None:
        self.with_affordances = with_affordances
        self.score = score
        self.affordance_prior = affordance_prior
        self.word_prior = word_prior
        self.max_fan_in = max_fan_in
        self.ess = ess
        self.non_stochastic = non_stochastic

    # -- settings ---------------------------------------------------------------------
    def _validated_params(self) -> dict[str, Any]:
        """The parameters, checked (scikit-learn style: at fit time), as immutable values."""
        if self.score not in SCORES:
            raise ValueError(
                f"the parameter score of WordAffordanceModel must be one of {', '.join(SCORES)}; "
                f"got {self.score!r} instead"
            )
        if isinstance(self.max_fan_in, bool) or not isinstance(self.max_fan_in, int) or self.max_fan_in < 0:
            raise ValueError(
                "the parameter max_fan_in of WordAffordanceModel must be a non-negative int; "
                f"got {self.max_fan_in!r} instead"
            )
        priors = {}
        for name in ("affordance_prior", "word_prior"):
            value = getattr(self, name)
            try:
                priors[name] = Prior.parse(value) if isinstance(value, str) else value
            except ValueError as exc:
                raise ValueError(f"the parameter {name} of WordAffordanceModel: {exc}") from None
            if not isinstance(priors[name], Prior):
                raise ValueError(
                    f"the parameter {name} of WordAffordanceModel must be a Prior (or a string such as 'bdeu:1'); "
                    f"got {value!r} instead"
                )
        if not isinstance(self.with_affordances, bool | np.bool_):
            raise ValueError(
                "the parameter with_affordances of WordAffordanceModel must be a bool; "
                f"got {self.with_affordances!r} instead"
            )
        if isinstance(self.ess, bool) or not isinstance(self.ess, int | float) or not 0 < self.ess < np.inf:
            raise ValueError(
                f"the parameter ess of WordAffordanceModel must be a positive finite number; got {self.ess!r} instead"
            )
        ns = self.non_stochastic
        if isinstance(ns, str) or not isinstance(ns, Sequence) or not all(isinstance(n, str) for n in ns):
            raise ValueError(
                "the parameter non_stochastic of WordAffordanceModel must be a sequence of node names; "
                f"got {ns!r} instead"
            )
        return {
            "with_affordances": bool(self.with_affordances),
            "score": self.score,
            "affordance_prior": priors["affordance_prior"],
            "word_prior": priors["word_prior"],
            "max_fan_in": int(self.max_fan_in),
            "ess": float(self.ess),
            "non_stochastic": tuple(ns),
        }

    @staticmethod
    def _params_to_dict(params: Mapping[str, Any]) -> dict:
        """Validated parameters as JSON values (the ``settings`` of a model file)."""
        return {
            "with_affordances": params["with_affordances"],
            "score": params["score"],
            "affordance_prior": params["affordance_prior"].to_dict(),
            "word_prior": params["word_prior"].to_dict(),
            "max_fan_in": params["max_fan_in"],
            "ess": params["ess"],
            "non_stochastic": list(params["non_stochastic"]),
        }

    @classmethod
    def from_params(cls, params: Mapping) -> WordAffordanceModel:
        """An unfitted model from JSON settings (as written in a model file's ``settings``)."""
        return cls(
            with_affordances=bool(params["with_affordances"]),
            score=params["score"],
            affordance_prior=Prior.from_dict(params["affordance_prior"]),
            word_prior=Prior.from_dict(params["word_prior"]),
            max_fan_in=int(params["max_fan_in"]),
            ess=float(params.get("ess", 1.0)),
            non_stochastic=tuple(params.get("non_stochastic", NON_STOCHASTIC_NODES)),
        )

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

    def fit(self, dataset: Dataset, *, word_confidences: np.ndarray | None = None) -> WordAffordanceModel:
        """Learn structure and parameters.

        Parameters
        ----------
        dataset : Dataset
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
            score=params["score"],
            ess=params["ess"],
            soft=soft,
            table=table,
        )
        assert isinstance(structure, Structure)
        cpts = fit_cpts(dataset.data, schema, structure, priors, soft=soft, table=table)
        self._set_network(BayesNet._from_fitted(schema, structure, cpts), len(dataset), params, soft is not None)
        return self

    def fit_parameters(self, dataset: Dataset, structure: Structure) -> WordAffordanceModel:
        """Fit only the parameters (CPTs), on a given structure; returns ``self``.

        The structure search of :meth:`fit` is skipped, so ``with_affordances``,
        ``score``, ``max_fan_in``, ``ess`` and ``non_stochastic`` play no part (they are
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

    # -- persistence ------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The fitted model as JSON values (its settings are the ones ``fit`` used)."""
        self._check_fitted()
        d = {
            "format": "langboot-model",
            "format_version": FORMAT_VERSION,
            "langboot_version": langboot.__version__,
            "settings": self._params_to_dict(self.settings_),
            "training": {
                "n_examples": self.n_examples_,
                "word_confidences": self.trained_on_confidences_,
            },
        }
        d.update(self.network_.to_dict())
        refusal = getattr(self, "refusal_", None)
        if refusal is not None:
            d["refusal"] = refusal.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> WordAffordanceModel:
        """The model of :meth:`to_dict` (a model file's content), checked.

        Raises
        ------
        ModelFormatError
            If it is not a langboot model or has another ``format_version``.
        """
        if not isinstance(d, Mapping) or d.get("format") != "langboot-model":
            raise ModelFormatError('not a langboot model (missing "format": "langboot-model")')
        version = d.get("format_version")
        if version != FORMAT_VERSION:
            raise ModelFormatError(
                f"unsupported model format_version {str(version)[:40]} (this langboot reads {FORMAT_VERSION})"
            )
        try:
            for key, kind in (("settings", Mapping), ("training", Mapping), ("schema", list),
                              ("structure", Mapping), ("cpts", Mapping)):
                if not isinstance(d.get(key), kind):
                    what = "an object" if kind is Mapping else "a list"
                    got = "missing" if key not in d else f"a {type(d[key]).__name__}"
                    raise ModelFormatError(f"{key!r} must be {what}; got {got}")
            settings = d["settings"]
            fan = settings.get("max_fan_in")
            if isinstance(fan, bool) or not isinstance(fan, int) or fan < 0:
                raise ModelFormatError(f"settings.max_fan_in must be a non-negative integer; got {str(fan)[:40]}")
            ess = settings.get("ess", 1.0)
            if isinstance(ess, bool) or not isinstance(ess, (int, float)) or not 0 < ess < float("inf"):
                raise ModelFormatError(f"settings.ess must be a finite number > 0; got {str(ess)[:40]}")
            model = cls.from_params(settings)
            model._validated_params()
            net = BayesNet.from_dict(d)
            n = d["training"]["n_examples"]
            if isinstance(n, bool) or not isinstance(n, int) or n < 0:
                raise ModelFormatError(f"training.n_examples must be a non-negative integer; got {str(n)[:40]}")
            model._set_network(
                net, n, model._validated_params(), bool(d["training"].get("word_confidences", False)),
            )
            if d.get("refusal") is not None:
                from langboot.bn.refusal import RefusalCalibration

                model.refusal_ = RefusalCalibration.from_dict(d["refusal"], net)
        except (ModelFormatError, LimitExceededError):
            raise
        except KeyError as exc:
            raise ModelFormatError(f"invalid model file: missing key {exc}") from None
        except (TypeError, ValueError, OverflowError, AttributeError, RecursionError) as exc:
            raise ModelFormatError(f"invalid model file: {str(exc)[:300]}") from None
        return model

    def to_bif(self, name: str = "langboot") -> str:
        """The network as BIF text, for pgmpy and pyAgrum (see :mod:`langboot.bn.bif`).

        Unseen parent configurations become constraint nodes: add
        :meth:`bif_evidence` to every query there to get this model's posteriors.
        """
        from langboot.bn.bif import to_bif

        self._check_fitted()
        return to_bif(self, name)

    def bif_evidence(self) -> dict[str, str]:
        """The evidence that the BIF export needs in every query (constraint node -> ``"seen"``)."""
        from langboot.bn.bif import bif_evidence

        self._check_fitted()
        return bif_evidence(self)

    def write_bif(self, path: str | Path, name: str = "langboot") -> None:
        """Write :meth:`to_bif` to ``path`` (atomically)."""
        write_text_atomic(path, self.to_bif(name))

    @classmethod
    def from_bif(cls, path: str | Path) -> WordAffordanceModel:
        """A fitted model from a BIF file (:func:`langboot.bn.bif.read_bif`).

        The settings, number of examples and confidence flag come from the
        ``langboot_*`` properties that :meth:`to_bif` writes; a file from another tool
        has none, and gets the constructor's defaults as settings and
        ``n_examples_ = 0``.

        Raises
        ------
        DataFormatError
            Malformed file (with file and line) or invalid langboot property.
        """
        from langboot.bn.bif import langboot_settings, read_bif
        from langboot.errors import DataFormatError

        doc = read_bif(path)
        params, n_examples, on_confidences = langboot_settings(doc, path)
        try:
            model = cls(**params)
            settings = model._validated_params()
        except ValueError as exc:
            raise DataFormatError(f"BIF: invalid langboot property ({str(exc)[:300]})", path=path) from None
        model._set_network(doc.network, n_examples, settings, on_confidences)
        return model

    def save(self, path: str | Path) -> None:
        """Write the model as JSON (atomically)."""
        write_text_atomic(path, json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> WordAffordanceModel:
        """Read a model file written by :meth:`save` (JSON; never unpickled or evaluated).

        Raises
        ------
        ModelFormatError
            For a missing, non-regular, non-JSON or invalid file.
        LimitExceededError
            For a file, nesting depth or network over a :mod:`langboot.limits` limit.
        """
        from langboot import limits
        from langboot._io import read_input_text

        path = Path(path)
        text = read_input_text(path, what="model file", error=ModelFormatError)
        try:
            d = json.loads(text)
        except RecursionError:
            raise LimitExceededError(
                "JSON nesting depth", limit="max_json_depth", value="hundreds of levels",
                maximum=limits.get("max_json_depth"), path=path,
            ) from None
        except json.JSONDecodeError as exc:
            raise ModelFormatError(f"{path}: not valid JSON ({exc})") from None
        except ValueError as exc:  # e.g. an integer of thousands of digits
            raise ModelFormatError(f"{path}: not a valid model file ({str(exc)[:200]})") from None
        limits.check("max_json_depth", json_depth(d), "JSON nesting depth", path=path)
        try:
            return cls.from_dict(d)
        except ModelFormatError as exc:
            raise ModelFormatError(f"{path}: {exc}") from None
        except LimitExceededError as exc:
            raise exc.at(path) from None


def json_depth(obj: object) -> int:
    """Nesting depth of parsed JSON (iterative: no recursion on deep input)."""
    depth = 0
    stack: list[tuple[object, int]] = [(obj, 1)]
    while stack:
        o, k = stack.pop()
        if isinstance(o, dict):
            depth = max(depth, k)
            stack.extend((v, k + 1) for v in o.values())
        elif isinstance(o, list):
            depth = max(depth, k)
            stack.extend((v, k + 1) for v in o)
    return depth
