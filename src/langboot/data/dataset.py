"""Datasets: an integer matrix of value indices plus the schema that encodes it."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from langboot.data.schema import Schema
from langboot.data.vocabulary import tokenize


@dataclass(frozen=True, eq=False)
class Dataset:
    """Examples of a schema.

    Parameters
    ----------
    schema : Schema
        The variables, one per column.
    data : ndarray of shape (n_examples, n_variables), integer
        ``data[i, j]`` is the index of example ``i``'s value of variable ``j``.
        Stored read-only.
    """

    schema: Schema
    data: np.ndarray

    def __post_init__(self) -> None:
        data = np.array(self.data, dtype=np.int64, copy=True)
        if data.ndim != 2 or data.shape[1] != len(self.schema):
            raise ValueError(
                f"the parameter data of Dataset must have shape (n_examples, {len(self.schema)}); got {data.shape}"
            )
        card = np.asarray(self.schema.cardinalities)
        bad = (data < 0) | (data >= card[None, :])
        if bad.any():
            i, j = map(int, np.argwhere(bad)[0])
            raise ValueError(
                f"value index {data[i, j]} of node {self.schema.names[j]!r} in example {i} is outside 0..{card[j] - 1}"
            )
        data.flags.writeable = False
        object.__setattr__(self, "data", data)

    @classmethod
    def from_records(cls, schema: Schema, records: Iterable[Sequence[str]]) -> Dataset:
        """Encode rows of value names (one per schema variable, in order)."""
        rows = [[v.encode(x) for v, x in zip(schema.variables, rec, strict=True)] for rec in records]
        return cls(schema, np.asarray(rows, dtype=np.int64).reshape(-1, len(schema)))

    @classmethod
    def from_experiences(
        cls,
        schema: Schema,
        affordances: Sequence[dict[str, str]],
        descriptions: Sequence[str | Iterable[str]],
    ) -> Dataset:
        """Build a bag-of-words dataset from affordance values and descriptions.

        Words outside the schema's vocabulary are ignored (the bag layout cannot hold them).
        """
        if len(affordances) != len(descriptions):
            raise ValueError(f"got {len(affordances)} affordance records but {len(descriptions)} descriptions")
        data = np.zeros((len(affordances), len(schema)), dtype=np.int64)
        word_cols = {w: schema.index(w) for w in schema.word_names}
        for i, (aff, desc) in enumerate(zip(affordances, descriptions, strict=True)):
            for name in schema.affordance_names:
                data[i, schema.index(name)] = schema.encode(name, aff[name])
            words = tokenize(desc) if isinstance(desc, str) else list(desc)
            for w in words:
                if w in word_cols:
                    data[i, word_cols[w]] = 1
        return cls(schema, data)

    def __len__(self) -> int:
        return self.data.shape[0]

    @property
    def shape(self) -> tuple[int, int]:
        """``(n_examples, n_variables)``, the shape of :attr:`data`.

        With ``len`` and row indexing (``dataset[rows]``), what scikit-learn's
        cross-validation needs to split a dataset into folds (docs/estimator.md).
        """
        return (int(self.data.shape[0]), int(self.data.shape[1]))

    def __getitem__(self, rows: slice | Sequence[int] | np.ndarray | tuple) -> Dataset:
        """The examples at ``rows`` as a new dataset: integer indices, a boolean mask or a slice.

        ``dataset[rows, ...]`` (NumPy's notation for "these rows, all columns", which
        scikit-learn uses to split arrays) is the same. A single integer is refused, as is
        iterating over a dataset: an example alone is not a dataset (use
        ``dataset[[i]]`` or :attr:`data`).

        Examples
        --------
        >>> from langboot.data import Schema, Variable
        >>> schema = Schema((Variable("Action", "affordance", ("grasp", "tap")), Variable.word("rolls")))
        >>> ds = Dataset(schema, [[0, 0], [1, 1], [1, 0]])
        >>> ds[[2, 0]].data.tolist(), ds[ds.column("Action") == 1].data.tolist(), len(ds[1:])
        ([[1, 0], [0, 0]], [[1, 1], [1, 0]], 2)
        """
        key: Any = rows
        if isinstance(key, tuple):
            if not (len(key) == 2 and key[1] is Ellipsis):
                raise IndexError("a Dataset is indexed by rows only: dataset[rows] or dataset[rows, ...]")
            key = key[0]
        if isinstance(key, int | np.integer) or (isinstance(key, np.ndarray) and key.ndim == 0):
            raise TypeError(f"dataset[{key}]: an example alone is not a Dataset; index with a list (dataset[[{key}]])")
        if isinstance(key, slice):
            return Dataset(self.schema, self.data[key])
        index = np.asarray(key)
        if index.dtype == bool:
            if index.shape != (len(self),):
                raise IndexError(f"a boolean mask over a Dataset must have shape ({len(self)},); got {index.shape}")
            return Dataset(self.schema, self.data[index])
        if index.size == 0:
            index = index.astype(np.int64)
        if index.ndim != 1 or not np.issubdtype(index.dtype, np.integer):
            raise IndexError(f"a Dataset is indexed by a 1-D array of row numbers or a mask; got {index.dtype} "
                             f"of shape {index.shape}")
        return self.subset(index)

    #: Not iterable (``__getitem__`` would otherwise make ``iter`` try integers).
    __iter__ = None

    @property
    def n_examples(self) -> int:
        """Number of examples (rows)."""
        return self.data.shape[0]

    def column(self, name: str) -> np.ndarray:
        """Value indices of one variable, shape (n_examples,).

        Examples
        --------
        >>> from langboot.data import Schema, Variable
        >>> schema = Schema((Variable("Action", "affordance", ("grasp", "tap")), Variable.word("rolls")))
        >>> Dataset(schema, [[0, 0], [1, 1], [1, 0]]).column("Action").tolist()
        [0, 1, 1]
        """
        return self.data[:, self.schema.index(name)]

    def columns(self, names: Iterable[str]) -> np.ndarray:
        """Value indices of several variables, shape (n_examples, n_names), in the order given."""
        return self.data[:, list(self.schema.indices(names))]

    @property
    def word_matrix(self) -> np.ndarray:
        """Presence matrix of shape (n_examples, n_words) of the word nodes, 0/1."""
        return self.columns(self.schema.word_names)

    def subset(self, rows: Sequence[int] | np.ndarray) -> Dataset:
        """The examples at ``rows`` (in that order, repetitions allowed), as a new dataset.

        Examples
        --------
        >>> from langboot.data import Schema, Variable
        >>> schema = Schema((Variable("Action", "affordance", ("grasp", "tap")), Variable.word("rolls")))
        >>> Dataset(schema, [[0, 0], [1, 1], [1, 0]]).subset([2, 0]).data.tolist()
        [[1, 0], [0, 0]]
        """
        return Dataset(self.schema, self.data[np.asarray(rows, dtype=np.int64)])

    def records(self) -> list[list[str]]:
        """Rows as value names."""
        values = [v.values for v in self.schema.variables]
        return [[values[j][x] for j, x in enumerate(row)] for row in self.data.tolist()]

    def bags(self) -> list[frozenset[str]]:
        """The bag of words of each example."""
        words = np.asarray(self.schema.word_names, dtype=object)
        wm = self.word_matrix.astype(bool)
        return [frozenset(words[r].tolist()) for r in wm]

    def word_counts(self) -> dict[str, int]:
        """How many examples contain each word (the paper's word occurrence histogram)."""
        return dict(zip(self.schema.word_names, self.word_matrix.sum(axis=0).tolist(), strict=True))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Dataset):
            return NotImplemented
        return self.schema == other.schema and np.array_equal(self.data, other.data)

    __hash__ = None  # type: ignore[assignment]
