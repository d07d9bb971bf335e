"""Network structures: an immutable mapping from each node to its parents."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass

from langboot.data.schema import Schema


@dataclass(frozen=True)
class Structure:
    """A DAG over named nodes, as a tuple of ``(node, parents)`` pairs.

    Parents are kept in the node order given at construction (the schema order), so two
    structures with the same arcs compare and hash equal. Acyclicity is checked on
    construction.
    """

    families: tuple[tuple[str, tuple[str, ...]], ...]

    def __post_init__(self) -> None:
        fam = tuple((str(n), tuple(p)) for n, p in self.families)
        object.__setattr__(self, "families", fam)
        self._check()

    def _check(self) -> None:
        fam = self.families
        pos = {n: i for i, (n, _) in enumerate(fam)}
        if len(pos) != len(fam):
            raise ValueError("structure lists a node twice")
        later = False  # a parent listed after its child: then cycles are possible
        for i, (n, ps) in enumerate(fam):
            for p in ps:
                j = pos.get(p)
                if j is None:
                    raise ValueError(f"parent {p!r} of {n!r} is not a node of the structure")
                if j >= i:
                    if p == n:
                        raise ValueError(f"node {n!r} cannot be its own parent")
                    later = True
        if later:
            self.topological_order()  # raises on cycles

    @classmethod
    def from_parents(cls, parents: Mapping[str, Iterable[str]], schema: Schema | None = None) -> Structure:
        """Build from ``{node: parents}``; parents are sorted by ``schema`` order when given."""
        if schema is not None:
            rank = {n: i for i, n in enumerate(schema.names)}
            nodes = sorted(parents, key=rank.__getitem__)
            return cls(tuple((n, tuple(sorted(set(parents[n]), key=rank.__getitem__))) for n in nodes))
        return cls(tuple((n, tuple(ps)) for n, ps in parents.items()))

    @classmethod
    def _from_sorted_parents(cls, parents: dict[str, tuple[str, ...]], schema: Schema) -> Structure:
        """:meth:`from_parents` for parents that are tuples of distinct names already in
        ``schema`` order, nodes in schema order (K2's result): checked, not re-sorted."""
        out = object.__new__(cls)
        object.__setattr__(out, "families", tuple(parents.items()))
        out._check()
        return out

    @classmethod
    def empty(cls, names: Iterable[str]) -> Structure:
        """The structure with no arcs over ``names``."""
        return cls(tuple((n, ()) for n in names))

    @property
    def nodes(self) -> tuple[str, ...]:
        """Every node, in the structure's order."""
        return tuple(n for n, _ in self.families)

    @property
    def parents(self) -> dict[str, tuple[str, ...]]:
        """Node -> its parents, as a new dict (changing it does not change the structure)."""
        return dict(self.families)

    def parents_of(self, node: str) -> tuple[str, ...]:
        """The parents of ``node``, in schema order.

        Examples
        --------
        >>> s = Structure.from_dict({"Action": [], "ObjVel": ["Action"], "rolls": ["ObjVel"]})
        >>> s.parents_of("rolls"), s.children_of("Action")
        (('ObjVel',), ('ObjVel',))
        """
        return self.parents[node]

    def children_of(self, node: str) -> tuple[str, ...]:
        """The nodes that have ``node`` among their parents."""
        return tuple(n for n, ps in self.families if node in ps)

    @property
    def arcs(self) -> tuple[tuple[str, str], ...]:
        """All arcs ``(parent, child)``."""
        return tuple((p, n) for n, ps in self.families for p in ps)

    def __iter__(self) -> Iterator[tuple[str, tuple[str, ...]]]:
        return iter(self.families)

    def topological_order(self) -> tuple[str, ...]:
        """Nodes, parents before children (iterative: a long parent chain cannot
        exhaust the call stack); raises ``ValueError`` naming a directed cycle."""
        parents = dict(self.families)
        order: list[str] = []
        state: dict[str, int] = {}  # 1: on the current path, 2: done
        for root in parents:
            if state.get(root):
                continue
            path = [root]
            stack = [iter(parents[root])]
            state[root] = 1
            while stack:
                p = next(stack[-1], None)
                if p is None:
                    stack.pop()
                    n = path.pop()
                    state[n] = 2
                    order.append(n)
                    continue
                s = state.get(p, 0)
                if s == 2:
                    continue
                if s == 1:
                    cycle = " -> ".join(path[path.index(p) :] + [p])
                    raise ValueError(f"structure has a directed cycle: {cycle}")
                state[p] = 1
                path.append(p)
                stack.append(iter(parents[p]))
        return tuple(order)

    def to_dict(self) -> dict[str, list[str]]:
        """Node -> list of parents, as stored in model files."""
        return {n: list(ps) for n, ps in self.families}

    @classmethod
    def from_dict(cls, data: Mapping[str, Iterable[str]]) -> Structure:
        """The structure of :meth:`to_dict`.

        Raises
        ------
        TypeError
            If ``data`` is not a mapping of node names to lists of names.
        """
        if not isinstance(data, Mapping):
            raise TypeError(f"a structure must map each node to its list of parents; got a {type(data).__name__}")
        for n, ps in data.items():
            if not isinstance(ps, (list, tuple)) or not all(isinstance(p, str) for p in ps):
                raise TypeError(f"the parents of {n!r} must be a list of node names; got {str(ps)[:60]}")
        return cls(tuple((n, tuple(ps)) for n, ps in data.items()))
