"""The models a service serves: named, loaded once at start-up, read-only.

A request names a model by its registry name only; file paths are read here, at
start-up, from the command line, and never from a request.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from langboot.bn.model import WordAffordanceModel
from langboot.data.conditions import LABELED, Topology
from langboot.data.schema import OBJECT_FEATURES
from langboot.errors import UnknownValueError

#: What a model name may look like (it appears in URLs); ``teach:NAME`` names a learner's
#: model (teach mode, :mod:`langboot.service.teach`).
NAME_PATTERN = re.compile(r"^(?:[A-Za-z0-9][A-Za-z0-9_.-]{0,39}|teach:[A-Za-z0-9_.-]{1,64})$")
#: The prefix of the names of learners' models.
TEACH_PREFIX = "teach:"


class UnknownModelError(UnknownValueError):
    """A request named a model the service does not serve."""


@dataclass(frozen=True, eq=False)
class ServedModel:
    """One fitted model under its name, with a one-line description of where it came from."""

    name: str
    model: WordAffordanceModel
    description: str
    _cache: dict = field(default_factory=dict, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def __post_init__(self) -> None:
        if not NAME_PATTERN.match(self.name):
            raise ValueError(
                f"model name {self.name!r} must be 1-40 letters, digits, '.', '_' or '-' (it is part of URLs), or "
                f"{TEACH_PREFIX}LEARNER"
            )
        missing = [n for n in ("Action", *OBJECT_FEATURES) if n not in self.model.schema_]
        if missing:
            raise ValueError(f"model {self.name!r} has no {', '.join(missing)} node: it cannot follow instructions")
        # A typed instruction is one query with words as evidence: answer it from the
        # joint of the affordance nodes (about 50 µs instead of 400; same answers up to
        # the last bits, see langboot.bn.inference).
        self.model.engine.core_joint = True

    def cached(self, key: str, compute: Callable[[], object]) -> object:
        """``compute()`` once per key (e.g. the network drawing); thread-safe."""
        with self._lock:
            if key not in self._cache:
                self._cache[key] = compute()
            return self._cache[key]

    @property
    def feature_values(self) -> dict[str, tuple[str, ...]]:
        """Values of each object feature (Color, Shape, Size) of the model."""
        return {n: self.model.schema_[n].values for n in OBJECT_FEATURES}

    @property
    def actions(self) -> tuple[str, ...]:
        """The model's actions."""
        return self.model.schema_["Action"].values


class ModelRegistry(Mapping[str, ServedModel]):
    """An ordered collection of :class:`ServedModel` by name (the first is the default).

    The models given at start-up are read-only; teach mode adds, replaces and removes
    its learners' models (names ``teach:LEARNER``) with :meth:`put` and :meth:`remove`,
    thread-safely. A served model is immutable: a request that got one keeps using it.
    """

    def __init__(self, models: Sequence[ServedModel]) -> None:
        if not models:
            raise ValueError("a service needs at least one model")
        self._models: dict[str, ServedModel] = {}
        for m in models:
            if m.name in self._models:
                raise ValueError(f"two models are named {m.name!r}; give each --model its own NAME=")
            self._models[m.name] = m
        self._fixed = frozenset(self._models)
        self._write = threading.Lock()

    def put(self, model: ServedModel) -> None:
        """Add or replace a learner's model (its name must start with :data:`TEACH_PREFIX`)."""
        if not model.name.startswith(TEACH_PREFIX):
            raise ValueError(f"only learners' models ({TEACH_PREFIX}NAME) can be added; got {model.name!r}")
        with self._write:
            models = dict(self._models)
            models[model.name] = model
            self._models = models  # a new dict: readers iterating the old one are not disturbed

    def remove(self, name: str) -> None:
        """Drop a learner's model (nothing when it is not served)."""
        if name in self._fixed:
            raise ValueError(f"model {name!r} was given at start-up and cannot be removed")
        with self._write:
            models = dict(self._models)
            models.pop(name, None)
            self._models = models

    def __getitem__(self, name: str) -> ServedModel:
        try:
            return self._models[name]
        except KeyError:
            raise UnknownModelError("model", name, list(self._models)) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._models)

    def __len__(self) -> int:
        return len(self._models)

    @property
    def default(self) -> ServedModel:
        """The first model registered."""
        return next(iter(self._models.values()))


def parse_model_spec(spec: str) -> tuple[str, Path]:
    """``"NAME=PATH"`` (or just ``PATH``: the file's stem is the name)."""
    name, sep, path = spec.partition("=")
    if not sep:
        return Path(spec).stem, Path(spec)
    if not name or not path:
        raise ValueError(f"--model must be NAME=PATH or PATH; got {spec!r}")
    return name, Path(path)


def models_from_files(specs: Sequence[str]) -> list[ServedModel]:
    """Load ``NAME=PATH`` model files (JSON written by ``langboot learn``)."""
    out = []
    for spec in specs:
        name, path = parse_model_spec(spec)
        model = WordAffordanceModel.load(path)
        kind = "with" if model.with_affordances else "without"
        out.append(ServedModel(name, model, f"{path.name}: {model.n_examples_} examples, {kind} affordances"))
    return out


def _name(descriptions: str, topology: Topology) -> str:
    return descriptions if topology.with_affordances else f"{descriptions}-no-affordances"


def models_from_data(root: str | Path) -> list[ServedModel]:
    """Learn, at start-up, every condition a corpus folder allows.

    ``labeled`` and (when the folder has recognized descriptions) ``recognized``,
    each with and without affordances (the paper's four models).
    """
    from langboot.data import read_corpus
    from langboot.experiments.conditions import corpus_datasets

    corpus = read_corpus(root)
    out = []
    for descriptions, dataset in corpus_datasets(corpus).items():
        for topology in Topology:
            model = WordAffordanceModel(with_affordances=topology.with_affordances).fit(dataset)
            out.append(ServedModel(_name(descriptions, topology), model,
                                   f"{descriptions} descriptions of {Path(corpus.root).name}/: {len(dataset)} "
                                   f"examples, {topology.label}"))
    return out


def demo_models(*, seed: int = 0, n_experiments: int = 254, n_descriptions: int = 5) -> list[ServedModel]:
    """The embedded demo world: simulate, describe, learn with and without affordances."""
    from langboot.experiments.demo import run_demo

    result = run_demo(seed=seed, n_experiments=n_experiments, n_descriptions=n_descriptions)
    out = []
    for (descriptions, topology), model in result.models.items():
        t = Topology(topology)
        name = _name("demo", t) if descriptions == LABELED else _name(f"demo-{descriptions}", t)
        out.append(ServedModel(name, model, f"demo world (seed {seed}): {n_experiments} simulated experiments x "
                                            f"{n_descriptions} descriptions, {t.label}"))
    return out
