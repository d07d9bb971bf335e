"""A fitted discrete Bayesian network: schema, structure and CPTs (immutable)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from langboot._frozen import FrozenMapping
from langboot.bn.structure import Structure
from langboot.data.schema import Schema


@dataclass(frozen=True, eq=False)
class BayesNet:
    """A discrete Bayesian network.

    Parameters
    ----------
    schema : Schema
    structure : Structure
        Over exactly the schema's nodes.
    cpts : mapping node -> ndarray
        Shape ``(card(parent_1), ..., card(parent_k), card(node))``; rows sum to 1, or
        to 0 for parent configurations never seen (maximum likelihood word CPTs).
        Kept as a read-only mapping of read-only copies.
    """

    schema: Schema
    structure: Structure
    cpts: Mapping[str, np.ndarray]

    def __post_init__(self) -> None:
        if set(self.structure.nodes) != set(self.schema.names):
            missing = set(self.schema.names) ^ set(self.structure.nodes)
            raise ValueError(f"structure and schema disagree on nodes: {sorted(missing)[:5]}")
        cpts = {}
        for node, ps in self.structure:
            cpt = np.asarray(self.cpts[node], dtype=np.float64)
            if not np.isfinite(cpt).all():
                raise ValueError(f"CPT of {node!r} has NaN or infinite entries")
            if cpt.flags.writeable or not cpt.flags.c_contiguous:
                cpt = np.array(cpt, copy=True)  # never share a caller's mutable array
            want = tuple(self.schema[p].cardinality for p in ps) + (self.schema[node].cardinality,)
            if cpt.shape != want:
                raise ValueError(f"CPT of {node!r} has shape {cpt.shape}, expected {want}")
            if (cpt < 0).any():
                raise ValueError(f"CPT of {node!r} has negative entries")
            sums = cpt.sum(axis=-1)
            if not np.all((np.abs(sums - 1) < 1e-9) | (sums == 0)):
                raise ValueError(f"rows of the CPT of {node!r} must sum to 1 (or 0 if unseen)")
            cpt.flags.writeable = False
            cpts[node] = cpt
        object.__setattr__(self, "cpts", FrozenMapping(cpts))

    @classmethod
    def _from_fitted(cls, schema: Schema, structure: Structure, cpts: Mapping[str, np.ndarray]) -> BayesNet:
        """Skip validation for CPTs that :func:`fit_cpts` just built (read-only, normalised)."""
        net = object.__new__(cls)
        object.__setattr__(net, "schema", schema)
        object.__setattr__(net, "structure", structure)
        object.__setattr__(net, "cpts", FrozenMapping(cpts))
        return net

    def __reduce__(self):  # noqa: ANN204 - unpickled arrays come back writable: re-freeze them
        return (type(self), (self.schema, self.structure, dict(self.cpts)))

    def cpt(self, node: str) -> np.ndarray:
        """The CPT of ``node``: shape (card(parent_1), ..., card(parent_k), card(node)), read-only."""
        return self.cpts[node]

    def to_dict(self) -> dict:
        """Schema, structure and CPTs as JSON-ready lists (the network part of a model file)."""
        return {
            "schema": self.schema.to_dict(),
            "structure": self.structure.to_dict(),
            "cpts": {n: self.cpts[n].tolist() for n in self.structure.nodes},
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> BayesNet:
        """The network of :meth:`to_dict`, checked (size limits, every CPT present and well-formed).

        Raises
        ------
        TypeError, ValueError
            If a field has the wrong type or shape.
        """
        from langboot import limits

        schema = Schema.from_dict(d["schema"])
        limits.check_schema({v.name: v.cardinality for v in schema}, list(schema.affordance_names))
        structure = Structure.from_dict(d["structure"])
        if not isinstance(d["cpts"], Mapping):
            raise TypeError(f"cpts must map each node to its table; got a {type(d['cpts']).__name__}")
        missing = [n for n in structure.nodes if n not in d["cpts"]]
        if missing:
            raise ValueError(f"no CPT for node(s) {', '.join(map(repr, missing[:5]))}")
        total = 0  # entries of all CPTs: checked against max_model_cells before any is allocated
        for n in d["cpts"]:
            if n in schema and n in structure.parents:
                size = schema[n].cardinality
                for p in structure.parents[n]:
                    size *= schema[p].cardinality if p in schema else 1
                limits.check("max_table_size", size, f"entries of the CPT of {n!r}")
                total += size
                limits.check("max_model_cells", total, f"entries of all CPTs up to that of {n!r} (sum of the "
                             "table sizes)")
        cpts = {n: np.asarray(v, dtype=np.float64) for n, v in d["cpts"].items()}
        return cls(schema, structure, cpts)
