"""What a learned structure says: words grouped by their parent set, affordance arcs."""

from __future__ import annotations

from dataclasses import dataclass

from langboot.bn.model import WordAffordanceModel


def word_groups(model: WordAffordanceModel) -> dict[tuple[str, ...], list[str]]:
    """Words grouped by their parent set, groups sorted by size of the parent set.

    Every word of the vocabulary appears in exactly one group; within a group the words
    keep schema order, and groups of parent sets of one size follow schema order.
    """
    groups: dict[tuple[str, ...], list[str]] = {}
    for w in model.schema_.word_names:
        groups.setdefault(model.structure_.parents_of(w), []).append(w)
    rank = {n: i for i, n in enumerate(model.schema_.names)}
    return dict(sorted(groups.items(), key=lambda kv: (len(kv[0]), [rank[p] for p in kv[0]])))


@dataclass(frozen=True)
class WordGroup:
    """Words that share one parent set."""

    parents: tuple[str, ...]
    words: tuple[str, ...]


@dataclass(frozen=True)
class StructureSummary:
    """Each word's parents, the groups of words by parent set and the arcs among affordances."""

    words: dict[str, tuple[str, ...]]
    groups: tuple[WordGroup, ...]
    affordance_arcs: tuple[tuple[str, str], ...]


def summarize_structure(model: WordAffordanceModel) -> StructureSummary:
    """The structure of a fitted model, for ``langboot structure`` and the report."""
    schema, st = model.schema_, model.structure_
    return StructureSummary(
        words={w: tuple(st.parents_of(w)) for w in schema.word_names},
        groups=tuple(WordGroup(ps, tuple(ws)) for ps, ws in word_groups(model).items()),
        affordance_arcs=tuple((p, c) for p, c in st.arcs if schema[c].kind == "affordance"),
    )
