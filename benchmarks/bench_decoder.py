"""Decoder search settings against word accuracy: the speech build's accuracy/time trade-off.

    python benchmarks/bench_decoder.py [--per-voice 40] [--mllr DIR]

The same utterances (``--per-voice`` labeled descriptions per voice, evenly spaced over
the authors' 1270, as in a build: voices en-us+m3 / en-us+f3, 150 words/min, pink noise
at 25 dB SNR) are synthesized once, then decoded with each setting of
:data:`SETTINGS` (pocketsphinx beams and per-frame limits over its defaults), in this
process, one after another. Reported per setting: word accuracy, CPU seconds per
utterance of the decoding (``time.process_time``), and the ratio to the default
settings. ``--mllr DIR`` decodes with the MLLR transforms of a build (its
``speech/settings.json``), as the last pass of a build does. Nothing asserts a time.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DATA = REPO.parent / "shared" / "AffordancesAndSpeech" / "bayesian_net"

#: name -> pocketsphinx settings over its defaults (beam 1e-48, wbeam 7e-29,
#: pbeam 1e-48, maxhmmpf 30000, topn 4).
SETTINGS: dict[str, dict[str, float]] = {
    "default": {},
    "beam 1e-40": {"beam": 1e-40, "pbeam": 1e-40},
    "beam 1e-30": {"beam": 1e-30, "pbeam": 1e-30},
    "beam 1e-30, wbeam 1e-20": {"beam": 1e-30, "pbeam": 1e-30, "wbeam": 1e-20},
    "beam 1e-20, wbeam 1e-15": {"beam": 1e-20, "pbeam": 1e-20, "wbeam": 1e-15},
    "maxhmmpf 3000": {"maxhmmpf": 3000},
    "topn 2": {"topn": 2},
    "beam 1e-30, topn 2": {"beam": 1e-30, "pbeam": 1e-30, "topn": 2},
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--per-voice", type=int, default=40, help="utterances per voice (default 40)")
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--mllr", type=Path, default=None, help="a build folder whose MLLR transforms to use")
    ap.add_argument("--only", action="append", choices=sorted(SETTINGS), help="only these settings")
    ap.add_argument("--json", type=Path, default=None, help="also write the table as JSON here")
    args = ap.parse_args(argv)

    from langboot.data import read_corpus
    from langboot.data.sentences import sentence_from_bag
    from langboot.speech.corpus import BuildSettings, assign_voices, mllr_subset_rows
    from langboot.speech.scoring import word_accuracy

    corpus = read_corpus(args.data)
    texts = [sentence_from_bag(b) for b in corpus.labeled.bags()]
    n_exp = None if corpus.experiments is None else len(corpus.experiments.ids)
    base = BuildSettings()
    voices = assign_voices(len(texts), base.voices, n_exp)
    rows = mllr_subset_rows(voices, args.per_voice)
    mllr: dict[str, str] = {}
    if args.mllr is not None:
        mllr = json.loads((args.mllr / "speech" / "settings.json").read_text())["settings"]["mllr"]
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    audio = {i: base.synthesizer(voices[i]).synthesize(texts[i]) for i in rows}
    synth_s = time.perf_counter() - t0
    refs = [tuple(texts[i].split()) for i in rows]
    table = []
    for name, search in SETTINGS.items():
        if args.only and name not in args.only:
            continue
        settings = BuildSettings(decoder=search, mllr=mllr)
        recs = {v: settings.recognizer(v) for v in base.voices}
        for v, r in recs.items():  # load the decoders before the clock starts
            r.recognize(audio[next(i for i in rows if voices[i] == v)])
        c, t = time.process_time(), time.perf_counter()
        hyps = [recs[voices[i]].recognize(audio[i]).words for i in rows]
        cpu, wall = time.process_time() - c, time.perf_counter() - t
        acc = word_accuracy(refs, hyps).accuracy
        table.append({"setting": name, "decoder": search, "word_accuracy": acc,
                      "cpu_s_per_utterance": cpu / len(rows), "wall_s_per_utterance": wall / len(rows)})
        print(f"{name:28s} accuracy {100 * acc:5.1f}%  decode CPU {1e3 * cpu / len(rows):7.1f} ms/utt "
              f"(wall {1e3 * wall / len(rows):7.1f})", flush=True)
    ref = next((r for r in table if r["setting"] == "default"), None)
    print()
    print("| setting | word accuracy | decode CPU ms/utterance | vs default |")
    print("|---|---|---|---|")
    for r in table:
        rel = f"{r['cpu_s_per_utterance'] / ref['cpu_s_per_utterance']:.2f}x" if ref else "n/a"
        print(f"| {r['setting']} | {100 * r['word_accuracy']:.1f}% | {1e3 * r['cpu_s_per_utterance']:.0f} | {rel} |")
    print(f"\n{len(rows)} utterances ({args.per_voice} per voice{', MLLR of ' + str(args.mllr) if mllr else ''}); "
          f"synthesis {synth_s:.1f} s; load average before {', '.join(f'{x:.2f}' for x in load_before)}, "
          f"after {', '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} CPUs")
    if args.json:
        args.json.write_text(json.dumps({"rows": len(rows), "mllr": bool(mllr), "table": table}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
