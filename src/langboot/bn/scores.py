"""Decomposable family scores (docs/method.md#k2).

Every function takes counts of shape ``(..., q, r)`` (leading axes = several children
or several candidate parent sets scored at once) and returns one score per leading
index. ``q`` may be given explicitly (broadcast over the leading axes) when candidate
parent sets with fewer configurations are padded with all-zero rows: such rows add
nothing to any of the scores, but the priors and the BIC penalty depend on the true q.
"""

from __future__ import annotations

import functools
from typing import Literal

import numpy as np

from langboot.bn.priors import Prior

ScoreName = Literal["bic", "bdeu", "k2"]
SCORES: tuple[str, ...] = ("bic", "bdeu", "k2")


def _xlogx(x: np.ndarray) -> np.ndarray:
    """``x log x`` with ``0 log 0 = 0`` (numpy's vectorised log is faster than xlogy)."""
    return x * np.log(np.where(x > 0, x, 1.0))


@functools.lru_cache(maxsize=8)
def xlogx_table(n_max: int) -> np.ndarray:
    """``k log k`` for ``k = 0..n_max`` (read-only), by the same formula as :func:`_xlogx`.

    With integer counts (hard data) a look-up replaces a logarithm per cell and gives
    bit-identical values.
    """
    table = _xlogx(np.arange(n_max + 1, dtype=np.float64))
    table.flags.writeable = False
    return table


def _xlogx_of(x: np.ndarray, table: np.ndarray | None) -> np.ndarray:
    if table is None:
        return _xlogx(x)
    return table[x.astype(np.intp)]


def _q(counts: np.ndarray, q) -> np.ndarray:
    return np.asarray(counts.shape[-2] if q is None else q, dtype=np.float64)


def log_likelihood(counts: np.ndarray, prior: Prior, q=None, xlogx: np.ndarray | None = None) -> np.ndarray:
    """Log-likelihood of the data under the CPT estimated with ``prior``.

    ``sum_jk N_ijk log theta_jk`` with ``theta_jk = (N_jk + a) / (N_j + r a)`` and
    ``a`` the prior's pseudo count (0 for maximum likelihood, where ``0 log 0 = 0``).
    ``xlogx`` (maximum likelihood only): a :func:`xlogx_table` covering the counts,
    which must then be integers.
    """
    r = counts.shape[-1]
    nj = counts.sum(axis=-1, keepdims=True)
    if prior.kind == "ml":
        # sum N_jk log(N_jk / N_j) = sum N_jk log N_jk - sum N_j log N_j: no divisions.
        return _xlogx_of(counts, xlogx).sum(axis=(-2, -1)) - _xlogx_of(nj, xlogx).sum(axis=(-2, -1))
    a = np.asarray(prior.pseudo_count(_q(counts, q), r))[..., None, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        theta = (counts + a) / (nj + r * a)
    return (counts * np.log(np.where(counts > 0, theta, 1.0))).sum(axis=(-2, -1))


def bic_score(counts: np.ndarray, n_examples: int, prior: Prior, q=None, xlogx: np.ndarray | None = None) -> np.ndarray:
    """BIC family score: log-likelihood minus ``0.5 * q * (r - 1) * log(N)``."""
    r = counts.shape[-1]
    return log_likelihood(counts, prior, q, xlogx) - 0.5 * _q(counts, q) * (r - 1) * np.log(n_examples)


def bdeu_score(counts: np.ndarray, ess: float = 1.0, q=None) -> np.ndarray:
    """Bayesian Dirichlet equivalent uniform score (Heckerman et al. 1995)."""
    r = counts.shape[-1]
    qq = _q(counts, q)
    aj, ajk = (ess / qq)[..., None], (ess / (qq * r))[..., None, None]
    nj = counts.sum(axis=-1)
    from scipy.special import gammaln  # imported here: scipy.special costs 0.17 s at CLI start-up

    return (gammaln(aj) - gammaln(aj + nj)).sum(axis=-1) + (gammaln(ajk + counts) - gammaln(ajk)).sum(axis=(-2, -1))


def k2_score(counts: np.ndarray) -> np.ndarray:
    """Cooper-Herskovits (K2) score: uniform Dirichlet with all pseudo counts 1."""
    r = counts.shape[-1]
    nj = counts.sum(axis=-1)
    from scipy.special import gammaln

    return (gammaln(r) - gammaln(nj + r)).sum(axis=-1) + gammaln(counts + 1).sum(axis=(-2, -1))


def family_score(
    counts: np.ndarray,
    score: str = "bic",
    *,
    n_examples: int | None = None,
    prior: Prior | None = None,
    ess: float = 1.0,
    q=None,
    xlogx: np.ndarray | None = None,
) -> np.ndarray:
    """Score of a family (or of several children with one parent set) from its counts.

    Parameters
    ----------
    counts : ndarray of shape (..., q, r)
    score : {"bic", "bdeu", "k2"}
    n_examples : int
        Training examples N (BIC penalty); defaults to the total of the counts.
    prior : Prior
        The node's own CPT prior, for the BIC log-likelihood (docs/method.md#scores).
    ess : float
        Equivalent sample size of the BDeu score.
    q : int or ndarray, optional
        True number of parent configurations per leading index (see module docs).
    xlogx : ndarray, optional
        For integer counts and the BIC with maximum likelihood: a :func:`xlogx_table`
        at least as long as the largest count (same values, no logarithms).
    """
    if score == "bic":
        if n_examples is None:
            n_examples = int(round(float(counts.reshape(-1, counts.shape[-2] * counts.shape[-1])[0].sum())))
        return bic_score(counts, n_examples, prior or Prior.ml(), q, xlogx)
    if score == "bdeu":
        return bdeu_score(counts, ess, q)
    if score == "k2":
        return k2_score(counts)
    raise ValueError(f"the parameter score must be one of {', '.join(SCORES)}; got {score!r}")
