"""The paper's four networks: {labeled, recognized} descriptions x {with, without} affordances.

:func:`run_conditions` is the one fit-and-evaluate loop of the project: ``reproduce``,
the demo, the report and the tests all call it. It returns a frozen
:class:`ConditionsResult`, whose :meth:`~ConditionsResult.frame` is the pandas view
(one row per condition; join a column of published figures on
``("descriptions", "topology")``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

from langboot.bn import Prior, WordAffordanceModel
from langboot.data.conditions import LABELED, RECOGNIZED, Topology
from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.data.io import Corpus
from langboot.evaluation.accuracy import Evaluation, evaluate

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger(__name__)

#: ``progress(done, total)`` after each network.
ConditionsProgress = Callable[[int, int], None]


@dataclass(frozen=True)
class ConditionScore:
    """Soft and hard accuracy of the network learned in one condition (docs/method.md#evaluation)."""

    descriptions: str
    topology: Topology
    soft: float
    hard: float
    n_arcs: int


@dataclass(frozen=True, eq=False)
class ConditionsResult:
    """The scores of every condition, plus the fitted models and per-instruction evaluations.

    Attributes
    ----------
    scores : tuple of ConditionScore
        Descriptions-major, topologies in :class:`Topology` order.
    n_instructions : int
    structure_score, word_prior : str
        The structure score and word CPT prior the networks were learned with.
    models, evaluations : mapping (descriptions, topology) -> WordAffordanceModel / Evaluation
        Not part of the JSON view.
    sources : mapping part -> file
        The files the scores came from (schema, each training set, instructions), so
        that no result is ever separated from its data (:meth:`Corpus.sources`).
    """

    scores: tuple[ConditionScore, ...]
    n_instructions: int
    structure_score: str
    word_prior: str
    models: Mapping[tuple[str, str], WordAffordanceModel] = field(repr=False, metadata={"json": False})
    evaluations: Mapping[tuple[str, str], Evaluation] = field(repr=False, metadata={"json": False})
    sources: Mapping[str, str] = field(default_factory=dict)

    @property
    def descriptions(self) -> tuple[str, ...]:
        """The training sets, in order."""
        return tuple(dict.fromkeys(s.descriptions for s in self.scores))

    @property
    def topologies(self) -> tuple[Topology, ...]:
        """The topologies, in order (with affordances first by default)."""
        return tuple(dict.fromkeys(s.topology for s in self.scores))

    def get(self, descriptions: str, topology: str) -> ConditionScore:
        """The score of one condition."""
        for s in self.scores:
            if s.descriptions == descriptions and s.topology == topology:
                return s
        raise KeyError(f"no condition ({descriptions!r}, {topology!r}); have {self.descriptions}")

    def model(self, descriptions: str, topology: str = Topology.WITH_AFFORDANCES) -> WordAffordanceModel:
        """The network learned on ``descriptions`` with ``topology``."""
        return self.models[(descriptions, str(topology))]

    def frame(self) -> pd.DataFrame:
        """One row per condition: descriptions, topology, soft, hard, n_arcs."""
        import pandas as pd

        return pd.DataFrame(
            [{"descriptions": s.descriptions, "topology": s.topology.value, "soft": s.soft, "hard": s.hard,
              "n_arcs": s.n_arcs} for s in self.scores]
        )

    def table(self) -> pd.DataFrame:
        """The paper's layout (Table VI): rows = topology, columns = (descriptions, soft/hard)."""
        f = self.frame().set_index(["topology", "descriptions"])[["soft", "hard"]]
        wide = f.unstack("descriptions").swaplevel(axis=1)
        wide = wide.reindex(columns=[(d, m) for d in self.descriptions for m in ("soft", "hard")])
        return wide.reindex([t.value for t in self.topologies])


def run_conditions(
    datasets: Mapping[str, Dataset],
    instructions: Instructions,
    *,
    topologies: Iterable[Topology | str] = tuple(Topology),
    structure_score: str = "bic",
    word_prior: str | Prior = "ml",
    progress: ConditionsProgress | None = None,
    sources: Mapping[str, str] | None = None,
) -> ConditionsResult:
    """Learn (K2 + CPTs) and evaluate one network per training set and topology.

    Parameters
    ----------
    datasets : mapping name -> Dataset
        The training sets (e.g. ``{"labeled": ..., "recognized": ...}``), in order.
    instructions : Instructions
        The judged instructions every network is scored on.
    topologies : iterable of Topology
        Default: with, then without affordances.
    structure_score : {"bic", "bdeu", "k2"}
        Structure score of K2.
    word_prior : str or Prior
        Word CPT prior: ``"ml"`` (the paper), ``"dirichlet:A"`` or ``"bdeu:ESS"``.
    progress : callable (done, total), optional
    sources : mapping part -> file, optional
        Where the training sets and instructions came from (kept in the result).
    """
    prior = word_prior if isinstance(word_prior, Prior) else Prior.parse(word_prior)
    tops = tuple(Topology(t) for t in topologies)
    if not datasets:
        raise ValueError("the parameter datasets of run_conditions must name at least one training set")
    total = len(datasets) * len(tops)
    scores, models, evaluations = [], {}, {}
    for name, ds in datasets.items():
        for top in tops:
            model = WordAffordanceModel(with_affordances=top.with_affordances, structure_score=structure_score,
                                        word_prior=prior).fit(ds)
            ev = evaluate(model, instructions)
            models[(name, top.value)] = model
            evaluations[(name, top.value)] = ev
            scores.append(ConditionScore(name, top, ev.soft, ev.hard, len(model.structure_.arcs)))
            log.info("%s descriptions, %s: %d arcs, soft %.4f, hard %.4f", name, top.label,
                     len(model.structure_.arcs), ev.soft, ev.hard)
            if progress is not None:
                progress(len(scores), total)
    prior_text = word_prior if isinstance(word_prior, str) else (
        prior.kind if prior.kind == "ml" else f"{prior.kind}:{prior.strength:g}")
    return ConditionsResult(tuple(scores), len(instructions), structure_score, prior_text, MappingProxyType(models),
                            MappingProxyType(evaluations), MappingProxyType(dict(sources or {})))


def corpus_datasets(corpus: Corpus, extra: Mapping[str, Dataset] | None = None) -> dict[str, Dataset]:
    """The training sets of a data folder: labeled, recognized (when present), then ``extra``."""
    sets: dict[str, Dataset] = {LABELED: corpus.labeled}
    if corpus.recognized_name is not None:
        sets[RECOGNIZED] = corpus.recognized
    for name in extra or {}:
        if name in sets:  # silently replacing the real column would change the table
            raise ValueError(
                f"an extra description set named {name!r} would replace the corpus's own {name} descriptions "
                f"({corpus.file_of(name)}); give it another name"
            )
    sets.update(extra or {})
    return sets


def paper_conditions(
    corpus: Corpus,
    *,
    extra: Mapping[str, Dataset] | None = None,
    structure_score: str = "bic",
    word_prior: str | Prior = "ml",
    progress: ConditionsProgress | None = None,
) -> ConditionsResult:
    """The paper's accuracy table (Table VI) on a data folder in the authors' layout.

    ``extra`` adds more training sets as columns (e.g. the project's own recognized corpus).
    """
    if corpus.instructions is None:
        raise ValueError(f"{corpus.root}: no instructions (data/instructions_judgement.txt)")
    return run_conditions(corpus_datasets(corpus, extra), corpus.instructions, structure_score=structure_score,
                          word_prior=word_prior, progress=progress, sources=corpus.sources())
