"""Word lattices: reading pocketsphinx's HTK lattices, word posteriors and distinct N-best.

pocketsphinx writes lattices only in HTK's SLF format (``Lattice.write_htk``). In
that file every node is a word hypothesis with its *start* time; a link S -> E carries
the acoustic log-likelihood ``a`` (natural log) of the word of its *source* node S.
The start node is the first word of the utterance and the end node is ``!SENT_END``;
fillers (silence, noise) are written as ``!NULL``.

The score of a path is ``acoustic_scale * sum(a + penalty(word))`` over its links,
where the penalty stands for the grammar: the loop grammar gives every word the same
probability 1/V, weighted like pocketsphinx does (``lw * ln(1/V) + ln(wip)``, with
pocketsphinx's defaults lw = 6.5, wip = 0.65), and a filler ``ln(silprob)``
(silprob = 0.005). The posterior of a path is its exponentiated score normalised by the
sum over all paths (a forward pass). An acoustic scale of about 1/10 gives word
posteriors that are well calibrated on the synthesized corpus.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from langboot.errors import DataFormatError

FILLER = "!NULL"
SENT_END = "!SENT_END"
SENT_START = "!SENT_START"
DEFAULT_ACOUSTIC_SCALE = 0.1
LANGUAGE_WEIGHT = 6.5
WORD_INSERTION_PENALTY = 0.65
SILENCE_PROB = 0.005


@dataclass(frozen=True, eq=False)
class Lattice:
    """A word lattice (a DAG).

    Attributes
    ----------
    words : tuple of str, length n_nodes
        Word of each node (``!NULL`` for fillers, ``!SENT_END``, ``!SENT_START``).
    times : ndarray of shape (n_nodes,)
        Start time of each node's word in seconds.
    sources, targets : ndarray of shape (n_links,), int
        Node indices of each link.
    acoustic : ndarray of shape (n_links,)
        Acoustic log-likelihood (natural log) of the source node's word on each link.
    start, end : int
        The start and end nodes.
    """

    words: tuple[str, ...]
    times: np.ndarray
    sources: np.ndarray
    targets: np.ndarray
    acoustic: np.ndarray
    start: int
    end: int

    @property
    def n_nodes(self) -> int:
        """Number of nodes (word hypotheses, including the start and end nodes)."""
        return len(self.words)

    @property
    def n_links(self) -> int:
        """Number of links between nodes."""
        return int(self.sources.size)

    def link_order(self) -> np.ndarray:
        """Links in a topological order (by the start time of their source, then id)."""
        return np.lexsort((self.sources, self.times[self.sources]))

    def log_weights(
        self,
        vocabulary_size: int,
        acoustic_scale: float = DEFAULT_ACOUSTIC_SCALE,
        language_weight: float = LANGUAGE_WEIGHT,
        word_insertion_penalty: float = WORD_INSERTION_PENALTY,
        silence_prob: float = SILENCE_PROB,
    ) -> np.ndarray:
        """Scaled log weight of each link, shape (n_links,) (see the module docstring)."""
        word_pen = language_weight * math.log(1.0 / max(vocabulary_size, 1)) + math.log(
            word_insertion_penalty
        )
        pen = np.array(
            [
                math.log(silence_prob) if w == FILLER else 0.0 if w in (SENT_END, SENT_START) else word_pen
                for w in self.words
            ]
        )
        return acoustic_scale * (self.acoustic + pen[self.sources])


def parse_htk(text: str, *, source: str | Path = "<lattice>") -> Lattice:
    """Parse the HTK SLF text that pocketsphinx writes."""
    start = end = None
    nodes: dict[int, tuple[str, float]] = {}
    links: list[tuple[int, int, float]] = []
    for n, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
        try:
            if "I" in fields:
                nodes[int(fields["I"])] = (fields.get("W", FILLER), float(fields.get("t", "0")))
            elif "J" in fields:
                links.append((int(fields["S"]), int(fields["E"]), float(fields.get("a", "0"))))
            elif "start" in fields:
                start = int(fields["start"])
            elif "end" in fields:
                end = int(fields["end"])
        except (KeyError, ValueError) as exc:
            raise DataFormatError(f"bad lattice line {line!r} ({exc})", path=source, line=n) from None
    if start is None or end is None or not nodes:
        raise DataFormatError("not an HTK lattice: no start, end or nodes", path=source)
    n_nodes = max(nodes) + 1
    if set(nodes) != set(range(n_nodes)):
        raise DataFormatError("lattice node ids are not 0..N-1", path=source)
    words = tuple(nodes[i][0] for i in range(n_nodes))
    times = np.array([nodes[i][1] for i in range(n_nodes)])
    arr = np.array(links, dtype=np.float64).reshape(-1, 3)
    src, tgt = arr[:, 0].astype(np.int64), arr[:, 1].astype(np.int64)
    if src.size and (src.max() >= n_nodes or tgt.max() >= n_nodes):
        raise DataFormatError("a lattice link names an unknown node", path=source)
    return Lattice(words, times, src, tgt, arr[:, 2].copy(), start, end)


def word_posteriors(
    lattice: Lattice,
    vocabulary: Sequence[str],
    *,
    acoustic_scale: float = DEFAULT_ACOUSTIC_SCALE,
    floor: float = 1e-3,
) -> dict[str, float]:
    """The probability that each vocabulary word occurs in the utterance.

    Exact under the lattice's path distribution: p(w occurs) = 1 - Z_{-w} / Z, where Z
    sums the weights of all paths and Z_{-w} those of the paths that never pass through
    ``w``. All V + 1 sums come from one forward pass over the links with V + 1 columns
    (column k drops the links of word k). Words the search pruned from the lattice get
    probability ``floor`` instead of 0 (they were not impossible, only unlikely), and
    every value is clipped to [floor, 1].

    Returns
    -------
    dict
        word -> probability, for every word of ``vocabulary``.
    """
    vocab = list(vocabulary)
    index = {w: i for i, w in enumerate(vocab)}
    v = len(vocab)
    weights = lattice.log_weights(v, acoustic_scale)
    word_of_node = np.array([index.get(w, -1) for w in lattice.words])
    alpha = np.full((lattice.n_nodes, v + 1), -np.inf)
    alpha[lattice.start] = 0.0
    src, tgt = lattice.sources, lattice.targets
    for link in lattice.link_order().tolist():
        s, e = src[link], tgt[link]
        row = alpha[s] + weights[link]
        k = word_of_node[s]
        if k >= 0:
            row[k] = -np.inf
        np.logaddexp(alpha[e], row, out=alpha[e])
    total = alpha[lattice.end, v]
    if not np.isfinite(total):
        raise DataFormatError("the lattice has no path from its start to its end")
    p = 1.0 - np.exp(np.minimum(alpha[lattice.end, :v] - total, 0.0))
    p = np.clip(p, floor, 1.0)
    return dict(zip(vocab, p.tolist(), strict=True))


def nbest(
    lattice: Lattice,
    vocabulary: Sequence[str],
    n: int = 10,
    *,
    acoustic_scale: float = DEFAULT_ACOUSTIC_SCALE,
    max_expansions: int = 50_000,
) -> list[tuple[tuple[str, ...], float]]:
    """The ``n`` best *distinct* word sequences of the lattice and their probabilities.

    A* search over (node, words so far) states with the exact best-completion score as
    heuristic, so the states leave the queue best first and each distinct word sequence
    is found once, with the score of its best path. The probabilities are those scores
    exponentiated and normalised over the returned list (they sum to 1). Fillers and
    sentence markers are not words of a hypothesis.

    Returns
    -------
    list of (tuple of str, float)
        Best first.
    """
    if n < 1:
        raise ValueError(f"the parameter n of nbest must be >= 1; got {n}")
    vocab = set(vocabulary)
    weights = lattice.log_weights(len(vocabulary), acoustic_scale)
    src, tgt = lattice.sources, lattice.targets
    out_links: list[list[int]] = [[] for _ in range(lattice.n_nodes)]
    for link in range(lattice.n_links):
        out_links[src[link]].append(link)
    # Best completion score of each node (Viterbi backwards, reverse topological order).
    best_to_end = np.full(lattice.n_nodes, -np.inf)
    best_to_end[lattice.end] = 0.0
    for link in lattice.link_order()[::-1].tolist():
        cand = weights[link] + best_to_end[tgt[link]]
        if cand > best_to_end[src[link]]:
            best_to_end[src[link]] = cand

    def label(node: int) -> tuple[str, ...]:
        w = lattice.words[node]
        return (w,) if w in vocab else ()

    start_words = label(lattice.start)
    heap: list[tuple[float, int, int, float, tuple[str, ...]]] = [
        (-best_to_end[lattice.start], 0, lattice.start, 0.0, start_words)
    ]
    seen: set[tuple[int, tuple[str, ...]]] = set()
    results: list[tuple[tuple[str, ...], float]] = []
    counter = 1
    expansions = 0
    while heap and len(results) < n and expansions < max_expansions:
        _, _, node, g, words = heapq.heappop(heap)
        if (node, words) in seen:
            continue
        seen.add((node, words))
        expansions += 1
        if node == lattice.end:
            results.append((words, g))
            continue
        for link in out_links[node]:
            e = int(tgt[link])
            if not np.isfinite(best_to_end[e]):
                continue
            w2 = words + label(e)
            if (e, w2) in seen:
                continue
            g2 = g + weights[link]
            heapq.heappush(heap, (-(g2 + best_to_end[e]), counter, e, g2, w2))
            counter += 1
    if not results:
        return []
    scores = np.array([s for _, s in results])
    probs = np.exp(scores - np.logaddexp.reduce(scores))
    probs /= probs.sum()
    return [(words, float(p)) for (words, _), p in zip(results, probs, strict=True)]
