"""Iterative learning on a spoken corpus: the learner, instrumented with the truth.

The method is :class:`langboot.tasks.iterative.IterativeLearner` (N-best lists, the
robot's affordances and its experiments; no transcripts). This package runs it on a
spoken corpus of our own (``langboot speech build --lattice``), where the true
descriptions are known, and measures what it does:

- :mod:`.study`: :func:`iterate` (one run, every round measured through the learner's
  callback: transcripts, lock-in, learning, refusals, the N-best oracle) and
  :func:`iterate_study` (hard and soft runs, their controls, an in-sample run, an ASR
  floor, the context-free runs, seeds);
- :mod:`.results`: the frozen results, their tables and the goals;
- :mod:`.io`: the file format (the spoken corpus read from a build, the iterated corpus
  written in the authors' layout, the study read back for the report) and the JSON.

``langboot speech iterate`` is its command.
"""

from langboot.experiments.iterate.io import (
    ITERATED_NAME,
    ONE_BEST_FILE,
    load_spoken_corpus,
    read_iterate_report,
    reproduce_extras,
    spoken_corpus,
    write_iterated,
    write_study,
)
from langboot.experiments.iterate.results import (
    LOCK_IN_WEIGHT,
    IterateReport,
    IterateResult,
    IterateStudy,
    Learning,
    LockIn,
    Oracle,
    Reference,
    RefusalGap,
    Refusals,
    RoundRecord,
    SeedSummary,
    TranscriptQuality,
)
from langboot.experiments.iterate.study import (
    IterateSettings,
    Progress,
    SpokenCorpus,
    derangement,
    experiment_ids,
    impossible_instructions,
    iterate,
    iterate_study,
    nbest_oracle,
    refusal_gaps,
    refusals,
    select_lambda,
    transcript_quality,
)
from langboot.tasks.iterative import DEFAULT_LAMBDAS

__all__ = [
    "DEFAULT_LAMBDAS",
    "ITERATED_NAME",
    "LOCK_IN_WEIGHT",
    "ONE_BEST_FILE",
    "IterateReport",
    "IterateResult",
    "IterateSettings",
    "IterateStudy",
    "Learning",
    "LockIn",
    "Oracle",
    "Progress",
    "Reference",
    "RefusalGap",
    "Refusals",
    "RoundRecord",
    "SeedSummary",
    "SpokenCorpus",
    "TranscriptQuality",
    "derangement",
    "experiment_ids",
    "impossible_instructions",
    "iterate",
    "iterate_study",
    "load_spoken_corpus",
    "nbest_oracle",
    "read_iterate_report",
    "refusal_gaps",
    "refusals",
    "reproduce_extras",
    "select_lambda",
    "spoken_corpus",
    "transcript_quality",
    "write_iterated",
    "write_study",
]
