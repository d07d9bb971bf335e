"""Context rescoring of a training utterance's N-best list (eq. 3, applied to training).

The paper rescores the N-best list of an *instruction* with the objects on the table
(eq. 3, Table V). A *description* is heard while the robot knows much more: the action
it did, the object's features and the effects it saw, i.e. all affordance values X of
the experiment. Each hypothesis W_i of the description's N-best list is scored by

    score(W_i) = p_ASR(W_i) * p(W_i | X) ** lam

where p_ASR(W_i) is the recognizer's posterior of the hypothesis (the lattice N-best
probabilities) and p(W_i | X) is the model's probability of the whole bag of words
given the experiment (eq. 1: the product over every word of the vocabulary of
p(w = present/absent | its parents in X)). Unlike eq. 3, absent words count too: the
model of a description is a Boolean vector over the vocabulary, and a hypothesis that
leaves out a word the context predicts should pay for it. ``lam`` weighs the context
against the recognizer (lam = 0: the recognizer alone).

**Two context scores** (``score=``). The *joint* score above (the default) multiplies in
p(W_i | X) whole, and with it each word's own frequency: a word with no parents (e.g.
"the", "robot") contributes p(w) whatever X is, and a word with parents contributes its
frequency in X's neighbourhood. Rescoring with *any* X, even a random experiment's,
therefore acts as a bag-of-words prior that removes rare insertions. The *ratio* score
scores the context as a likelihood ratio,

    score(W_i) = p_ASR(W_i) * [p(W_i | X) / p(W_i)] ** lam,

where p(W_i) = (1/N) sum_n p(W_i | X_n) is the model's marginal of the bag over the N
training experiments' affordances X_n (the empirical distribution of X the model was
learned from; :func:`marginal_bag_log_likelihoods`, exact). By Bayes,
p(W | audio, X) is proportional to p(W | audio) p(X | W) = p(W | audio) p(W | X) p(X) / p(W)
when the audio and X are independent given W: with lam = 1 and a recognizer whose own
prior is the model's p(W), the ratio score is the posterior of W given both. Words with
no parents cancel exactly, and for an X drawn from the training experiments the ratio
has expectation 1 for every W: a random context has no systematic preference. Since log p(W | X) = log p(W) +
log [p(W | X) / p(W)], the joint score is the ratio score plus a third one, *prior*,
p_ASR(W_i) * p(W_i) ** lam: the model's word prior without any context (the control
that isolates what iterating with a learned bag-of-words prior does).

Which one is Bayes-correct depends on the recognizer's own prior: with a free word loop
(``langboot speech build``: every word equally likely anywhere), p_ASR is close to an
acoustic likelihood and the joint score is the posterior given audio and X; a
recognizer whose language model already holds the word frequencies calls for the ratio.

The weights ``score / sum(score)`` are used either as they are, as expected counts of
the words (soft), or through their argmax (hard). A floor ``asr_floor`` mixes the
recognizer's own posterior back in, ``(1 - floor) * context + floor * asr``, which keeps
the context from overruling the recognizer entirely (one guard against a model
confirming its own errors).

The model's word CPTs come from :func:`rescoring_network`: the current structure, with
the word CPT rows smoothed by a Dirichlet pseudo-count (default 0.5, the
Krichevsky-Trofimov estimator; fixed a priori, not tuned). With the paper's maximum
likelihood rows a word never yet seen with a parent configuration would have
probability 0 and veto every hypothesis containing it, and a held-out experiment's
configuration can be unseen altogether (an all-zero row).

All computation here is pure numpy on a fitted :class:`~langboot.bn.network.BayesNet`;
it imports only :mod:`langboot.bn` and :mod:`langboot.data`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.special import logsumexp

from langboot.bn.cpt import fit_cpts, soft_word_evidence
from langboot.bn.network import BayesNet
from langboot.bn.priors import Prior
from langboot.bn.structure import Structure
from langboot.data.dataset import Dataset
from langboot.data.schema import Schema

#: Dirichlet pseudo-count of the rescoring model's word CPT rows (see the module doc).
DEFAULT_ALPHA = 0.5
#: How the context scores a hypothesis (see the module doc).
ContextScore = Literal["joint", "ratio", "prior"]
#: The scores :func:`rescore_training` accepts.
CONTEXT_SCORES: tuple[str, ...] = ("joint", "ratio", "prior")


@dataclass(frozen=True, eq=False)
class NBest:
    """One utterance's hypotheses as bags of words.

    Parameters
    ----------
    presence : ndarray of shape (n_hypotheses, n_words), bool
        Word presence of each hypothesis over the schema's words (in schema order).
    asr : ndarray of shape (n_hypotheses,)
        The recognizer's posterior of each hypothesis; normalised to sum to 1.
    """

    presence: np.ndarray
    asr: np.ndarray

    def __post_init__(self) -> None:
        pres = np.array(self.presence, dtype=bool, copy=True)
        asr = np.array(self.asr, dtype=np.float64, copy=True)
        if pres.ndim != 2 or asr.ndim != 1 or pres.shape[0] != asr.shape[0] or asr.size == 0:
            raise ValueError(
                "the parameters presence and asr of NBest must have shapes (n, n_words) and (n,) with n >= 1; "
                f"got {pres.shape} and {asr.shape} instead"
            )
        if (asr < 0).any() or not np.isfinite(asr).all() or asr.sum() <= 0:
            raise ValueError(f"the parameter asr of NBest must be non-negative with a positive sum; got {asr.tolist()}")
        asr = asr / asr.sum()
        pres.flags.writeable = False
        asr.flags.writeable = False
        object.__setattr__(self, "presence", pres)
        object.__setattr__(self, "asr", asr)

    @classmethod
    def from_hypotheses(
        cls, hypotheses: Sequence[tuple[Sequence[str], float]], vocabulary: Sequence[str]
    ) -> NBest:
        """From ``[(words, p_asr), ...]``; words outside ``vocabulary`` are dropped."""
        pos = {w: k for k, w in enumerate(vocabulary)}
        pres = np.zeros((len(hypotheses), len(vocabulary)), dtype=bool)
        for i, (words, _) in enumerate(hypotheses):
            for w in words:
                if w in pos:
                    pres[i, pos[w]] = True
        return cls(pres, np.array([p for _, p in hypotheses], dtype=np.float64))

    def __len__(self) -> int:
        return int(self.asr.shape[0])


def rescoring_network(
    dataset: Dataset,
    structure: Structure,
    *,
    word_confidences: np.ndarray | None = None,
    alpha: float = DEFAULT_ALPHA,
) -> BayesNet:
    """The network that rescores: ``structure`` with Dirichlet(alpha)-smoothed CPTs.

    Parameters
    ----------
    dataset : Dataset
        The current training transcripts (the word columns of a hard variant).
    structure : Structure
        The current model's structure (from K2 on the same transcripts).
    word_confidences : ndarray of shape (n_examples, n_words), optional
        Expected word presence (a soft variant): counts become expected counts.
    alpha : float
        Pseudo-count added to each cell of every CPT row (> 0).
    """
    if not alpha > 0:
        raise ValueError(f"the parameter alpha of rescoring_network must be > 0; got {alpha!r} instead")
    schema = dataset.schema
    soft = None
    if word_confidences is not None:
        soft = soft_word_evidence(word_confidences, dataset, "rescoring_network")
    prior = Prior.dirichlet(alpha)
    cpts = fit_cpts(dataset.data, schema, structure, {v.name: prior for v in schema}, soft=soft)
    return BayesNet(schema, structure, cpts)


def word_presence_probabilities(network: BayesNet, affordances: np.ndarray) -> np.ndarray:
    """p(w = 1 | X) for each experiment and word (every affordance node observed).

    Parameters
    ----------
    network : BayesNet
        Word nodes must have only affordance parents (the word-affordance model).
    affordances : ndarray of shape (n, n_affordances), int
        Value indices of the affordance nodes, in schema order.

    Returns
    -------
    ndarray of shape (n, n_words)
        NaN where the parent configuration has an all-zero (never seen) CPT row.
    """
    schema = network.schema
    aff = schema.affordance_names
    x = np.asarray(affordances)
    if x.ndim != 2 or x.shape[1] != len(aff):
        raise ValueError(
            f"the parameter affordances of word_presence_probabilities must have shape (n, {len(aff)}); "
            f"got {x.shape} instead"
        )
    col = {a: j for j, a in enumerate(aff)}
    out = np.empty((x.shape[0], len(schema.word_names)))
    for k, w in enumerate(schema.word_names):
        ps = network.structure.parents_of(w)
        if any(p not in col for p in ps):
            raise ValueError(f"word {w!r} has a parent that is not an affordance node: {ps}")
        cpt = network.cpt(w)
        rows = cpt[tuple(x[:, col[p]] for p in ps)] if ps else np.broadcast_to(cpt, (x.shape[0], cpt.shape[-1]))
        total = rows.sum(axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[:, k] = np.where(total > 0, rows[:, 1] / np.where(total > 0, total, 1.0), np.nan)
    return out


def bag_log_likelihoods(p_present: np.ndarray, presence: np.ndarray) -> np.ndarray:
    """log p(W | X) of each hypothesis: sum over words of log p(w = present or absent | X).

    Parameters
    ----------
    p_present : ndarray of shape (n_words,)
        p(w = 1 | X) of one experiment (:func:`word_presence_probabilities`).
    presence : ndarray of shape (n_hypotheses, n_words), bool

    Returns
    -------
    ndarray of shape (n_hypotheses,)
        ``-inf`` for a hypothesis the model gives probability 0; NaN probabilities
        (unseen configurations) count as no information (log 1).
    """
    p = np.where(np.isnan(p_present), 0.5, p_present)
    with np.errstate(divide="ignore"):
        lp1, lp0 = np.log(p), np.log1p(-p)
    known = ~np.isnan(p_present)
    pres = np.asarray(presence, dtype=bool)
    return np.where(pres, lp1, lp0)[:, known].sum(axis=1)


def _log_tables(network: BayesNet, affordances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """log p(w = 1 | X) and log p(w = 0 | X), shape (n, n_words); 0 where unknown (NaN)."""
    p1 = word_presence_probabilities(network, affordances)
    known = ~np.isnan(p1)
    p = np.where(known, p1, 0.5)
    with np.errstate(divide="ignore"):
        lp1 = np.where(known, np.log(p), 0.0)
        lp0 = np.where(known, np.log1p(-p), 0.0)
    return lp1, lp0


def _bag_lls(lp1: np.ndarray, lp0: np.ndarray, presence: np.ndarray) -> np.ndarray:
    """log p(W_i | X_j) of every bag i (rows of ``presence``) under every context j.

    One matrix product: ``sum_w lp0[j, w] + sum_w present[i, w] * (lp1 - lp0)[j, w]``,
    with the ``-inf`` cells of a zero probability kept exact.
    """
    pres = np.asarray(presence, dtype=np.float64)
    fin1, fin0 = np.isfinite(lp1), np.isfinite(lp0)
    d = np.where(fin1 & fin0, lp1 - lp0, 0.0)
    base = np.where(fin0, lp0, 0.0).sum(axis=1)
    ll = pres @ d.T + base[None, :]
    # A present word of probability 0, or an absent word of probability 1 - 0: -inf.
    bad1, bad0 = (~fin1).astype(np.float64), (~fin0).astype(np.float64)
    impossible = (pres @ bad1.T > 0) | ((1.0 - pres) @ bad0.T > 0)
    return np.where(impossible, -np.inf, ll)


def marginal_bag_log_likelihoods(
    network: BayesNet, background: np.ndarray, presence: np.ndarray
) -> np.ndarray:
    """log p(W_i) = log (1/N) sum_n p(W_i | X_n): the bag's marginal over experiments.

    Parameters
    ----------
    network : BayesNet
        The rescoring model (word nodes with affordance parents only).
    background : ndarray of shape (N, n_affordances), int
        The affordances X_n of the experiments (rows) the marginal is taken over, e.g.
        the model's training descriptions; identical rows are computed once and
        weighted by their count (exact).
    presence : ndarray of shape (n_bags, n_words), bool

    Returns
    -------
    ndarray of shape (n_bags,)
    """
    x = np.asarray(background)
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(
            "the parameter background of marginal_bag_log_likelihoods must be a non-empty (N, n_affordances) "
            f"array; got shape {x.shape} instead"
        )
    configs, counts = np.unique(x, axis=0, return_counts=True)
    lp1, lp0 = _log_tables(network, configs)
    ll = _bag_lls(lp1, lp0, presence)  # (n_bags, n_configs)
    with np.errstate(divide="ignore"):
        return logsumexp(ll, axis=1, b=(counts / counts.sum())[None, :])


def _check_mixing(lam: float, asr_floor: float) -> None:
    if not lam >= 0:
        raise ValueError(f"the parameter lam of context_weights must be >= 0; got {lam!r} instead")
    if not 0 <= asr_floor <= 1:
        raise ValueError(f"the parameter asr_floor of context_weights must be in [0, 1]; got {asr_floor!r} instead")


def _normalise_log(log_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row-wise softmax of log scores (shape (n, m), -inf allowed) and the log sums."""
    top = log_s.max(axis=-1, keepdims=True)
    finite = np.isfinite(top)
    shift = np.where(finite, top, 0.0)
    e = np.exp(log_s - shift)
    tot = e.sum(axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        logz = np.where(finite, np.log(tot) + shift, -np.inf)
        w = np.where(finite, e / np.where(tot > 0, tot, 1.0), 0.0)
    return w, logz[..., 0]


def context_weights(
    asr: np.ndarray, log_likelihood: np.ndarray, lam: float, *, asr_floor: float = 0.0
) -> np.ndarray:
    """Normalised ``p_ASR(W_i) * p(W_i | X) ** lam``, mixed with the ASR posterior.

    Parameters
    ----------
    asr : ndarray of shape (n,)
        Recognizer posteriors (sum to 1).
    log_likelihood : ndarray of shape (n,)
        log p(W_i | X) (:func:`bag_log_likelihoods`).
    lam : float
        Context weight (>= 0).
    asr_floor : float
        In [0, 1]: the result is ``(1 - asr_floor) * context + asr_floor * asr``.

    Returns
    -------
    ndarray of shape (n,)
        Sums to 1. When the context gives every hypothesis probability 0, the
        recognizer's posterior is returned unchanged.
    """
    _check_mixing(lam, asr_floor)
    asr = np.asarray(asr, dtype=np.float64)
    ll = np.asarray(log_likelihood, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_s = np.log(asr) + (lam * ll if lam > 0 else 0.0)
    w, logz = _normalise_log(log_s[None, :])
    ctx = w[0] if np.isfinite(logz[0]) else asr
    return (1 - asr_floor) * ctx + asr_floor * asr


@dataclass(frozen=True, eq=False)
class TrainingRescore:
    """Context weights of a batch of utterances.

    Attributes
    ----------
    weights : list of ndarray
        Per utterance, the normalised weight of each hypothesis.
    log_likelihoods : list of ndarray
        Per utterance, log p(W_i | X) of each hypothesis.
    marginal : ndarray of shape (n_utterances,)
        log sum_i p_ASR(W_i) p(W_i | X): how well the model predicts the utterance's
        recognizer evidence from the context (a held-out score, not depending on lam).
    """

    weights: list[np.ndarray]
    log_likelihoods: list[np.ndarray]
    marginal: np.ndarray

    @property
    def best(self) -> np.ndarray:
        """Index of the highest-weighted hypothesis per utterance (the first on ties)."""
        return np.array([int(np.argmax(w)) for w in self.weights], dtype=np.int64)

    def expected_presence(self, nbests: Sequence[NBest]) -> np.ndarray:
        """Expected word presence, shape (n_utterances, n_words): sum_i weight_i * presence_i."""
        return np.stack([w @ nb.presence for w, nb in zip(self.weights, nbests, strict=True)])


def rescore_training(
    network: BayesNet,
    affordances: np.ndarray,
    nbests: Sequence[NBest],
    lam: float,
    *,
    asr_floor: float = 0.0,
    score: ContextScore = "joint",
    background: np.ndarray | None = None,
) -> TrainingRescore:
    """Context weights of every utterance (see the module docstring).

    Parameters
    ----------
    network : BayesNet
        The rescoring model (:func:`rescoring_network`).
    affordances : ndarray of shape (n_utterances, n_affordances), int
        The experiment each utterance describes (its affordance value indices).
    nbests : sequence of NBest
        One per utterance, over ``network.schema.word_names``.
    lam, asr_floor : float
        See :func:`context_weights`.
    score : {"joint", "ratio", "prior"}
        ``"joint"``: p_ASR(W_i) p(W_i | X) ** lam; ``"ratio"``: p_ASR(W_i)
        [p(W_i | X) / p(W_i)] ** lam, p(W_i) the marginal over ``background``;
        ``"prior"``: p_ASR(W_i) p(W_i) ** lam (no context at all).
    background : ndarray of shape (N, n_affordances), int, optional
        The experiments of the marginal p(W) (required with ``"ratio"`` and ``"prior"``:
        the affordances of the model's training descriptions).
    """
    _check_mixing(lam, asr_floor)
    if score not in CONTEXT_SCORES:
        raise ValueError(f"the parameter score of rescore_training must be one of {CONTEXT_SCORES}; got {score!r}")
    if score != "joint" and background is None:
        raise ValueError(f"the parameter background of rescore_training is required with score={score!r}")
    x = np.asarray(affordances)
    if len(nbests) != x.shape[0]:
        raise ValueError(f"got {x.shape[0]} experiments but {len(nbests)} N-best lists")
    n_words = len(network.schema.word_names)
    for u, nb in enumerate(nbests):
        if nb.presence.shape[1] != n_words:
            raise ValueError(f"N-best list {u} has {nb.presence.shape[1]} word columns; the schema has {n_words}")
    n = len(nbests)
    if n == 0:
        return TrainingRescore([], [], np.empty(0))
    sizes = np.array([len(nb) for nb in nbests], dtype=np.int64)
    m = int(sizes.max()) if n else 0
    # All utterances at once: N-best lists padded to the longest (padding has p_ASR = 0).
    pres = np.zeros((n, m, n_words), dtype=bool)
    asr = np.zeros((n, m))
    for u, nb in enumerate(nbests):
        pres[u, : len(nb)] = nb.presence
        asr[u, : len(nb)] = nb.asr
    lp1, lp0 = _log_tables(network, x)
    # log p(W_i | X) = sum_w [present] log p1 + [absent] log p0 (unknown words: 0).
    ll = np.where(pres, lp1[:, None, :], lp0[:, None, :]).sum(axis=2)  # (n, m)
    with np.errstate(divide="ignore"):
        log_asr = np.log(asr)
    _, marg = _normalise_log(log_asr + ll)
    ctx = ll
    if score != "joint" and lam > 0:
        # Padding rows (p_ASR = 0) get log p(W) of the empty bag: finite, and inert.
        # (A smoothed rescoring network gives every bag p(W) > 0.)
        log_pw = marginal_bag_log_likelihoods(network, np.asarray(background), pres.reshape(n * m, n_words))
        log_pw = log_pw.reshape(n, m)
        if score == "prior":
            ctx = log_pw
        else:
            with np.errstate(invalid="ignore"):
                ctx = ll - log_pw
            # A bag the model gives probability 0 under X stays impossible (-inf - finite).
            ctx = np.where(np.isneginf(ll), -np.inf, ctx)
    with np.errstate(invalid="ignore"):
        log_s = log_asr + (lam * ctx if lam > 0 else 0.0)
    log_s = np.where(np.isnan(log_s), -np.inf, log_s)
    w, logz = _normalise_log(log_s)
    w = np.where(np.isfinite(logz)[:, None], w, asr)
    w = (1 - asr_floor) * w + asr_floor * asr
    weights = [w[u, : sizes[u]].copy() for u in range(n)]
    lls = [ll[u, : sizes[u]].copy() for u in range(n)]
    return TrainingRescore(weights, lls, marg)


def affordance_matrix(dataset: Dataset) -> np.ndarray:
    """The affordance columns of ``dataset`` (value indices), shape (n, n_affordances)."""
    return np.asarray(dataset.columns(dataset.schema.affordance_names))


def with_words(dataset: Dataset, presence: np.ndarray) -> Dataset:
    """``dataset`` with its word columns replaced by ``presence`` (n, n_words) 0/1."""
    schema: Schema = dataset.schema
    data = np.array(dataset.data, copy=True)
    idx = list(schema.indices(schema.word_names))
    # Word nodes have values ("-", word): index 1 means present.
    data[:, idx] = np.asarray(presence, dtype=np.int64)
    return Dataset(schema, data)


def parent_set_differences(
    structure: Structure, reference: Structure, words: Sequence[str]
) -> Mapping[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    """Words whose parent set differs: word -> (parents here, parents in ``reference``)."""
    out = {}
    for w in words:
        a, b = structure.parents_of(w), reference.parents_of(w)
        if set(a) != set(b):
            out[w] = (a, b)
    return out
