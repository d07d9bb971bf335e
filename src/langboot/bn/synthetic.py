"""Random word-affordance networks and data sampled from them (for scaling studies).

A synthetic problem has the paper's shape at any size: ``n_affordances`` affordance
nodes (the first four, like Action, Color, Shape and Size, without parents; every later
one with up to ``max_affordance_parents`` parents among the nodes before it) and
``n_words`` binary word nodes, each with up to ``max_word_parents`` affordance parents
or none (function words). CPT rows are Dirichlet draws; a word's probability of being
said is low in most parent configurations and high in a few, as for the paper's
content words. Everything comes from one ``numpy.random.Generator`` seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from langboot.bn.structure import Structure
from langboot.data.dataset import Dataset
from langboot.data.schema import Schema, Variable

#: Cardinalities of the affordance nodes in order: the paper's eight, then more.
AFFORDANCE_CARDINALITIES = (3, 4, 2, 3, 3, 3, 2, 2, 3, 2, 4, 3, 2, 3, 2, 3)
#: The paper's affordance node names, then generic ones.
AFFORDANCE_NAMES = ("Action", "Color", "Shape", "Size", "ObjVel", "ObjHandVel", "HandVel", "Contact")
N_ROOTS = 4


@dataclass(frozen=True, eq=False)
class SyntheticProblem:
    """A random network and what it generates.

    Attributes
    ----------
    schema : Schema
    structure : Structure
        The generating structure.
    cpts : dict node -> ndarray of shape (card(parent_1), ..., card(node))
    """

    schema: Schema
    structure: Structure
    cpts: dict[str, np.ndarray]

    def sample(self, n: int, seed: int | np.random.Generator = 0) -> Dataset:
        """``n`` examples by ancestral sampling, shape (n, n_nodes)."""
        rng = np.random.default_rng(seed)
        schema = self.schema
        cols = np.zeros((len(schema), n), dtype=np.int64)  # one contiguous row per node
        for node in self.structure.topological_order():
            j = schema.index(node)
            parents = self.structure.parents_of(node)
            cfg = np.zeros(n, dtype=np.int64)
            for p in parents:
                cfg = cfg * schema[p].cardinality + cols[schema.index(p)]
            r = schema[node].cardinality
            table = self.cpts[node].reshape(-1, r)
            u = rng.random(n)
            if r == 2:
                cols[j] = u < table[cfg, 1]
                continue
            cum = np.cumsum(table, axis=1)
            value = np.zeros(n, dtype=np.int64)
            for v in range(r - 1):
                value += u >= cum[cfg, v]
            cols[j] = value
        return Dataset(schema, np.ascontiguousarray(cols.T))

    def instructions(
        self, n: int, seed: int | np.random.Generator = 0, words: tuple[int, int] = (1, 3)
    ) -> list[tuple[str, ...]]:
        """``n`` random instructions: each a few distinct words of the vocabulary."""
        rng = np.random.default_rng(seed)
        vocab = self.schema.word_names
        out = []
        for _ in range(n):
            k = int(rng.integers(words[0], words[1] + 1))
            out.append(tuple(vocab[i] for i in rng.choice(len(vocab), size=min(k, len(vocab)), replace=False)))
        return out


def random_problem(
    n_affordances: int = 8,
    n_words: int = 49,
    *,
    seed: int = 0,
    max_affordance_parents: int = 2,
    max_word_parents: int = 2,
    function_word_share: float = 0.15,
    cardinalities: tuple[int, ...] | None = None,
) -> SyntheticProblem:
    """A random word-affordance network (see the module docstring).

    Parameters
    ----------
    n_affordances : int
        Affordance nodes (at least 4).
    n_words : int
        Word nodes.
    seed : int
    max_affordance_parents, max_word_parents : int
    function_word_share : float
        Share of words without parents (said independently of the experiment).
    cardinalities : tuple of int, optional
        Value counts of the affordance nodes (default ``AFFORDANCE_CARDINALITIES``).
    """
    if n_affordances < N_ROOTS:
        raise ValueError(f"the parameter n_affordances of random_problem must be >= {N_ROOTS}; got {n_affordances}")
    if n_words < 1:
        raise ValueError(f"the parameter n_words of random_problem must be >= 1; got {n_words}")
    cards = tuple(cardinalities or AFFORDANCE_CARDINALITIES)
    if len(cards) < n_affordances:
        raise ValueError(f"cardinalities must give at least {n_affordances} values; got {len(cards)}")
    rng = np.random.default_rng(seed)
    names = [AFFORDANCE_NAMES[i] if i < len(AFFORDANCE_NAMES) else f"Aff{i + 1}" for i in range(n_affordances)]
    variables = [Variable(nm, "affordance", tuple(f"v{k}" for k in range(cards[i]))) for i, nm in enumerate(names)]
    words = [f"w{i:04d}" for i in range(n_words)]
    variables += [Variable.word(w) for w in words]
    schema = Schema(tuple(variables))
    parents: dict[str, tuple[str, ...]] = {}
    cpts: dict[str, np.ndarray] = {}
    for i, nm in enumerate(names):
        if i < N_ROOTS:
            ps: tuple[str, ...] = ()
        else:
            k = int(rng.integers(1, min(max_affordance_parents, i) + 1))
            ps = tuple(names[j] for j in sorted(rng.choice(i, size=k, replace=False)))
        parents[nm] = ps
        shape = tuple(cards[names.index(p)] for p in ps)
        # Peaked rows: effects mostly follow their causes.
        rows = rng.dirichlet(np.full(cards[i], 0.5), size=int(np.prod(shape, dtype=np.int64)))
        cpts[nm] = rows.reshape(shape + (cards[i],))
    for w in words:
        if rng.random() < function_word_share:
            ps = ()
            p_said = rng.uniform(0.2, 0.6, size=1)
        else:
            k = int(rng.integers(1, max_word_parents + 1))
            ps = tuple(names[j] for j in sorted(rng.choice(n_affordances, size=k, replace=False)))
            q = int(np.prod([cards[names.index(p)] for p in ps]))
            # Said in one or two parent configurations (its meaning), rarely otherwise.
            p_said = rng.uniform(0.0, 0.05, size=q)
            hot = rng.choice(q, size=min(q, int(rng.integers(1, 3))), replace=False)
            p_said[hot] = rng.uniform(0.3, 0.9, size=len(hot))
        parents[w] = ps
        shape = tuple(cards[names.index(p)] for p in ps)
        cpts[w] = np.stack([1 - p_said, p_said], axis=-1).reshape(shape + (2,))
    structure = Structure.from_parents(parents, schema)
    return SyntheticProblem(schema, structure, cpts)
