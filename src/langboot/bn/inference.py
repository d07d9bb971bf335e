"""Exact inference by tensor contraction (variable elimination) of the CPTs.

The engine never prunes unobserved leaves: with maximum-likelihood word CPTs a parent
configuration never seen in training has an all-zero row, and summing such a leaf out
gives a factor that is 0 there, not 1 (docs/method.md#zero-rows). Pruning barren nodes, as
pgmpy and pyAgrum do by default, would silently change the answers.

Leaves that are not queried are summed out first (each against its evidence, all batch
queries at once); leaves with the same parent set are multiplied into one factor; the
rest is one ``opt_einsum`` contraction with an optimised, cached path. The result is
exact for any network; its cost grows with the treewidth, not with the number of joint
configurations.

With ``core_joint=True`` (the web service turns it on for the models it serves), a few
queries with hard evidence on leaves only (the typical instruction: the words said,
nothing else) are answered from the joint table of the non-leaf nodes instead, when
that table is small (at most ``_MAX_CORE_JOINT`` entries, e.g. the 2592 of the
paper's eight affordance nodes): it is built once per engine with every leaf summed
out (its row sums, zero rows included), and an observed leaf ``w = v`` multiplies it by
``p(w = v | parents) / rowsum(parents)`` (0 where the row sum is 0). Same answers as
the contraction up to rounding in the last bits (the sums run in another order), at a
few multiplications of that table per query instead of a dozen ``einsum`` calls. It is
off by default, so the library's published numbers stay the same to the bit.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import opt_einsum as oe

from langboot.bn.network import BayesNet
from langboot.errors import UnknownValueError

#: Compiled contraction expressions kept (one per network structure, evidence pattern and
#: batch shape), shared by every engine: retraining on the same kind of data gives the
#: same structure, hence the same contraction, whose path need not be searched again.
_MAX_CACHED_CONTRACTIONS = 512
_EXPRS: OrderedDict[tuple, tuple[Any, int, list[tuple] | None]] = OrderedDict()
_EXPRS_LOCK = threading.Lock()
#: Largest joint table of the non-leaf nodes answered directly (see the module docstring).
_MAX_CORE_JOINT = 1 << 16
#: Largest batch answered from that table one query at a time (larger ones: one contraction).
_MAX_CORE_BATCH = 16


@dataclass(frozen=True, eq=False)
class Posterior:
    """Posterior over ``targets`` for a batch of queries, labelled with their states.

    The arrays are read-only copies: changing what a posterior holds (or the arrays it
    was built from) cannot change any later answer.

    Attributes
    ----------
    targets : tuple of str
    probabilities : ndarray of shape (n_queries, card(target_1), ..., card(target_k))
        Normalised posterior; all zeros where the evidence is impossible. Read-only.
    evidence_probability : ndarray of shape (n_queries,)
        Probability of each query's evidence under the model (0 = impossible). Read-only.
    labels : tuple of tuple of str
        The state names of each target, in the order of its axis of ``probabilities``
        (``labels[k][j]`` is state ``j`` of ``targets[k]``).

    Examples
    --------
    >>> p = Posterior(("Size",), [[0.25, 0.75]], [0.5], (("small", "big"),))
    >>> p.as_dict()
    {'small': 0.25, 'big': 0.75}
    >>> p.probabilities.flags.writeable
    False
    """

    targets: tuple[str, ...]
    probabilities: np.ndarray
    evidence_probability: np.ndarray
    labels: tuple[tuple[str, ...], ...] = ()

    def __post_init__(self) -> None:
        targets = tuple(str(t) for t in self.targets)
        probs = _frozen_copy(self.probabilities)
        z = _frozen_copy(self.evidence_probability)
        labels = tuple(tuple(str(v) for v in lab) for lab in self.labels)
        if z.ndim != 1 or probs.shape[:1] != z.shape or probs.ndim != 1 + len(targets):
            raise ValueError(
                f"a Posterior over {len(targets)} target(s) needs probabilities of shape (n_queries, ...) with "
                f"{1 + len(targets)} axes and evidence_probability of shape (n_queries,); "
                f"got {probs.shape} and {z.shape}"
            )
        if labels and tuple(len(lab) for lab in labels) != probs.shape[1:]:
            raise ValueError(f"labels of a Posterior must match its axes {probs.shape[1:]}; got {labels}")
        object.__setattr__(self, "targets", targets)
        object.__setattr__(self, "probabilities", probs)
        object.__setattr__(self, "evidence_probability", z)
        object.__setattr__(self, "labels", labels)

    @classmethod
    def _owned(cls, targets: tuple[str, ...], probabilities: np.ndarray, evidence_probability: np.ndarray,
               labels: tuple[tuple[str, ...], ...]) -> Posterior:
        """A Posterior of float arrays that nobody else holds, made read-only rather than
        copied (the engine's own results: their shapes and labels are right by construction)."""
        out = object.__new__(cls)
        probabilities.flags.writeable = False
        evidence_probability.flags.writeable = False
        object.__setattr__(out, "targets", targets)
        object.__setattr__(out, "probabilities", probabilities)
        object.__setattr__(out, "evidence_probability", evidence_probability)
        object.__setattr__(out, "labels", labels)
        return out

    def __reduce__(self):  # noqa: ANN204 - unpickled arrays come back writable: re-freeze them
        return (type(self), (self.targets, self.probabilities, self.evidence_probability, self.labels))

    @property
    def impossible(self) -> np.ndarray:
        """Boolean per query: the evidence has probability zero (posterior undefined)."""
        out = self.evidence_probability == 0
        out.flags.writeable = False
        return out

    def as_dict(self, query: int = 0) -> dict:
        """One query's posterior by state name: ``{state: p}`` for one target, ``{(s1, s2, ...): p}`` for several."""
        if len(self.labels) != len(self.targets):
            raise ValueError("this Posterior has no state labels")
        probs = self.probabilities[query]
        if len(self.targets) == 1:
            return {v: float(p) for v, p in zip(self.labels[0], probs, strict=True)}
        return {
            tuple(lab[i] for lab, i in zip(self.labels, idx, strict=True)): float(probs[idx])
            for idx in np.ndindex(*probs.shape)
        }

    def __len__(self) -> int:
        return self.probabilities.shape[0]


def _frozen_copy(a) -> np.ndarray:
    """A read-only float array that nobody else holds."""
    out = np.array(a, dtype=np.float64, copy=True)
    out.flags.writeable = False
    return out


class InferenceEngine:
    """Exact posterior queries on a :class:`BayesNet`, batched.

    Examples
    --------
    >>> from langboot.bn import WordAffordanceModel
    >>> from langboot.data import Dataset, Schema, Variable
    >>> schema = Schema((Variable("Action", "affordance", ("grasp", "tap")),
    ...                  Variable("ObjVel", "affordance", ("slow", "fast")), Variable.word("rolls")))
    >>> rows = [[0, 0, 0]] * 40 + [[1, 1, 1]] * 40 + [[1, 0, 0]] * 20
    >>> engine = InferenceEngine(WordAffordanceModel().fit(Dataset(schema, rows)).network_)
    >>> engine.query(["Action"], {"rolls": "rolls"}).probabilities.round(3)
    array([[0.006, 0.994]])
    >>> engine.query(["ObjVel"], {"Action": "grasp", "rolls": "rolls"}).evidence_probability.round(4)
    array([0.0025])
    """

    def __init__(self, net: BayesNet, *, core_joint: bool = False) -> None:
        #: Answer small batches of hard evidence on leaves from the joint of the non-leaf
        #: nodes (see the module docstring); may be switched on after construction.
        self.core_joint = core_joint
        self.net = net
        self.schema = net.schema
        self._parents = net.structure.parents
        children: dict[str, list[str]] = {n: [] for n in net.structure.nodes}
        for n, ps in net.structure:
            for p in ps:
                children[p].append(n)
        self._leaves = frozenset(n for n, c in children.items() if not c)
        self._ids = {n: i for i, n in enumerate(self.schema.names)}
        self._batch_id = len(self._ids)
        # Leaves with one parent set and cardinality are summed out together: their CPTs
        # stacked as (g, q, r), and the product of their row sums (the factor they leave
        # when none of them is observed) cached.
        groups: dict[tuple, list[str]] = {}
        for n in self.schema.names:
            if n in self._leaves:
                groups.setdefault((self._parents[n], self.schema[n].cardinality), []).append(n)
        self._leaf_groups = []
        for (ps, _r), names in groups.items():
            shape = tuple(self.schema[p].cardinality for p in ps)
            stacked = np.stack([net.cpts[n].reshape(-1, net.cpts[n].shape[-1]) for n in names])
            rowsum = stacked.sum(axis=-1).prod(axis=0).reshape(shape)
            self._leaf_groups.append((ps, shape, tuple(names), stacked, rowsum))
        # What every query of the general way starts from: each leaf group with its parents'
        # axes and whether its row sums are exactly 1 (then it leaves nothing when no member
        # is observed); each non-leaf node, in schema order, with its factor's axes.
        self._leaf_plan = [
            (ps, shape, names, stacked, rowsum, tuple(self._ids[p] for p in ps),
             bool(rowsum.size and (rowsum == 1.0).all()))
            for ps, shape, names, stacked, rowsum in self._leaf_groups
        ]
        self._inner_plan = [
            (n, tuple(self._ids[p] for p in self._parents[n]) + (self._ids[n],), self._ids[n])
            for n in self.schema.names if n not in self._leaves
        ]
        # The joint table of the non-leaf nodes, leaves summed out: built on first use.
        self._core: tuple | None = None
        self._core_factors: dict[tuple[str, int], np.ndarray] = {}
        # Per targets of a core query: the axes summed out, the order of the kept ones, shape, labels.
        self._core_plans: dict[tuple[str, ...], tuple] = {}

    # -- evidence ---------------------------------------------------------------------
    def _likelihoods(
        self,
        evidence: Mapping[str, Sequence[int] | np.ndarray] | None,
        soft_evidence: Mapping[str, np.ndarray] | None,
        n_queries: int | None,
    ) -> tuple[dict[str, np.ndarray], int]:
        evidence = dict(evidence or {})
        soft_evidence = dict(soft_evidence or {})
        sizes = {len(np.atleast_1d(v)) for v in evidence.values()}
        sizes |= {np.atleast_2d(v).shape[0] for v in soft_evidence.values()}
        if n_queries is None:
            if len(sizes) > 1:
                raise ValueError(f"evidence arrays disagree on the number of queries: {sorted(sizes)}")
            n_queries = sizes.pop() if sizes else 1
        lik: dict[str, np.ndarray] = {}
        by_card: dict[int, tuple[list[str], list[np.ndarray]]] = {}
        for name, values in evidence.items():
            var = self.schema[name]
            if type(values) is np.ndarray and values.dtype == np.int64 and values.shape == (n_queries,):
                idx = values  # already value indices, one per query (e.g. word_evidence)
            else:
                idx = np.asarray(values)
                if idx.dtype.kind in "US" or idx.dtype == object:
                    idx = np.array([-1 if v is None else var.encode(str(v)) for v in np.atleast_1d(idx)])
                elif idx.dtype.kind not in "iub":
                    flat = np.atleast_1d(idx)
                    ok = np.zeros(flat.shape, bool)
                    if flat.dtype.kind == "f":
                        ok = np.isfinite(flat) & (flat == np.round(flat))
                    if not ok.all():
                        raise ValueError(
                            f"hard evidence on {name!r} must be value indices (int, -1 = none) or value names; "
                            f"got {flat[~ok][0].item()!r}"
                        )
                idx = np.broadcast_to(np.atleast_1d(idx).astype(np.int64), (n_queries,))
            names, rows = by_card.setdefault(var.cardinality, ([], []))
            names.append(name)
            rows.append(idx)
        # One likelihood block per cardinality: 1 at the observed value, all ones for none.
        for card, (names, rows) in by_card.items():
            idx = np.stack(rows)  # (k, n_queries)
            bad = (idx < -1) | (idx >= card)
            if bad.any():
                k = int(np.flatnonzero(bad.any(axis=1))[0])
                value = int(idx[k][bad[k]][0])
                raise UnknownValueError(
                    "value index", str(value), map(str, range(card)), context=f"of node {names[k]!r}"
                )
            L = (idx[:, :, None] == np.arange(card)).astype(np.float64)
            L[idx < 0] = 1.0
            for name, block in zip(names, L, strict=True):
                lik[name] = block
        for name, vec in soft_evidence.items():
            var = self.schema[name]
            L = np.broadcast_to(np.atleast_2d(np.asarray(vec, dtype=np.float64)), (n_queries, var.cardinality))
            if (L < 0).any() or not np.isfinite(L).all():
                raise ValueError(f"soft evidence on {name!r} must be finite and non-negative")
            lik[name] = lik[name] * L if name in lik else np.array(L)
        return lik, n_queries

    # -- queries ----------------------------------------------------------------------
    def query_batch(
        self,
        targets: Sequence[str],
        evidence: Mapping[str, Sequence[int] | np.ndarray] | None = None,
        soft_evidence: Mapping[str, np.ndarray] | None = None,
        *,
        n_queries: int | None = None,
    ) -> Posterior:
        """Posterior over ``targets`` for a batch of queries.

        Parameters
        ----------
        targets : sequence of str
            Query nodes; may be empty (then only the evidence probability is computed).
        evidence : mapping node -> int array of shape (n_queries,)
            Hard evidence as value indices (or value names); ``-1`` = no evidence on
            that node in that query.
        soft_evidence : mapping node -> array of shape (n_queries, card) or (card,)
            Likelihood vectors (virtual evidence), multiplied into the node's factor.
        """
        targets = tuple(targets)
        for t in targets:
            self.schema.index(t)
        if len(set(targets)) != len(targets):
            raise ValueError(f"targets repeat a node: {targets}")
        if self.core_joint and not soft_evidence:
            direct = self._query_core(targets, evidence, n_queries)
            if direct is not None:
                return direct
        lik, B = self._likelihoods(evidence, soft_evidence, n_queries)
        b = self._batch_id
        operands: list[np.ndarray] = []
        subscripts: list[tuple[int, ...]] = []
        grouped: dict[tuple[int, ...], np.ndarray] = {}
        cpts = self.net.cpts
        tset = set(targets)
        for _ps, shape, names, stacked, rowsum, pids, identity in self._leaf_plan:
            if tset.intersection(names):
                # A queried leaf keeps its own axis: treat the group's members one by one.
                for k, node in enumerate(names):
                    if node in tset:
                        operands.append(cpts[node])
                        subscripts.append(pids + (self._ids[node],))
                        if node in lik:
                            operands.append(lik[node])
                            subscripts.append((b, self._ids[node]))
                    else:
                        self._add_leaf(grouped, pids, shape, stacked[k : k + 1], [lik.get(node)], B)
                continue
            if not any(n in lik for n in names):
                if identity:
                    continue  # exactly the identity
                grouped[pids] = grouped[pids] * rowsum if pids in grouped else rowsum
                continue
            self._add_leaf(grouped, pids, shape, stacked, [lik.get(n) for n in names], B)
        for node, sub, nid in self._inner_plan:
            operands.append(cpts[node])
            subscripts.append(sub)
            if node in lik:
                operands.append(lik[node])
                subscripts.append((b, nid))
        for key, f in grouped.items():
            operands.append(f)
            subscripts.append(key)
        if not any(b in s for s in subscripts):
            operands.append(np.ones(B))
            subscripts.append((b,))
        out = (b,) + tuple(self._ids[t] for t in targets)
        unnorm = self._contract(operands, subscripts, out)
        z = unnorm.reshape(B, -1).sum(axis=1)
        shape = (B,) + tuple(1 for _ in targets)
        with np.errstate(invalid="ignore", divide="ignore"):
            probs = np.where(z.reshape(shape) > 0, unnorm / np.where(z > 0, z, 1.0).reshape(shape), 0.0)
        # probs and z are new arrays (np.where, a sum): no copy needed to own them.
        return Posterior._owned(tuple(str(t) for t in targets), np.asarray(probs, dtype=np.float64),
                                np.asarray(z, dtype=np.float64), tuple(self.schema[t].values for t in targets))

    # -- small batches of hard evidence on leaves: from the joint of the non-leaf nodes --
    def _core_joint(self) -> tuple | None:
        """(core nodes, their axes, the joint with every leaf summed out), or None if too large."""
        if self._core is None:
            core = tuple(n for n in self.schema.names if n not in self._leaves)
            cards = tuple(self.schema[n].cardinality for n in core)
            if int(np.prod(cards)) > _MAX_CORE_JOINT:
                self._core = ()
            else:
                axis = {n: i for i, n in enumerate(core)}
                joint = np.ones(cards)
                for n in core:
                    joint = joint * self._on_core(self.net.cpts[n], (*self._parents[n], n), axis)
                for ps, _shape, _names, _stacked, rowsum in self._leaf_groups:
                    joint = joint * self._on_core(rowsum, ps, axis)
                joint = np.array(joint, dtype=np.float64)  # a 0-d product is a scalar
                joint.flags.writeable = False
                self._core = (core, axis, joint)
        return self._core or None

    @staticmethod
    def _on_core(table: np.ndarray, nodes: Sequence[str], axis: Mapping[str, int]) -> np.ndarray:
        """``table`` (one axis per node of ``nodes``) as a view broadcasting over the core's axes."""
        order = sorted(range(len(nodes)), key=lambda k: axis[nodes[k]])
        shape = [1] * len(axis)
        for n in nodes:
            shape[axis[n]] = table.shape[list(nodes).index(n)]
        return np.asarray(table).transpose(order).reshape(shape)

    def _leaf_factor(self, node: str, value: int, axis: Mapping[str, int]) -> np.ndarray:
        """What observing leaf ``node = value`` multiplies the core joint by (cached)."""
        key = (node, value)
        f = self._core_factors.get(key)
        if f is None:
            cpt = self.net.cpts[node]
            rowsum = cpt.sum(axis=-1)
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = np.where(rowsum > 0, cpt[..., value] / np.where(rowsum > 0, rowsum, 1.0), 0.0)
            f = self._on_core(ratio, self._parents[node], axis)
            f.flags.writeable = False
            self._core_factors[key] = f
        return f

    def _query_core(self, targets: tuple[str, ...], evidence: Mapping | None, n_queries: int | None
                    ) -> Posterior | None:
        """The posterior from the core joint, or None when that does not apply.

        It applies to at most ``_MAX_CORE_BATCH`` queries whose targets are non-leaf nodes
        and whose evidence is integer value indices on leaves only (anything else, e.g.
        value names or an unknown node, goes the general way, which also checks it).
        """
        leaves = self._leaves
        values: dict[str, list[int]] = {}
        for name, v in (evidence or {}).items():
            if name not in leaves:
                return None
            idx = v if type(v) is np.ndarray else np.asarray(v)
            if idx.ndim > 1 or idx.dtype.kind not in "iu":
                return None
            values[name] = idx.reshape(-1).tolist()
        sizes = {len(a) for a in values.values()}
        if len(sizes) > 1:
            return None
        B = n_queries if n_queries is not None else (sizes.pop() if sizes else 1)
        if B > _MAX_CORE_BATCH or any(len(a) not in (1, B) for a in values.values()):
            return None
        if any(t in leaves for t in targets):
            return None
        for name, vals in values.items():
            if vals and (min(vals) < -1 or max(vals) >= self.schema[name].cardinality):
                return None
        core = self._core_joint()
        if core is None:
            return None
        nodes, axis, joint = core
        from langboot import limits

        limits.check("max_table_size", joint.size,
                     "entries of the joint of the non-leaf nodes (exact inference from that table)")
        plan = self._core_plans.get(targets)
        if plan is None:
            keep = [axis[t] for t in targets]
            other = tuple(i for i in range(len(nodes)) if i not in keep)
            order = [sorted(keep).index(k) for k in keep]
            plan = (other, order, tuple(self.schema[t].cardinality for t in targets),
                    tuple(self.schema[t].values for t in targets))
            self._core_plans[targets] = plan
        other, order, shape, labels = plan
        factors = self._core_factors
        probs = np.zeros((B,) + shape)
        z = np.zeros(B)
        for q in range(B):
            f = joint
            for name, vals in values.items():
                v = vals[q] if len(vals) == B else vals[0]
                if v >= 0:
                    factor = factors.get((name, v))
                    f = f * (self._leaf_factor(name, v, axis) if factor is None else factor)
            if not targets:  # only the evidence probability (the "posterior" is 1 where it is > 0)
                z[q] = f.sum()
                probs[q] = 1.0 if z[q] > 0 else 0.0
                continue
            marg = f.sum(axis=other).transpose(order)
            z[q] = marg.sum()
            if z[q] > 0:
                probs[q] = marg / z[q]
        return Posterior._owned(targets, probs, z, labels)

    def _add_leaf(self, grouped, pids, shape, stacked, liks, B) -> None:
        """Sum leaves (CPTs stacked as (g, q, r)) out against their evidence, into ``grouped``."""
        from langboot import limits

        r = stacked.shape[-1]
        limits.check("max_table_size", stacked.shape[0] * stacked.shape[1] * max(B, r),
                     "entries of a leaf factor of exact inference (leaves x parent configurations x batch)")
        L = np.ones((len(liks), B, r))  # (g, B, r): all ones for a leaf without evidence
        for k, x in enumerate(liks):
            if x is not None:
                L[k] = x
        f = np.matmul(stacked, L.transpose(0, 2, 1)).prod(axis=0).reshape(shape + (B,))
        key = pids + (self._batch_id,)
        grouped[key] = grouped[key] * f if key in grouped else f

    def query(
        self,
        targets: Sequence[str],
        evidence: Mapping[str, int | str] | None = None,
        soft_evidence: Mapping[str, Sequence[float] | np.ndarray] | None = None,
    ) -> Posterior:
        """One query; ``evidence`` maps node -> value name or index."""
        ev = {k: np.array([v]) for k, v in (evidence or {}).items()}
        soft = {k: np.asarray(v, dtype=np.float64)[None, :] for k, v in (soft_evidence or {}).items()}
        return self.query_batch(targets, ev, soft, n_queries=1)

    def _contract(self, operands, subscripts, out) -> np.ndarray:
        shapes = tuple(np.shape(o) for o in operands)
        key = (tuple(subscripts), out, shapes)
        with _EXPRS_LOCK:
            hit = _EXPRS.get(key)
            if hit is not None:
                _EXPRS.move_to_end(key)
        if hit is None:
            ids = {i: oe.get_symbol(k) for k, i in enumerate(sorted({i for s in subscripts for i in s} | set(out)))}
            eq = ",".join("".join(ids[i] for i in s) for s in subscripts) + "->" + "".join(ids[i] for i in out)
            path, info = oe.contract_path(eq, *shapes, shapes=True, optimize="auto")
            expr = oe.contract_expression(eq, *shapes, optimize=path)
            hit = (expr, int(info.largest_intermediate), compile_contraction(expr))
            with _EXPRS_LOCK:
                _EXPRS[key] = hit
                while len(_EXPRS) > _MAX_CACHED_CONTRACTIONS:
                    _EXPRS.popitem(last=False)
        expr, largest, steps = hit
        from langboot import limits

        # The cost of exact inference is the largest intermediate factor: refuse a
        # network (or batch) that would need more than the limit before allocating.
        limits.check(
            "max_table_size", largest,
            "entries of the largest factor of exact inference (batch x joint configurations)",
        )
        if steps is None or not all(type(o) is np.ndarray for o in operands):
            return np.asarray(expr(*operands))  # type: ignore[operator]
        return np.asarray(run_contraction(steps, operands))


def compile_contraction(expr) -> list[tuple] | None:
    """The steps of an ``opt_einsum`` contraction expression, as the numpy calls it makes.

    ``opt_einsum`` evaluates an expression (numpy arrays, no constants, no keyword
    arguments) as a list of pairwise steps: ``numpy.tensordot`` (then a transpose where
    the result's axes are in another order) for the steps it marks for BLAS, else
    ``numpy.einsum``, each on operands popped from a list in the path's order. The steps
    here are those calls with their arguments worked out once (the axes, the transpose,
    the einsum equation in valid letters), so :func:`run_contraction` gives its result to
    the bit without the per-call parsing. None for an expression of another kind (it is
    then called as it is).
    """
    from opt_einsum import parser

    if getattr(expr, "kwargs", None) or getattr(expr, "_constants_dict", None):
        return None
    steps: list[tuple] = []
    for inds, idx_rm, einsum_str, _, blas_flag in expr.contraction_list:
        if blas_flag and "EINSUM" not in blas_flag:
            input_str, results_index = einsum_str.split("->")
            left, right = input_str.split(",")
            tensor_result = "".join(c for c in left + right if c not in idx_rm)
            if idx_rm:
                pos = sorted((left.find(c), right.find(c)) for c in idx_rm)
                axes = (tuple(p for p, _ in pos), tuple(q for _, q in pos))
            else:
                axes = ((), ())
            transpose = tuple(map(tensor_result.index, results_index)) if tensor_result != results_index else None
            steps.append((tuple(inds), None, axes, transpose))
        else:
            eq = einsum_str
            if not parser.has_valid_einsum_chars_only(eq):
                if "->" not in eq:
                    eq += "->" + parser.find_output_str(eq)
                eq = parser.convert_to_valid_einsum_chars(eq)
            steps.append((tuple(inds), eq, None, None))
    return steps


def run_contraction(steps: list[tuple], operands) -> np.ndarray:
    """Evaluate the steps of :func:`compile_contraction` on ``operands``."""
    ops = list(operands)
    for inds, eq, axes, transpose in steps:
        tmp = [ops.pop(x) for x in inds]
        if eq is None:
            view = np.tensordot(tmp[0], tmp[1], axes=axes)
            if transpose is not None:
                view = view.transpose(transpose)
        else:
            view = np.einsum(eq, *tmp)
        ops.append(view)
    return ops[0]
