"""The file format of iterative learning, and its JSON.

Input: the output folder of ``langboot speech build --lattice`` (:func:`load_spoken_corpus`).
Output: an iterated corpus in the authors' layout (:func:`write_iterated`), so
``--data OUT`` works with every command, with ``OUT/iterate/result.json`` (one run),
``OUT/iterate/weights.jsonl`` (per utterance) and, from ``--study``,
``OUT/iterate/study.json`` (:func:`write_study`; :func:`read_iterate_report` reads it back
for the report). Both JSON files are ``to_jsonable`` of the result (:mod:`langboot._json`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from langboot._json import to_jsonable
from langboot.data.dataset import Dataset
from langboot.data.io import Corpus, read_corpus, write_corpus
from langboot.experiments.iterate.results import IterateReport, IterateResult, IterateStudy, _tidy
from langboot.experiments.iterate.study import SpokenCorpus, experiment_ids
from langboot.tasks.context import NBest, with_words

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
    write_text_atomic(out / "iterate" / "result.json", json.dumps(to_jsonable(result), indent=1) + "\n")
    return out


def write_study(study: IterateStudy, out: str | Path) -> Path:
    """Write ``OUT/iterate/study.json`` (:func:`read_iterate_report` reads it back): the
    study's runs, seeds, goals and tables, ``to_jsonable(study)``."""
    from langboot._io import write_text_atomic

    path = Path(out) / "iterate" / "study.json"
    write_text_atomic(path, json.dumps(to_jsonable(study), indent=1) + "\n")
    return path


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
