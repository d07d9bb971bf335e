"""Scoring the recognizer as in the paper (docs/method.md#speech-scoring).

* Word accuracy A = (N - D - S - I) / N, after a dynamic-programming alignment of the
  reference and the recognized word sequences (``jiwer``).
* Bag-of-words rates per utterance: false rejections (reference words missing from the
  recognized bag) and false acceptances (recognized words not in the reference bag),
  normalised by the number of unique words in the union of the two bags (this is the
  normalisation that reproduces the authors' own files best, docs/method.md#speech-scoring). The
  headline rates are *pooled*: counts summed over utterances divided by the summed
  union sizes (this gives 82.3% / 9.2% / 8.5% on the authors' paired files, as docs/paper.md
  reports); the means of the per-utterance ratios are given too. Over the vocabulary,
  the counts are normalised by the vocabulary size (49).
* The authors' labeled and recognized files list the descriptions in different row
  orders: :func:`pair_rows` pairs them (within each affordance configuration, the
  assignment of rows that minimises the bag differences).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from langboot.data.dataset import Dataset


@dataclass(frozen=True)
class WordAccuracy:
    """Alignment counts and the paper's word accuracy."""

    n_reference: int
    hits: int
    substitutions: int
    deletions: int
    insertions: int

    @property
    def accuracy(self) -> float:
        """(N - D - S - I) / N."""
        n = self.n_reference
        return (n - self.deletions - self.substitutions - self.insertions) / n if n else float("nan")

    @property
    def correct(self) -> float:
        """(N - D - S) / N (ignores insertions)."""
        n = self.n_reference
        return (n - self.deletions - self.substitutions) / n if n else float("nan")


def word_accuracy(references: Sequence[Sequence[str]], hypotheses: Sequence[Sequence[str]]) -> WordAccuracy:
    """Word accuracy of word sequences (each a sequence of words), pooled over utterances."""
    import jiwer

    if len(references) != len(hypotheses):
        raise ValueError(f"got {len(references)} references but {len(hypotheses)} hypotheses")
    n = h = s = d = i = 0
    for ref, hyp in zip(references, hypotheses, strict=True):
        ref, hyp = list(ref), list(hyp)
        if not ref:
            i += len(hyp)
            continue
        if not hyp:
            n += len(ref)
            d += len(ref)
            continue
        out = jiwer.process_words(" ".join(ref), " ".join(hyp))
        n += len(ref)
        h += out.hits
        s += out.substitutions
        d += out.deletions
        i += out.insertions
    return WordAccuracy(n, h, s, d, i)


@dataclass(frozen=True)
class BagScores:
    """Bag-of-words rates.

    ``correct``, ``false_rejection``, ``false_acceptance``: pooled over utterances
    (summed counts / summed sizes of the union of the reference and recognized bags);
    they add up to 1. ``mean_*``: the same ratios per utterance, averaged.
    ``vocabulary_*``: counts per utterance over the vocabulary size, averaged.
    """

    n_utterances: int
    correct: float
    false_rejection: float
    false_acceptance: float
    mean_correct: float
    mean_false_rejection: float
    mean_false_acceptance: float
    vocabulary_accuracy: float
    vocabulary_false_rejection: float
    vocabulary_false_acceptance: float
    vocabulary_size: int


def bag_scores(
    references: Sequence[frozenset[str]], hypotheses: Sequence[frozenset[str]], vocabulary_size: int = 49
) -> BagScores:
    """Bag-of-words rates (docs/method.md#speech-scoring) of paired reference and recognized bags."""
    if len(references) != len(hypotheses):
        raise ValueError(f"got {len(references)} reference bags but {len(hypotheses)} recognized bags")
    if not references:
        raise ValueError("no utterances to score")
    c, fr, fa = [], [], []
    for ref, hyp in zip(references, hypotheses, strict=True):
        ref, hyp = frozenset(ref), frozenset(hyp)
        union = len(ref | hyp)
        if union == 0:
            c.append(1.0)
            fr.append(0.0)
            fa.append(0.0)
            continue
        c.append(len(ref & hyp) / union)
        fr.append(len(ref - hyp) / union)
        fa.append(len(hyp - ref) / union)
    n_fr = np.array([len(frozenset(r) - frozenset(h)) for r, h in zip(references, hypotheses, strict=True)])
    n_fa = np.array([len(frozenset(h) - frozenset(r)) for r, h in zip(references, hypotheses, strict=True)])
    n_hit = np.array([len(frozenset(r) & frozenset(h)) for r, h in zip(references, hypotheses, strict=True)])
    union = max(int((n_hit + n_fr + n_fa).sum()), 1)
    v = float(vocabulary_size)
    return BagScores(
        n_utterances=len(references),
        correct=float(n_hit.sum() / union) if (n_hit + n_fr + n_fa).sum() else 1.0,
        false_rejection=float(n_fr.sum() / union),
        false_acceptance=float(n_fa.sum() / union),
        mean_correct=float(np.mean(c)),
        mean_false_rejection=float(np.mean(fr)),
        mean_false_acceptance=float(np.mean(fa)),
        vocabulary_accuracy=float(np.mean(1 - (n_fr + n_fa) / v)),
        vocabulary_false_rejection=float(np.mean(n_fr / v)),
        vocabulary_false_acceptance=float(np.mean(n_fa / v)),
        vocabulary_size=vocabulary_size,
    )


def pair_rows(labeled: Dataset, recognized: Dataset) -> np.ndarray:
    """Pair the rows of two datasets that hold the same descriptions in other orders.

    Rows can only pair when their affordance values are equal; within each affordance
    configuration the pairing minimises the total number of differing words (a linear
    assignment). Use it to score the authors' recognized file against their labels.

    Returns
    -------
    ndarray of shape (n,), int
        ``recognized`` row paired with each ``labeled`` row.
    """
    from scipy.optimize import linear_sum_assignment

    if labeled.schema != recognized.schema:
        raise ValueError("the two datasets have different schemas")
    if len(labeled) != len(recognized):
        raise ValueError(f"cannot pair {len(labeled)} labeled rows with {len(recognized)} recognized rows")
    aff = list(labeled.schema.indices(labeled.schema.affordance_names))
    groups_l: dict[tuple[int, ...], list[int]] = defaultdict(list)
    groups_r: dict[tuple[int, ...], list[int]] = defaultdict(list)
    for i, row in enumerate(labeled.data[:, aff].tolist()):
        groups_l[tuple(row)].append(i)
    for i, row in enumerate(recognized.data[:, aff].tolist()):
        groups_r[tuple(row)].append(i)
    wl, wr = labeled.word_matrix, recognized.word_matrix
    out = np.full(len(labeled), -1, dtype=np.int64)
    for key, rows_l in groups_l.items():
        rows_r = groups_r.get(key, [])
        if len(rows_r) != len(rows_l):
            raise ValueError(
                f"affordance configuration {key} has {len(rows_l)} labeled rows but "
                f"{len(rows_r)} recognized rows: the files do not hold the same descriptions"
            )
        cost = np.abs(wl[rows_l][:, None, :] - wr[rows_r][None, :, :]).sum(axis=2)
        li, ri = linear_sum_assignment(cost)
        out[np.asarray(rows_l)[li]] = np.asarray(rows_r)[ri]
    return out


@dataclass(frozen=True)
class Calibration:
    """How well word confidences predict the words actually said.

    Attributes
    ----------
    edges : ndarray of shape (n_bins + 1,)
        Confidence bin edges.
    counts : ndarray of shape (n_bins,)
        (utterance, word) pairs per bin.
    mean_confidence, frequency : ndarray of shape (n_bins,)
        Mean confidence in each bin, and how often the word was in the reference there
        (NaN for empty bins). Calibrated confidences have the two equal.
    brier : float
        Mean squared difference between confidence and presence (0 is perfect).
    expected_calibration_error : float
        Count-weighted mean of |mean_confidence - frequency| over the bins.
    """

    edges: np.ndarray
    counts: np.ndarray
    mean_confidence: np.ndarray
    frequency: np.ndarray
    brier: float
    expected_calibration_error: float


def calibration(
    references: Sequence[frozenset[str]],
    confidences: Sequence[dict[str, float]],
    n_bins: int = 10,
) -> Calibration:
    """Calibration of per-word confidences against reference bags, over every vocabulary
    word of every utterance."""
    if len(references) != len(confidences):
        raise ValueError(f"got {len(references)} reference bags but {len(confidences)} confidence maps")
    p, y = [], []
    for ref, conf in zip(references, confidences, strict=True):
        for word, c in conf.items():
            p.append(c)
            y.append(1.0 if word in ref else 0.0)
    pa, ya = np.asarray(p), np.asarray(y)
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    idx = np.clip(np.digitize(pa, edges[1:-1]), 0, n_bins - 1)
    counts = np.bincount(idx, minlength=n_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_c = np.bincount(idx, weights=pa, minlength=n_bins) / counts
        freq = np.bincount(idx, weights=ya, minlength=n_bins) / counts
    ok = counts > 0
    ece = float(np.sum(counts[ok] * np.abs(mean_c[ok] - freq[ok])) / max(counts.sum(), 1))
    return Calibration(edges, counts, mean_c, freq, float(np.mean((pa - ya) ** 2)) if pa.size else float("nan"), ece)
