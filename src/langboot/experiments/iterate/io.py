"""The file format of iterative learning, and its JSON.

Input: the output folder of ``langboot speech build --lattice`` (:func:`load_spoken_corpus`).
Output: an iterated corpus in the authors' layout (:func:`write_iterated`), so
``--data OUT`` works with every command, with ``OUT/iterate/result.json`` (one run),
``OUT/iterate/weights.jsonl`` (per utterance) and, from ``--study``,
``OUT/iterate/study.json`` (:func:`read_iterate_report` reads it back for the report).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from langboot.data.dataset import Dataset
from langboot.data.io import Corpus, read_corpus, write_corpus
from langboot.experiments.iterate.results import IterateReport, IterateResult, IterateStudy, _tidy
from langboot.experiments.iterate.study import IterateSettings, SpokenCorpus, experiment_ids
from langboot.tasks.context import NBest, with_words

if TYPE_CHECKING:
    import pandas as pd

#: Name of the iterated bag file in an output corpus (``data/<name>_aff_bag.txt``).
ITERATED_NAME = "sent-all_langboot_iterated"
#: The 1-best bags in an output corpus (``OUT/iterate/...``).
ONE_BEST_FILE = "sent-all_langboot_1best_aff_bag.txt"


# -- the spoken corpus ----------------------------------------------------------------


def spoken_corpus(corpus: Corpus, utterances: Sequence[Any]) -> SpokenCorpus:
    """Pair a build's utterances (:class:`langboot.speech.corpus.Utterance`) with its labels."""
    from langboot.errors import DataFormatError

    labeled = corpus.labeled
    if len(utterances) != len(labeled):
        raise DataFormatError(
            f"{len(utterances)} utterances but {len(labeled)} labeled descriptions: not the same build",
            path=corpus.root,
        )
    words = labeled.schema.word_names
    hyps, nbests, one = [], [], []
    for u in utterances:
        cands = [(tuple(w), float(p)) for w, p in u.recognition.nbest] or [(tuple(u.recognition.words), 1.0)]
        seqs = [w for w, _ in cands]
        best = tuple(u.recognition.words)
        if best not in seqs:
            # The Viterbi 1-best is not always among the lattice's N-best: keep it as a
            # candidate, with the smallest probability on the list.
            cands.append((best, min(p for _, p in cands)))
            seqs.append(best)
        hyps.append(tuple(seqs))
        one.append(seqs.index(best))
        nbests.append(NBest.from_hypotheses(cands, words))
    n_exp = None if corpus.experiments is None else len(corpus.experiments.ids)
    return SpokenCorpus(
        labeled=labeled,
        references=tuple(tuple(u.text.split()) for u in utterances),
        hypotheses=tuple(hyps),
        nbests=tuple(nbests),
        one_best=np.asarray(one, dtype=np.int64),
        experiment=experiment_ids(labeled, n_exp),
        instructions=corpus.instructions,
        corpus=corpus,
    )


def load_spoken_corpus(build: str | Path) -> SpokenCorpus:
    """Read the output folder of ``langboot speech build`` (best with ``--lattice``)."""
    from langboot.speech.corpus import read_utterances

    return spoken_corpus(read_corpus(build), read_utterances(build))



# -- JSON -----------------------------------------------------------------------------


def settings_json(settings: IterateSettings) -> dict[str, Any]:
    """JSON-ready settings."""
    d = asdict(settings)
    d["lambdas"] = list(settings.lambdas)
    return d


def result_json(result: IterateResult) -> dict[str, Any]:
    """One run: settings, the chosen lambda and its scores, convergence, rounds (``result.json``)."""
    return {
        "settings": settings_json(result.settings),
        "lam": result.lam,
        "lambda_scores": {str(k): v for k, v in result.lambda_scores.items()},
        "converged": result.converged,
        "reference": _plain(result.reference),
        "rounds": [_plain(r) for r in result.rounds],
        "refusal_gaps": [_plain(g) for g in result.refusal_gaps],
        "oracle": None if result.oracle is None else _plain(result.oracle),
    }


def study_json(study: IterateStudy) -> dict[str, Any]:
    """The study: goals, tables, runs and per-seed values (``study.json``)."""
    return {
        "goals": study.goals(),
        "tables": {k: _records(f) for k, f in study.tables().items()},
        "runs": {k: result_json(v) for k, v in study.runs.items()},
        "seeds": {k: {"seeds": list(v.seeds), "values": {a: list(b) for a, b in v.values.items()}}
                  for k, v in study.seeds.items()},
        "impossible_corpus": {k: result_json(v) for k, v in study.impossible_corpus.items()},
    }


def _records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    """Rows as JSON-able dicts (missing cells None, not NaN)."""
    import pandas as pd

    return [{k: (None if v is pd.NA or (isinstance(v, float) and v != v) else _plain(v)) for k, v in row.items()}
            for row in frame.to_dict("records")]


def _plain(obj: Any) -> Any:
    if hasattr(obj, "__dataclass_fields__"):
        return {k: _plain(v) for k, v in asdict(obj).items()}
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj




# -- the iterated corpus -------------------------------------------------------------


def write_iterated(result: IterateResult, spoken: SpokenCorpus, out: str | Path) -> Path:
    """Write the iterated corpus in the authors' layout (``--data OUT`` works everywhere).

    ``OUT/config/...``, ``OUT/data/<labeled>_aff_bag.txt`` (the true descriptions),
    ``OUT/data/sent-all_langboot_iterated_aff_bag.txt`` (the final chosen transcripts:
    the corpus's recognized set), the judged instructions when the build had them,
    ``OUT/iterate/result.json`` (every round) and ``OUT/iterate/weights.jsonl`` (per
    utterance: its candidates, ASR posteriors and final weights; the soft variant's
    expected counts).
    """
    from langboot._io import write_text_atomic

    out = Path(out)
    corpus = spoken.corpus
    name = corpus.labeled_name or "sent-1-5_lab"
    write_corpus(
        Corpus(out, spoken.labeled.schema, {name: spoken.labeled, ITERATED_NAME: result.dataset},
               corpus.experiments, corpus.instructions),
        out,
    )
    from langboot.data.io import write_bag_dataset

    # The recognizer's 1-best bags beside it (not in data/, where the iterated set is the
    # corpus's recognized one): ``reproduce --iterated OUT`` shows both.
    one = with_words(spoken.labeled, np.stack([nb.presence[b] for nb, b in zip(spoken.nbests, spoken.one_best,
                                                                              strict=True)]))
    write_bag_dataset(one, out / "iterate" / ONE_BEST_FILE)
    lines = []
    for i, (hyps, nb, w) in enumerate(zip(spoken.hypotheses, spoken.nbests, result.weights, strict=True)):
        lines.append(json.dumps({
            "index": i, "hypotheses": [" ".join(h) for h in hyps], "asr": nb.asr.tolist(), "weights": w.tolist(),
            "chosen": int(result.chosen[i]),
        }) + "\n")
    write_text_atomic(out / "iterate" / "weights.jsonl", "".join(lines))
    write_text_atomic(out / "iterate" / "result.json", json.dumps(result.to_dict(), indent=1) + "\n")
    return out


def reproduce_extras(out: str | Path, schema: Any) -> dict[str, Dataset]:
    """The rows ``langboot reproduce --iterated OUT`` adds: "ours, 1-best" and "ours, iterated"."""
    from langboot.data.io import read_bag_dataset
    from langboot.errors import DataFormatError

    out = Path(out)
    files = {"ours, 1-best": out / "iterate" / ONE_BEST_FILE,
             "ours, iterated": out / "data" / f"{ITERATED_NAME}_aff_bag.txt"}
    for f in files.values():
        if not f.exists():
            raise DataFormatError("not an output folder of `langboot speech iterate`", path=f)
    return {k: read_bag_dataset(f, schema) for k, f in files.items()}


def read_iterate_report(out: str | Path) -> IterateReport:
    """Read ``OUT/iterate/study.json`` (written by ``langboot speech iterate --study``)."""
    import pandas as pd

    from langboot.errors import DataFormatError

    out = Path(out)
    path = out / "iterate" / "study.json" if out.is_dir() else out
    from langboot._io import read_input_json

    if not path.exists():
        raise DataFormatError("no study (run `langboot speech iterate --study` first)", path=path)
    doc = read_input_json(path, what="study")  # regular file, size limit, JSON depth
    try:
        tables = {k: _tidy(pd.DataFrame(v)) for k, v in doc["tables"].items()}
        goals = dict(doc["goals"])
    except (KeyError, TypeError, AttributeError) as exc:
        raise DataFormatError(f"not a study of `langboot speech iterate --study` ({exc})", path=path) from None
    return IterateReport(str(path), goals, tables)
