"""How the robot's word classifiers are set: leave-one-out on its own described experiences.

    python benchmarks/grounding_cv.py [--jobs 1] [--json]

The robot is the one ``langboot demo --world physics`` trains (seed 0, 254 experiments,
five descriptions each; read from the physics cache when there). Every setting of
:class:`langboot.tasks.perceive.WordGrounding` (neighbours of the same action, or of the
same action and shape; standardised or Fisher-weighted descriptors; k = 1..15) names each
described experience with that experience left out (:func:`langboot.tasks.perceive.grounding_cv`),
and agrees when the concept named is one its descriptions named most. The best setting is
WordGrounding's default. No episode the perception is measured on (``perception_agreement.py``,
``closed_loop.py``) is used here.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
os.environ.setdefault("MUJOCO_GL", "egl")


def measure(cache: Path | None, n_jobs: int = 1) -> list[dict]:
    """The cross-validation table of the demo's training run, best first."""
    from langboot._json import to_jsonable
    from langboot.experiments.act import effect_features, experience_concepts
    from langboot.experiments.physics_demo import physics_learning
    from langboot.tasks.perceive import grounding_cv

    pl = physics_learning(cache_dir=cache, n_jobs=n_jobs)
    run, d = pl.run, pl.learned.descriptions
    assert run.descriptors is not None
    concepts = experience_concepts([frozenset(s.tokens) for s in d.sentences], d.experiment.tolist(), len(run))
    scores = grounding_cv(run.actions, effect_features(run.descriptors), concepts, [r["Shape"] for r in run.truth])
    return [to_jsonable(s) for s in scores]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, default=Path.home() / ".cache" / "langboot" / "physics")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = measure(args.cache, args.jobs)
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    print("leave-one-out agreement of the word classifiers on the training run (seed 0), best first")
    print("| neighbours | distance | k | agree |\n|---|---|---:|---:|")
    for r in rows:
        print(f"| same action{' and shape' if r['by_shape'] else ''} | {r['weighting']} | {r['k']} | "
              f"{r['agree']}/{r['n']} ({100 * r['agree'] / r['n']:.1f}%) |")


if __name__ == "__main__":
    main()
