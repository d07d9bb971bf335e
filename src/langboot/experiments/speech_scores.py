"""The recognizer's scores beside the paper's (``langboot speech score``, docs/method.md#speech-scoring)."""

from __future__ import annotations

from pathlib import Path

from langboot.data.io import Corpus
from langboot.data.paper import load_paper
from langboot.experiments.paper import FigureComparison, PaperComparison, beside_paper, compare_recognizer
from langboot.speech import scoring as sc
from langboot.speech.corpus import read_utterances, transcripts

Row = dict[str, float | int | None]


def score_recognizers(
    corpus: Corpus, build_dir: str | Path | None = None
) -> tuple[dict[str, Row], dict[str, float] | None]:
    """Word accuracy and bag-of-words rates: the paper's, the authors' recognized file
    (when ``corpus`` has one), a ``langboot speech build`` folder and each of its voices.

    Returns
    -------
    rows : dict name -> scores
        ``"paper"``, ``"authors"``, ``"langboot"``, then ``"  <voice>"`` per voice.
    calibration : dict or None
        Brier score and expected calibration error of the build's word confidences.
    """

    published = load_paper()
    fig = published.recognizer
    rows: dict[str, dict[str, float | int | None]] = {
        "paper": {
            "n": published.dataset.descriptions, "word_accuracy": fig.word_accuracy.value,
            "bag_correct": fig.bag_correct.value, "false_rejection": fig.bag_false_rejection.value,
            "false_acceptance": fig.bag_false_acceptance.value, "vocabulary_accuracy": fig.vocabulary_correct.value,
            "vocabulary_false_rejection": fig.vocabulary_false_rejection.value,
            "vocabulary_false_acceptance": fig.vocabulary_false_acceptance.value,
        }
    }

    def add(name: str, n: int, acc: float | None, b: sc.BagScores) -> None:
        rows[name] = {
            "n": n, "word_accuracy": acc, "bag_correct": b.correct,
            "false_rejection": b.false_rejection, "false_acceptance": b.false_acceptance,
            "vocabulary_accuracy": b.vocabulary_accuracy,
            "mean_bag_correct": b.mean_correct, "mean_false_rejection": b.mean_false_rejection,
            "mean_false_acceptance": b.mean_false_acceptance,
            "vocabulary_false_rejection": b.vocabulary_false_rejection,
            "vocabulary_false_acceptance": b.vocabulary_false_acceptance,
        }

    calib: dict[str, float] | None = None
    vsize = len(corpus.schema.word_names)
    if corpus.recognized_name is not None and corpus.labeled_name is not None:
        lab, rec = corpus.labeled, corpus.recognized
        pairing = sc.pair_rows(lab, rec)
        recb = rec.bags()
        add("authors", len(lab), None, sc.bag_scores(lab.bags(), [recb[j] for j in pairing], vsize))
    if build_dir is not None:
        utts = read_utterances(build_dir)
        refs, hyps = transcripts(utts)
        vocab = set(corpus.schema.word_names)
        ref_bags = [frozenset(r) & vocab for r in refs]
        hyp_bags = [frozenset(h) & vocab for h in hyps]
        add("langboot", len(utts), sc.word_accuracy(refs, hyps).accuracy,
            sc.bag_scores(ref_bags, hyp_bags, vsize))
        with_conf = [(b, u.recognition.confidences) for b, u in zip(ref_bags, utts, strict=True)
                     if u.recognition.confidences is not None]
        if with_conf:
            cal = sc.calibration([b for b, _ in with_conf], [c for _, c in with_conf])
            calib = {"n": len(with_conf), "brier": cal.brier,
                     "expected_calibration_error": cal.expected_calibration_error}
        for voice in dict.fromkeys(u.voice for u in utts):
            idx = [i for i, u in enumerate(utts) if u.voice == voice]
            add(f"  {voice}", len(idx),
                sc.word_accuracy([refs[i] for i in idx], [hyps[i] for i in idx]).accuracy,
                sc.bag_scores([ref_bags[i] for i in idx], [hyp_bags[i] for i in idx], vsize))
    return rows, calib


def recognizer_comparison(rows: dict[str, Row], vocabulary_size: int) -> PaperComparison:
    """The rows of :func:`score_recognizers` beside the paper's figures.

    The authors' recognized file is held to the paper with the documented differences
    (``docs/paper.md``); a ``langboot speech build`` is another recognizer (espeak-ng
    voices, pocketsphinx), compared for information only.
    """
    figures: list[FigureComparison] = []
    if "authors" in rows:
        figures += compare_recognizer(rows["authors"], label="authors", vocabulary_size=vocabulary_size)
    if "langboot" in rows:
        figures += compare_recognizer(rows["langboot"], label="langboot", documented=False,
                                      vocabulary_size=vocabulary_size)
    return beside_paper(figures)
