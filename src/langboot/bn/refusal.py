"""How likely a request's words are, and the threshold below which the robot refuses it.

The posterior p(a, F_o | W) that ranks the (action, object) pairs of a table (paper
eq. 2) is normalised over the table's pairs, so it is close to 1 for the only object
the words pick out, whatever the effect words say. Whether a request can be done is a
question about the *likelihood* of its words, p(W | a, F), and this module answers it
(docs/refusal.md):

* :func:`config_log_likelihoods` gives log p(W | x) for every configuration x of the
  query nodes (Action, Color, Shape, Size; effects marginalised), one batched query;
* the *score* of a request at x is the log-likelihood ratio

      S(W, x) = log p(W | x) - sum_{w in W} log max_x' p(w | x'),

  how much less likely the words are together at x than each word is at its own best
  configuration. S is about 0 when every word fits x and falls by the log of the ratio
  for each word that does not (``"rises"`` of a big ball: log(6.6e-5 / 0.23) = -8.2);
* the likelihoods come from the model's structure with *smoothed* word CPTs: the
  paper's maximum-likelihood word tables give probability 0 to every word never heard
  with a parent configuration, which makes one unusual word (or one recognition error)
  infinitely unlikely. For the judgement only, each word row gets the prior the paper
  gives the affordance nodes (BDeu, equivalent sample size 1) from the row's training
  counts (:func:`word_row_counts`, kept in the model file); the posteriors that rank the
  pairs, and every figure of the paper, still use the model's own tables;
* a content word the structure left without parents (``"falls"``, said after one drop
  in 254 experiments) has the same likelihood everywhere, so no request could be refused
  for it. For the judgement only, such a word's row is estimated against the context the
  robot experienced it in, the action and the effect nodes (:func:`effect_context`,
  :func:`context_counts`), with the same prior; the effects are marginalised as for every
  word, so the word is likely where the action is likely to have the effects it was said
  with;
* :func:`calibrate` sets the threshold from the robot's own experience only: the
  scores of held-out training descriptions at the configuration they describe (K folds
  grouped by experience, :func:`experience_folds`), whose lower ``false_refusal_rate`` quantile is the threshold.
  Impossible requests are never seen by the calibration.

Only content words are scored (not the agent's names, articles and auxiliaries of
:data:`langboot.data.lexicon.NON_REFERENTIAL`): they say nothing about the world.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from langboot.bn.network import BayesNet
from langboot.bn.priors import Prior
from langboot.data.dataset import Dataset
from langboot.data.lexicon import NON_REFERENTIAL
from langboot.data.schema import QUERY_NODES

#: Version of the ``refusal`` block of a model file (2 adds ``context``; 1 is still read).
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
#: The default share of the robot's own held-out descriptions that the threshold refuses.
DEFAULT_FALSE_REFUSAL_RATE = 0.02
#: The prior of the word rows of the judgement's likelihoods (the paper's affordance prior).
JUDGEMENT_WORD_PRIOR = Prior.bdeu(1.0)


def word_row_counts(dataset: Dataset, structure) -> dict[str, np.ndarray]:
    """Training examples per parent configuration of each word node.

    Returns
    -------
    dict word -> int ndarray of shape (card(parent_1), ..., card(parent_k))
    """
    schema = dataset.schema
    out = {}
    for w in schema.word_names:
        ps = structure.parents_of(w)
        shape = tuple(schema[p].cardinality for p in ps)
        counts = np.zeros(shape, dtype=np.int64)
        if ps:
            np.add.at(counts, tuple(np.asarray(dataset.columns(ps), dtype=np.int64).T), 1)
        else:
            counts[()] = len(dataset)
        out[w] = counts
    return out


def effect_context(schema) -> tuple[str, ...]:
    """The nodes a parentless word's judgement rows are estimated against: Action and the
    effect nodes (the affordance nodes that are not the object's features), schema order."""
    return tuple(n for n in schema.affordance_names if n == "Action" or n not in QUERY_NODES)


@dataclass(frozen=True, eq=False)
class ContextCounts:
    """A parentless word's training counts against :func:`effect_context`.

    Attributes
    ----------
    parents : tuple of str
        The context nodes, schema order.
    counts : int ndarray of shape (card(parent_1), ..., card(parent_k), card(word))
        Training descriptions per context configuration and word value.
    """

    parents: tuple[str, ...]
    counts: np.ndarray


def context_counts(dataset: Dataset, structure) -> dict[str, ContextCounts]:
    """The counts of every content word that ``structure`` left parentless and that was said.

    A word with no parents in the learned structure has one likelihood for every
    configuration, so the judgement could never refuse a request for it; its counts
    against the action and the effects it was said with (:func:`effect_context`) give it
    rows that say where it can happen. A word never said carries no such evidence and is
    left out, as are the words of :data:`~langboot.data.lexicon.NON_REFERENTIAL`.
    """
    schema = dataset.schema
    ctx = effect_context(schema)
    out: dict[str, ContextCounts] = {}
    if not ctx or len(dataset) == 0:
        return out
    cols = np.asarray(dataset.columns(ctx), dtype=np.int64)
    words = np.asarray(dataset.word_matrix, dtype=np.int64)
    for j, w in enumerate(schema.word_names):
        if structure.parents_of(w) or w in NON_REFERENTIAL or not (words[:, j] > 0).any():
            continue
        shape = tuple(schema[p].cardinality for p in ctx) + (schema[w].cardinality,)
        counts = np.zeros(shape, dtype=np.int64)
        np.add.at(counts, tuple(np.concatenate([cols, words[:, j:j + 1]], axis=1).T), 1)
        counts.flags.writeable = False
        out[w] = ContextCounts(ctx, counts)
    return out


def _context_rows(k: np.ndarray, prior: Prior) -> np.ndarray:
    """A context word's CPT from its counts ``k`` (context configurations x word values).

    A configuration the robot experienced gets the prior's row (k + a) / (N + 2 a); one it
    never experienced holds no evidence about the word, and keeps the estimate the word
    has without context (its smoothed rate over all the experience).
    """
    card = k.shape[-1]
    n = k.sum(axis=-1, keepdims=True)
    q = max(1, int(np.prod(k.shape[:-1], dtype=np.int64)))
    a = prior.pseudo_count(q, card)
    total = k.reshape(-1, card).sum(axis=0)
    a1 = prior.pseudo_count(1, card)
    overall = (total + a1) / (total.sum() + card * a1)
    return np.where(n > 0, (k + a) / (n + card * a), overall)


def smoothed_model(model, row_counts: Mapping[str, np.ndarray], prior: Prior = JUDGEMENT_WORD_PRIOR,
                   context: Mapping[str, ContextCounts] | None = None):
    """``model`` with every word CPT row smoothed by ``prior`` from its training counts.

    A row of the maximum-likelihood table p(w | pa) seen in N examples held k = p N
    positives; the smoothed row is (k + a) / (N + 2 a) with the prior's pseudo count a.
    A word of ``context`` (:func:`context_counts`) gets the context nodes as its parents
    and its rows from those counts, smoothed the same way (a context configuration never
    experienced keeps the word's smoothed rate over all the experience). Affordance CPTs
    are the model's own.
    """
    from langboot.bn.structure import Structure

    net = model.network_
    schema = net.schema
    context = dict(context or {})
    cpts = dict(net.cpts)
    for w in schema.word_names:
        if w in context:
            cpts[w] = _context_rows(np.asarray(context[w].counts, dtype=np.float64), prior)
            continue
        cpt = net.cpt(w)
        n = np.asarray(row_counts[w], dtype=np.float64)
        if n.shape != cpt.shape[:-1]:
            raise ValueError(f"word row counts of {w!r} have shape {n.shape}, the CPT's rows {cpt.shape[:-1]}")
        q = max(1, int(np.prod(cpt.shape[:-1], dtype=np.int64)))
        a = prior.pseudo_count(q, cpt.shape[-1])
        cpts[w] = (cpt * n[..., None] + a) / (n[..., None] + cpt.shape[-1] * a)
    structure = net.structure
    if context:
        parents = dict(structure.parents)
        parents.update({w: c.parents for w, c in context.items()})
        structure = Structure.from_parents(parents, schema)
    twin = type(model)(**model.get_params())
    twin._set_network(BayesNet(schema, structure, cpts), model.n_examples_, model.settings_, False)
    return twin


def judgement_model(model, dataset: Dataset, prior: Prior = JUDGEMENT_WORD_PRIOR):
    """The model whose likelihoods judge requests, from ``model`` and the data it was fitted
    on: word rows smoothed (:func:`smoothed_model`), parentless words given their context
    (:func:`context_counts`)."""
    structure = model.structure_
    return smoothed_model(model, word_row_counts(dataset, structure), prior, context_counts(dataset, structure))


def _read_only(a) -> np.ndarray:
    out = np.array(a)
    out.flags.writeable = False
    return out


def query_nodes(schema) -> tuple[str, ...]:
    """The nodes a request is judged over: those of Action, Color, Shape, Size the schema has."""
    return tuple(n for n in QUERY_NODES if n in schema.names)


def content_words(words: Sequence[str]) -> tuple[str, ...]:
    """The words of ``words`` that refer to something the robot perceives (in order, once)."""
    return tuple(dict.fromkeys(w for w in words if w not in NON_REFERENTIAL))


def config_log_likelihoods(model, utterances: Sequence[Sequence[str]], *, prior: np.ndarray | None = None
                           ) -> np.ndarray:
    """log p(W | x) for each utterance and each configuration x of the query nodes.

    p(W | x) = p(x | W) p(W) / p(x), with the model's own p(x) (zero where a word's
    CPT row was never seen, docs/method.md#parameters); -inf where it is 0.

    Parameters
    ----------
    model : WordAffordanceModel
    utterances : sequence of sequence of str
    prior : ndarray of shape (*query cardinalities), optional
        p(x) of ``model`` as ``model.posterior(query_nodes(schema))`` gives it (the same
        for every request: :class:`WordLikelihoods` keeps it); computed when not given.

    Returns
    -------
    ndarray of shape (n_utterances, card(Action), card(Color), card(Shape), card(Size))
    """
    nodes = query_nodes(model.schema_)
    post = model.posterior_batch(nodes, [tuple(u) for u in utterances])
    if prior is None:
        prior = model.posterior(nodes).probabilities[0]
    P = post.probabilities
    z = post.evidence_probability.reshape((-1,) + (1,) * len(nodes))
    with np.errstate(divide="ignore", invalid="ignore"):
        L = np.where((prior > 0) & (P > 0), np.log(P) + np.log(np.where(z > 0, z, 1.0)) - np.log(prior), -np.inf)
    return L


@dataclass(frozen=True, eq=False)
class WordLikelihoods:
    """Every word's log p(w | x) and its best over x, for one fitted model.

    Attributes
    ----------
    vocabulary : tuple of str
    single : ndarray of shape (n_words, *query cardinalities)
        log p(w = 1 | x), effects marginalised.
    best : ndarray of shape (n_words,)
        max over x of ``single`` (-inf for a word never heard in training).
    log_prior : ndarray of shape (*query cardinalities)
        log p(x) under the model.
    prior : ndarray of shape (*query cardinalities), optional
        p(x) under the model (the same query as ``log_prior``): kept so that a request's
        likelihoods need one query, not two. Computed when not given.
    """

    vocabulary: tuple[str, ...]
    single: np.ndarray
    best: np.ndarray
    log_prior: np.ndarray
    prior: np.ndarray | None = None
    _groups: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def of(cls, model) -> WordLikelihoods:
        """Compute them for ``model`` (one batched query of every word alone)."""
        vocab = tuple(model.vocabulary)
        prior = np.array(model.posterior(query_nodes(model.schema_)).probabilities[0])
        prior.flags.writeable = False
        single = config_log_likelihoods(model, [(w,) for w in vocab], prior=prior)
        best = single.reshape(len(vocab), -1).max(axis=1)
        with np.errstate(divide="ignore"):
            log_prior = np.log(prior)
        for a in (single, best, log_prior):
            a.flags.writeable = False
        return cls(vocab, single, best, log_prior, prior)

    def _prior(self, model) -> np.ndarray:
        if self.prior is None:
            object.__setattr__(self, "prior", _read_only(model.posterior(query_nodes(model.schema_)).probabilities[0]))
        return self.prior  # type: ignore[return-value]

    def index(self, word: str) -> int:
        """The position of ``word`` in the vocabulary."""
        return self.vocabulary.index(word)

    @functools.cached_property
    def positions(self) -> dict[str, int]:
        """Each vocabulary word -> its position (do not change it)."""
        return {w: k for k, w in enumerate(self.vocabulary)}

    def group(self, model, group: Sequence[str]) -> np.ndarray:
        """log p(at least one word of ``group`` | x) for every configuration (cached)."""
        key = tuple(group)
        if key not in self._groups:
            self._groups[key] = self._reading_log_likelihoods(model, (), (key,))
        return self._groups[key]

    def _reading_log_likelihoods(self, model, words: Sequence[str], groups: Sequence[Sequence[str]]) -> np.ndarray:
        from langboot.data.reading import Reading

        nodes = query_nodes(model.schema_)
        post = model.posterior_words(nodes, Reading(tuple(words), (), tuple(tuple(g) for g in groups)))
        prior = self._prior(model)
        P, z = post.probabilities[0], float(post.evidence_probability[0])
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where((prior > 0) & (P > 0) & (z > 0), np.log(P) + np.log(z if z > 0 else 1.0) - np.log(prior),
                            -np.inf)

    def reading_scores(self, model, words: Sequence[str], groups: Sequence[Sequence[str]] = ()) -> np.ndarray:
        """S of one reading at every configuration: its content words, and families of which
        at least one word was said (each family counts as one item, normalised by its own best).

        Returns
        -------
        ndarray of shape (*query cardinalities)
        """
        if not groups:
            return self.scores(model, [words])[0]
        cw = content_words(words)
        L = self._reading_log_likelihoods(model, cw, groups)
        norm = sum(float(self.best[self.index(w)]) for w in cw)
        norm += sum(float(self.group(model, g).max()) for g in groups)
        return L - norm if math.isfinite(norm) else np.full(L.shape, -np.inf)

    def scores(self, model, utterances: Sequence[Sequence[str]]) -> np.ndarray:
        """S(W, x) of each utterance's content words at every configuration (module docstring).

        An utterance with no content word scores 0 everywhere; one with a word never heard
        in training scores -inf everywhere.

        Returns
        -------
        ndarray of shape (n_utterances, *query cardinalities)
        """
        words = [content_words(u) for u in utterances]
        shape = (len(words),) + self.single.shape[1:]
        out = np.zeros(shape)
        todo = [i for i, w in enumerate(words) if w]
        if not todo:
            return out
        L = config_log_likelihoods(model, [words[i] for i in todo], prior=self._prior(model))
        pos = self.positions
        for j, i in enumerate(todo):
            norm = float(sum(self.best[pos[w]] for w in words[i]))
            out[i] = L[j] - norm if math.isfinite(norm) else -np.inf
        return out


@dataclass(frozen=True, eq=False)
class RefusalCalibration:
    """The refusal threshold and the experience it came from (docs/refusal.md).

    Attributes
    ----------
    threshold : float
        A request whose best score on the table is below it is refused (-inf: only
        requests of likelihood 0 are).
    false_refusal_rate : float
        The share of held-out training descriptions the threshold refuses (asked for).
    n_cases : int
        Held-out descriptions scored.
    n_folds, seed : int
        The cross-validation (folds grouped by experience, :func:`experience_folds`).
    quantiles : mapping str -> float
        Scores of the calibration cases at 1, 5, 25 and 50 %.
    counts : ndarray of shape (*query cardinalities)
        Training descriptions per configuration of the query nodes.
    word_counts : ndarray of shape (*query cardinalities, n_words)
        Of those, how many said each word.
    vocabulary : tuple of str
    row_counts : mapping word -> int ndarray
        Training examples per parent configuration of each word (:func:`word_row_counts`),
        for the smoothed likelihoods (:func:`smoothed_model`).
    context : mapping word -> ContextCounts
        The parentless words' counts against the action and the effects
        (:func:`context_counts`); empty in a model file of version 1.
    """

    threshold: float
    false_refusal_rate: float
    n_cases: int
    n_folds: int
    seed: int
    quantiles: Mapping[str, float]
    counts: np.ndarray
    word_counts: np.ndarray
    vocabulary: tuple[str, ...]
    row_counts: Mapping[str, np.ndarray]
    context: Mapping[str, ContextCounts] = field(default_factory=dict)

    def likelihood_model(self, model):
        """The model whose likelihoods judge requests: ``model`` with smoothed word rows,
        the parentless words estimated against their context."""
        return smoothed_model(model, self.row_counts, context=self.context)

    def to_dict(self) -> dict:
        """The ``refusal`` block of a model file (JSON values; -inf as ``null``)."""
        def num(v: float) -> float | None:
            return v if math.isfinite(v) else None

        return {
            "format_version": FORMAT_VERSION, "threshold": num(self.threshold),
            "false_refusal_rate": self.false_refusal_rate, "n_cases": self.n_cases, "n_folds": self.n_folds,
            "seed": self.seed, "quantiles": {k: num(v) for k, v in self.quantiles.items()},
            "counts": self.counts.tolist(), "word_counts": self.word_counts.tolist(),
            "vocabulary": list(self.vocabulary),
            "row_counts": {w: np.asarray(c).tolist() for w, c in self.row_counts.items()},
            "context": {w: {"parents": list(c.parents), "counts": np.asarray(c.counts).tolist()}
                        for w, c in self.context.items()},
        }

    @classmethod
    def from_dict(cls, d: Mapping, network: BayesNet) -> RefusalCalibration:
        """The calibration of :meth:`to_dict`, checked against the model's ``network``.

        Raises
        ------
        ValueError
            Naming the field that is missing or wrong.
        """
        if not isinstance(d, Mapping):
            raise ValueError(f"refusal must be an object; got a {type(d).__name__}")
        version = d.get("format_version")
        if isinstance(version, bool) or version not in READABLE_VERSIONS:
            raise ValueError(f"refusal.format_version must be one of {', '.join(map(str, READABLE_VERSIONS))}; "
                             f"got {str(version)[:40]}")

        def number(key: str, v, lo: float = -math.inf, hi: float = math.inf) -> float:
            if v is None:
                return -math.inf
            if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi or math.isnan(v):
                raise ValueError(f"refusal.{key} must be a number in [{lo}, {hi}]; got {str(v)[:40]}")
            return float(v)

        def integer(key: str) -> int:
            v = d.get(key)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"refusal.{key} must be a non-negative integer; got {str(v)[:40]}")
            return v

        schema = network.schema
        shape = tuple(schema[n].cardinality for n in query_nodes(schema))
        vocab = d.get("vocabulary")
        if not isinstance(vocab, list) or tuple(vocab) != tuple(schema.word_names):
            raise ValueError("refusal.vocabulary must list the model's words in schema order")
        rc = d.get("row_counts")
        if not isinstance(rc, Mapping) or set(rc) != set(vocab):
            raise ValueError("refusal.row_counts must give the row counts of every word")
        row_counts = {}
        for w in vocab:
            want = network.cpt(w).shape[:-1]
            c = np.asarray(rc[w], dtype=np.int64)
            if c.shape != want or (c < 0).any():
                raise ValueError(f"refusal.row_counts.{w} must be non-negative counts of shape {list(want)}")
            c.flags.writeable = False
            row_counts[w] = c
        context = {}
        raw = d.get("context", {}) if version >= 2 else {}
        if not isinstance(raw, Mapping) or not set(raw) <= set(vocab):
            raise ValueError("refusal.context must be an object whose keys are words of the model")
        ctx = effect_context(schema)
        for w, c in raw.items():
            if network.structure.parents_of(w) or not isinstance(c, Mapping) or \
                    tuple(c.get("parents", ())) != ctx:
                raise ValueError(f"refusal.context.{w} must be a parentless word's counts, with parents "
                                 f"{list(ctx)}")
            want = tuple(schema[p].cardinality for p in ctx) + (schema[w].cardinality,)
            try:
                k = np.asarray(c.get("counts"), dtype=np.int64)
            except (TypeError, ValueError, OverflowError):
                k = np.zeros(0, dtype=np.int64)
            if k.shape != want or (k < 0).any():
                raise ValueError(f"refusal.context.{w}.counts must be non-negative counts of shape {list(want)}")
            k.flags.writeable = False
            context[w] = ContextCounts(ctx, k)
        q = d.get("quantiles")
        if not isinstance(q, Mapping):
            raise ValueError("refusal.quantiles must be an object")
        counts = np.asarray(d.get("counts"), dtype=np.int64)
        word_counts = np.asarray(d.get("word_counts"), dtype=np.int64)
        if counts.shape != shape or word_counts.shape != shape + (len(vocab),):
            raise ValueError(f"refusal.counts must have shape {list(shape)} and word_counts "
                             f"{list(shape) + [len(vocab)]}; got {list(counts.shape)} and {list(word_counts.shape)}")
        if (counts < 0).any() or (word_counts < 0).any() or (word_counts > counts[..., None]).any():
            raise ValueError("refusal.word_counts must lie between 0 and refusal.counts")
        for a in (counts, word_counts):
            a.flags.writeable = False
        return cls(
            threshold=number("threshold", d.get("threshold"), hi=1e6),
            false_refusal_rate=number("false_refusal_rate", d.get("false_refusal_rate"), 0.0, 1.0),
            n_cases=integer("n_cases"), n_folds=integer("n_folds"), seed=integer("seed"),
            quantiles={str(k): number(f"quantiles.{k}", v, hi=1e6) for k, v in q.items()},
            counts=counts, word_counts=word_counts, vocabulary=tuple(vocab), row_counts=row_counts,
            context=context,
        )


def _query_index(dataset: Dataset) -> tuple[np.ndarray, tuple[int, ...]]:
    schema = dataset.schema
    nodes = query_nodes(schema)
    if not nodes:
        raise ValueError(f"the schema has none of the nodes a request is judged over ({', '.join(QUERY_NODES)})")
    cols = dataset.columns(nodes)
    shape = tuple(schema[n].cardinality for n in nodes)
    return np.asarray(cols, dtype=np.int64), shape


def experience_folds(dataset: Dataset, n_folds: int, seed: int) -> np.ndarray:
    """A fold for each row, keeping each experience's descriptions together.

    A dataset does not name the experience of each description, but the descriptions of
    one experience share its affordance record. Rows with the same record are split into
    blocks of g rows, g being the greatest common divisor of the records' row counts (the
    descriptions per experience: 5 in the authors' data; 1 when they vary), in order, and
    each block is one experience. Blocks go to folds at random (seeded).
    """
    aff = np.asarray(dataset.columns(dataset.schema.affordance_names))
    if len(aff) == 0:
        return np.zeros(0, dtype=np.int64)
    _, group, sizes = np.unique(aff, axis=0, return_inverse=True, return_counts=True)
    group = np.asarray(group).reshape(-1)
    g = int(np.gcd.reduce(sizes))
    # The rank of each row within its record, in order: row r is in block rank // g of its record.
    rank = np.empty(len(group), dtype=np.int64)
    seen = np.zeros(len(sizes), dtype=np.int64)
    for i, k in enumerate(group):
        rank[i] = seen[k]
        seen[k] += 1
    _, block = np.unique(np.stack([group, rank // g], axis=1), axis=0, return_inverse=True)
    block = np.asarray(block).reshape(-1)
    n_blocks = int(block.max()) + 1
    order = np.random.default_rng(seed).permutation(n_blocks)
    fold_of_block = np.empty(n_blocks, dtype=np.int64)
    fold_of_block[order] = np.arange(n_blocks) % n_folds
    return fold_of_block[block]


#: The most content words a calibration case keeps (a request names an action, an
#: object's properties and an effect: "tap the big blue ball" has four).
MAX_REQUEST_WORDS = 4


def request_bags(present: np.ndarray, vocabulary: Sequence[str], seed: int) -> list[tuple[str, ...]]:
    """One request-like case per description: a random part of its content words.

    A request says part of what a description of its outcome would say, so each
    description contributes a random non-empty subset of its content words, of a size
    drawn uniformly from 1 to ``min(MAX_REQUEST_WORDS, n)`` (seeded).
    """
    rng = np.random.default_rng([seed, 1])
    out: list[tuple[str, ...]] = []
    for row in np.asarray(present, dtype=bool):
        words = content_words([w for w, p in zip(vocabulary, row, strict=True) if p])
        if not words:
            out.append(())
            continue
        k = int(rng.integers(1, min(MAX_REQUEST_WORDS, len(words)) + 1))
        pick = np.sort(rng.choice(len(words), size=k, replace=False))
        out.append(tuple(words[i] for i in pick))
    return out


def calibrate(
    model,
    dataset: Dataset,
    *,
    false_refusal_rate: float = DEFAULT_FALSE_REFUSAL_RATE,
    n_folds: int = 5,
    seed: int = 0,
) -> RefusalCalibration:
    """The refusal threshold from held-out descriptions of the robot's own experience.

    Each fold's descriptions are scored (S at the configuration they describe) by a model
    with ``model``'s hyperparameters fitted on the other folds (:func:`judgement_model`); the threshold is the score
    below which a share ``false_refusal_rate`` of them falls. Nothing but ``dataset`` (the
    descriptions ``model`` was trained on) is seen.

    Parameters
    ----------
    model : WordAffordanceModel
        Fitted on ``dataset`` (its hyperparameters are reused; its CPTs are not).
    dataset : Dataset
    false_refusal_rate : float in [0, 1)
    n_folds : int >= 2
    seed : int
        Assigns experiences to folds.

    Raises
    ------
    ValueError
        For a parameter out of range, or fewer distinct experiences than folds.
    """
    if isinstance(false_refusal_rate, bool) or not isinstance(false_refusal_rate, int | float) \
            or not 0 <= false_refusal_rate < 1:
        raise ValueError(f"the parameter false_refusal_rate of calibrate must be in [0, 1); "
                         f"got {false_refusal_rate!r} instead")
    if isinstance(n_folds, bool) or not isinstance(n_folds, int) or n_folds < 2:
        raise ValueError(f"the parameter n_folds of calibrate must be an integer >= 2; got {n_folds!r} instead")
    folds = experience_folds(dataset, n_folds, seed)
    if len(np.unique(folds)) < n_folds:
        raise ValueError(f"calibrate needs at least {n_folds} distinct experiences for {n_folds} folds; "
                         f"the dataset has {len(np.unique(folds))}")
    idx, shape = _query_index(dataset)
    vocab = tuple(dataset.schema.word_names)
    present = dataset.word_matrix.astype(bool)
    bags = request_bags(present, vocab, seed)
    params = model.get_params()
    scores = np.empty(len(dataset))
    for k in range(n_folds):
        test = np.flatnonzero(folds == k)
        train = dataset.subset(np.flatnonzero(folds != k))
        fold_model = type(model)(**params).fit(train)
        twin = judgement_model(fold_model, train)
        S = WordLikelihoods.of(twin).scores(twin, [bags[i] for i in test])
        scores[test] = S[(np.arange(len(test)),) + tuple(idx[test].T)]
    srt = np.sort(scores)
    k = int(math.floor(false_refusal_rate * len(srt)))
    threshold = float(srt[k]) if len(srt) else -math.inf
    qs = {f"{int(p * 100)}%": float(np.quantile(srt, p, method="lower")) for p in (0.01, 0.05, 0.25, 0.5)}
    counts = np.zeros(shape, dtype=np.int64)
    np.add.at(counts, tuple(idx.T), 1)
    word_counts = np.zeros(shape + (len(vocab),), dtype=np.int64)
    np.add.at(word_counts, tuple(idx.T), present.astype(np.int64))
    for a in (counts, word_counts):
        a.flags.writeable = False
    row_counts = word_row_counts(dataset, model.structure_)
    for c in row_counts.values():
        c.flags.writeable = False
    return RefusalCalibration(threshold, float(false_refusal_rate), len(dataset), n_folds, seed, qs, counts,
                              word_counts, vocab, row_counts, context_counts(dataset, model.structure_))
