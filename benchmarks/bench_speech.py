"""Throughput of the speech chain: utterances per second with 1 and 2 processes.

Stages, each timed on the same utterances (the first N labeled descriptions of the
authors' data, as sentences; voices en-us+m3 / en-us+f3 taking turns, 150 words/min,
pink noise at 25 dB SNR):

* synthesis: espeak-ng to 16 kHz samples, plus the noise;
* recognition: pocketsphinx forward (Viterbi) pass of pre-synthesized audio;
* recognition + lattice: the same plus the lattice, N-best list and confidences;
* end to end: synthesis + forward recognition (what ``langboot speech build`` does).

Worker processes are started and warmed up (decoder loaded) before the clock starts.

Run: ``python benchmarks/bench_speech.py [--n 60] [--data DIR] [--lattice-n 12]``.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DATA = REPO.parent / "shared" / "AffordancesAndSpeech" / "bayesian_net"
VOICES = ("en-us+m3", "en-us+f3")
SNR_DB = 25.0

_STATE: dict[str, object] = {}


def _components(lattice: bool):
    from langboot.speech import EspeakSynthesizer, PocketsphinxRecognizer

    key = f"rec-{lattice}"
    if key not in _STATE:
        _STATE[key] = PocketsphinxRecognizer(lattice=lattice)
        _STATE["syn"] = {v: EspeakSynthesizer(voice=v, snr_db=SNR_DB) for v in VOICES}
    return _STATE["syn"], _STATE[key]


def _warm(lattice: bool) -> int:
    from langboot.speech import EspeakSynthesizer

    syn, rec = _components(lattice)
    rec.recognize(EspeakSynthesizer(snr_db=SNR_DB).synthesize("the robot grasps the ball"))
    return os.getpid()


def _synth(job):
    i, text = job
    syn, _ = _components(False)
    return syn[VOICES[i % 2]].synthesize(text)


def _recognize(samples):
    _, rec = _components(False)
    return rec.recognize(samples).words


def _recognize_lattice(samples):
    _, rec = _components(True)
    return len(rec.recognize(samples).nbest)


def _end_to_end(job):
    i, text = job
    syn, rec = _components(False)
    return rec.recognize(syn[VOICES[i % 2]].synthesize(text)).words


def _time(fn, items, procs: int, lattice: bool = False) -> float:
    if procs == 1:
        _warm(lattice)
        t0 = time.perf_counter()
        for x in items:
            fn(x)
        return time.perf_counter() - t0
    with ProcessPoolExecutor(max_workers=procs) as pool:
        list(pool.map(_warm, [lattice] * (4 * procs)))
        t0 = time.perf_counter()
        list(pool.map(fn, items, chunksize=max(1, len(items) // (8 * procs))))
        return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--n", type=int, default=60, help="utterances per stage")
    parser.add_argument("--lattice-n", type=int, default=12, help="utterances for the lattice stage")
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA)
    args = parser.parse_args()

    from langboot.data import read_corpus
    from langboot.data.sentences import sentence_from_bag
    from langboot.speech import EspeakSynthesizer

    texts = [sentence_from_bag(b) for b in read_corpus(args.data).labeled.bags()[: args.n]]
    jobs = list(enumerate(texts))
    audio = [EspeakSynthesizer(voice=VOICES[i % 2], snr_db=SNR_DB).synthesize(t) for i, t in jobs]
    seconds_of_audio = sum(a.size for a in audio) / 16000
    print(f"{len(texts)} utterances, {seconds_of_audio / len(texts):.2f} s of audio each on average, "
          f"{os.cpu_count()} cores")
    print(f"{'stage':<28}{'1 process':>14}{'2 processes':>14}{'speed-up':>10}")
    stages = [
        ("synthesis", _synth, jobs, False),
        ("recognition (forward)", _recognize, audio, False),
        ("recognition + lattice", _recognize_lattice, audio[: args.lattice_n], True),
        ("end to end (build)", _end_to_end, jobs, False),
    ]
    for name, fn, items, lattice in stages:
        rates = []
        for procs in (1, 2):
            t = _time(fn, items, procs, lattice)
            rates.append(len(items) / t)
        print(f"{name:<28}{rates[0]:>10.2f} u/s{rates[1]:>10.2f} u/s{rates[1] / rates[0]:>9.2f}x")
    print("u/s = utterances per second (higher is better)")


if __name__ == "__main__":
    main()
