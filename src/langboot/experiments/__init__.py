"""The application layer: pipelines that cross the domain packages.

- :mod:`.conditions`: the paper's four networks ({labeled, recognized} x {with, without}
  affordances) as one function, :func:`run_conditions`, returning a frozen result;
- :mod:`.examples`: the paper's example tables (IV, V);
- :mod:`.structure`: word groups and arcs of a learned structure;
- :mod:`.demo`: the whole method on a simulated robot (``langboot demo``);
- :mod:`.speech_evidence`: word confidences as soft evidence (``langboot speech evidence``);
- :mod:`.physics`, :mod:`.physics_demo`, :mod:`.act`: the MuJoCo world's experiments through
  vision and X-means, its demo, and the closed loop (``langboot act``);
- :mod:`.iterate`: the iterative learner (:class:`langboot.tasks.iterative.IterativeLearner`)
  on a spoken corpus, every round measured against the truth (``langboot speech iterate``).

Domain packages (tasks, evaluation, world, language, perception, speech) never import
each other; what needs several of them lives here. Library code here prints nothing.
"""

from langboot.experiments.conditions import (
    ConditionScore,
    ConditionsResult,
    corpus_datasets,
    paper_conditions,
    run_conditions,
)

__all__ = ["ConditionScore", "ConditionsResult", "corpus_datasets", "paper_conditions", "run_conditions"]
