"""How much an experiment would teach a network: Dirichlet posteriors and information gain.

With complete data and a Dirichlet prior on every CPT row (the affordance nodes' BDeu
prior, docs/method.md#parameters), the posterior of each row is again a Dirichlet,
``alpha = counts + pseudo count``, and the rows are independent. The fitted CPT is the
posterior mean ``alpha / alpha.sum()``, which is also the posterior predictive.

The *expected information gain* of an experiment whose inputs are fixed (e.g. the
action and the object's features) and whose outcome nodes ``Y_1..Y_k`` (in topological
order) are then observed is the mutual information between the outcome and the
parameters, ``I(Y; theta)``. By the chain rule, ``I(Y; theta) = sum_i I(Y_i; theta |
Y_<i)``; once the inputs and ``Y_<i`` are given, ``Y_i`` depends on one row of its CPT
only, whose posterior is untouched by ``Y_<i`` (rows are independent a priori and
``Y_<i`` does not depend on that row). So

    EIG = sum_i  sum_u  P(pa_i = u | inputs)  I_Dir(alpha_{i, u}),

the expected mutual information of the Dirichlet rows the outcome will land in, where
``I_Dir(alpha) = H(alpha / alpha_0) - E_theta[H(theta)]`` and
``E_theta[H(theta)] = psi(alpha_0 + 1) - sum_k (alpha_k / alpha_0) psi(alpha_k + 1)``.
An unseen row (tiny BDeu pseudo counts) is worth almost ``log r`` nats; a row seen many
times with one outcome is worth almost nothing; a row seen ``n`` times with several
outcomes keeps about ``(r_eff - 1) / (2 n)`` nats. All values are in nats.

The gain is about the parameters of a *given* structure: it does not value finding new
arcs (the structure search is rerun on the new data by the caller).
"""

from __future__ import annotations

import string
from collections.abc import Mapping, Sequence

import numpy as np

from langboot.bn.counting import family_counts
from langboot.bn.priors import Prior
from langboot.bn.structure import Structure
from langboot.data.schema import Schema


def dirichlet_posteriors(
    data: np.ndarray,
    schema: Schema,
    structure: Structure,
    priors: Mapping[str, Prior],
    nodes: Sequence[str] | None = None,
) -> dict[str, np.ndarray]:
    """The Dirichlet posterior of every CPT row: counts plus the prior's pseudo counts.

    Parameters
    ----------
    data : ndarray of shape (n_examples, n_variables), int
    schema : Schema
    structure : Structure
    priors : mapping node -> Prior
        Each node's CPT prior; it must be proper (``"bdeu"`` or ``"dirichlet"``): the
        maximum-likelihood "prior" has no posterior.
    nodes : sequence of str, optional
        The nodes wanted (default: every node of the structure).

    Returns
    -------
    dict node -> ndarray of shape (card(parent_1), ..., card(parent_k), card(node))
        The ``alpha`` of each row; ``alpha / alpha.sum(-1)`` is the CPT that
        :func:`~langboot.bn.cpt.fit_cpts` estimates with the same prior.

    Raises
    ------
    ValueError
        For a node whose prior is maximum likelihood.
    """
    cards = schema.cardinalities
    out = {}
    for node in structure.nodes if nodes is None else nodes:
        prior = priors.get(node, Prior.ml())
        if prior.kind == "ml":
            raise ValueError(f"the node {node!r} has a maximum-likelihood prior: its CPT rows have no Dirichlet "
                             "posterior (use a 'bdeu' or 'dirichlet' prior)")
        col = schema.index(node)
        ps = structure.parents_of(node)
        pcols = list(schema.indices(ps))
        r = cards[col]
        counts = family_counts(np.asarray(data), [col], pcols, cards, r)[0]
        q = counts.shape[0]
        alpha = counts + prior.pseudo_count(q, r)
        out[node] = alpha.reshape(tuple(cards[c] for c in pcols) + (r,))
    return out


def dirichlet_information(alpha: np.ndarray) -> np.ndarray:
    """Mutual information between one draw ``Y ~ Cat(theta)`` and ``theta ~ Dir(alpha)``.

    Parameters
    ----------
    alpha : ndarray of shape (..., r)
        Positive Dirichlet parameters, one row per last axis.

    Returns
    -------
    ndarray of shape (...)
        ``H(E[theta]) - E[H(theta)]`` in nats, in ``[0, log r)``.

    Examples
    --------
    A uniform Beta(1, 1): ``log 2 - 1/2``.

    >>> float(dirichlet_information(np.array([1.0, 1.0]))).__round__(4)
    0.1931
    """
    alpha = np.asarray(alpha, dtype=np.float64)
    if alpha.ndim == 0 or alpha.shape[-1] < 2:
        raise ValueError(f"the parameter alpha of dirichlet_information must have at least 2 values on its last "
                         f"axis; got shape {alpha.shape}")
    if not (np.isfinite(alpha).all() and (alpha > 0).all()):
        raise ValueError("the parameter alpha of dirichlet_information must be positive and finite")
    from scipy.special import digamma  # only exploration scores information: a model loads and answers without SciPy

    a0 = alpha.sum(axis=-1)
    p = alpha / a0[..., None]
    h_mean = -(p * np.log(p)).sum(axis=-1)
    expected_h = digamma(a0 + 1.0) - (p * digamma(alpha + 1.0)).sum(axis=-1)
    return np.maximum(h_mean - expected_h, 0.0)  # >= 0 in exact arithmetic (rounding only)


def _check_inputs(structure: Structure, fixed: Mapping[str, int], outcomes: Sequence[str]) -> list[str]:
    """The outcome nodes in topological order; every parent must be fixed or an outcome."""
    outs = set(outcomes)
    if len(outs) != len(outcomes):
        raise ValueError(f"the outcome nodes repeat a node: {list(outcomes)}")
    both = outs & set(fixed)
    if both:
        raise ValueError(f"node(s) {sorted(both)} are both fixed and outcomes")
    for node in outcomes:
        for p in structure.parents_of(node):
            if p not in outs and p not in fixed:
                raise ValueError(f"the parent {p!r} of the outcome node {node!r} is neither fixed nor an outcome")
    order = structure.topological_order()
    return sorted(outcomes, key=order.index)


def _walk(
    cpts: Mapping[str, np.ndarray],
    structure: Structure,
    fixed: Mapping[str, int],
    outcomes: Sequence[str],
    alphas: Mapping[str, np.ndarray] | None = None,
) -> tuple[np.ndarray, list[str], float]:
    """The joint of the outcomes given ``fixed`` (axes in topological order), and with
    ``alphas`` the expected information of the rows the outcome lands in."""
    order = _check_inputs(structure, fixed, outcomes)
    letters = dict(zip(order, string.ascii_letters, strict=False))
    if len(order) > len(string.ascii_letters):
        raise ValueError(f"at most {len(string.ascii_letters)} outcome nodes; got {len(order)}")
    joint = np.ones(())
    done: list[str] = []
    gain = 0.0
    for node in order:
        ps = structure.parents_of(node)
        idx = tuple(fixed[p] if p in fixed else slice(None) for p in ps)
        free = [p for p in ps if p not in fixed]
        sub = np.asarray(cpts[node])[idx]
        here = "".join(letters[d] for d in done)
        pa = "".join(letters[p] for p in free)
        if alphas is not None:
            marginal = np.einsum(f"{here}->{pa}", joint)
            gain += float((marginal * dirichlet_information(np.asarray(alphas[node])[idx])).sum())
        joint = np.einsum(f"{here},{pa}{letters[node]}->{here}{letters[node]}", joint, sub)
        done.append(node)
    return joint, done, gain


def outcome_distribution(
    cpts: Mapping[str, np.ndarray],
    structure: Structure,
    fixed: Mapping[str, int],
    outcomes: Sequence[str],
) -> np.ndarray:
    """The joint distribution of ``outcomes`` when the nodes of ``fixed`` are set.

    The nodes of ``fixed`` are set by intervention (here: chosen by the robot or the
    experimenter, with no parents of their own); every parent of an outcome node must be
    fixed or an outcome.

    Parameters
    ----------
    cpts : mapping node -> ndarray
        As :attr:`BayesNet.cpts <langboot.bn.network.BayesNet.cpts>`.
    structure : Structure
    fixed : mapping node -> value index
    outcomes : sequence of str

    Returns
    -------
    ndarray of shape (card(outcomes[0]), card(outcomes[1]), ...)
        Axes in the order of ``outcomes``; sums to 1 (or 0 where an all-zero maximum
        likelihood row is reached).
    """
    joint, done, _ = _walk(cpts, structure, fixed, outcomes)
    return np.transpose(joint, [done.index(n) for n in outcomes]) if done else joint


def predictive_entropy(
    cpts: Mapping[str, np.ndarray],
    structure: Structure,
    fixed: Mapping[str, int],
    outcomes: Sequence[str],
) -> float:
    """Entropy (nats) of the joint of ``outcomes`` given ``fixed`` (:func:`outcome_distribution`)."""
    p = outcome_distribution(cpts, structure, fixed, outcomes).ravel()
    p = p[p > 0]
    return float(-(p * np.log(p)).sum())


def expected_information_gain(
    alphas: Mapping[str, np.ndarray],
    structure: Structure,
    fixed: Mapping[str, int],
    outcomes: Sequence[str],
) -> float:
    """Expected information (nats) that observing ``outcomes`` under ``fixed`` gives about
    the CPT parameters of the outcome nodes (module docstring).

    Parameters
    ----------
    alphas : mapping node -> ndarray
        Dirichlet posteriors of at least the outcome nodes (:func:`dirichlet_posteriors`).
    structure : Structure
    fixed : mapping node -> value index
    outcomes : sequence of str

    Returns
    -------
    float
        ``I(outcomes; theta | fixed)``, between 0 and ``sum log card(outcome)``.

    Examples
    --------
    One binary outcome of one binary input: the input value never tried is worth more
    than the one tried 20 times with always the same result.

    >>> s = Structure.from_parents({"A": (), "Y": ("A",)})
    >>> alphas = {"Y": np.array([[20.25, 0.25], [0.25, 0.25]])}
    >>> [round(expected_information_gain(alphas, s, {"A": a}, ["Y"]), 3) for a in (0, 1)]
    [0.014, 0.429]
    """
    cpts = {n: np.asarray(alphas[n]) / np.asarray(alphas[n]).sum(axis=-1, keepdims=True) for n in outcomes}
    return _walk(cpts, structure, fixed, outcomes, alphas)[2]
