"""Fuzzing every reader: mutated real-looking files and random input: a hostile or
careless file must give one of langboot's errors, never a crash or a silent wrong answer.

Each reader gets real-looking files that langboot itself wrote (a simulated corpus in
the authors' layout, descriptors, a fitted model, a WAV), mutated by Hypothesis (bytes
inserted, deleted, replaced; lines duplicated, swapped; truncation; tokens such as tabs,
a BOM, 5,000-digit numbers, ``1e999``, NUL), plus random bytes and text. The only
allowed outcomes are success or one of langboot's own errors (:class:`LangbootError`);
any other exception, a hang or a memory blow-up is a failure.

``LANGBOOT_FUZZ_EXAMPLES`` sets the cases per reader (default 2,000: a few seconds
each); ``make fuzz`` runs many more and writes their counts to
``LANGBOOT_FUZZ_REPORT`` (one JSON line per reader and process).
"""

from __future__ import annotations

import atexit
import json
import os
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from langboot.errors import LangbootError

N_EXAMPLES = int(os.environ.get("LANGBOOT_FUZZ_EXAMPLES", "2000"))
FUZZ = settings(
    max_examples=N_EXAMPLES,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
)
CASES: Counter[str] = Counter()
#: Slowest case of each reader, in seconds.
SLOWEST: dict[str, float] = {}
SLOWEST_WALL: dict[str, float] = {}
#: Largest growth of the resident size during one case of each reader, in bytes.
LARGEST: dict[str, int] = {}
#: ``make fuzz`` (a report is asked for): every case under the memory cap, its peak measured.
CAPPED = bool(os.environ.get("LANGBOOT_FUZZ_REPORT"))
#: No case may take longer (seconds) or grow the process by more (bytes): the address
#: space is capped at what it is now plus this, so a case that asks for more fails with
#: a MemoryError (a crash) instead of being measured after the fact.
MAX_CASE_SECONDS = 10.0
MAX_CASE_BYTES = 2**30
WORK = Path(tempfile.mkdtemp(prefix="langboot-fuzz-"))


def _status(field: str) -> int:
    """A size from ``/proc/self/status`` (``VmSize``, ``VmRSS``, ``VmHWM``), in bytes."""
    with open("/proc/self/status", encoding="ascii") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(f"no {field} in /proc/self/status")


def _rss_bytes() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def limit_memory() -> int:
    """Before a case: cap the address space at its current size plus :data:`MAX_CASE_BYTES`
    (a case asking for more gets a MemoryError, a crash), and reset the peak resident
    size (``VmHWM``) so that the case's own peak can be read after it."""
    import resource

    cap = _status("VmSize") + MAX_CASE_BYTES
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (cap if hard == resource.RLIM_INFINITY else min(cap, hard), hard))
    with open("/proc/self/clear_refs", "w", encoding="ascii") as fh:
        fh.write("5")
    return cap


def _report() -> None:
    import shutil

    shutil.rmtree(WORK, ignore_errors=True)
    out = os.environ.get("LANGBOOT_FUZZ_REPORT")
    if out and CASES:
        with open(out, "a", encoding="utf-8") as fh:
            for reader, n in sorted(CASES.items()):
                fh.write(json.dumps({"reader": reader, "cases": n, "pid": os.getpid(),
                                     "max_seconds": SLOWEST.get(reader, 0.0),
                                     "max_wall_seconds": SLOWEST_WALL.get(reader, 0.0),
                                     "max_case_bytes": LARGEST.get(reader, 0), "base_rss": BASE_RSS,
                                     "max_rss": _rss_bytes(), "cap_bytes": MAX_CASE_BYTES}) + "\n")


atexit.register(_report)


# -- seed files, written by langboot ---------------------------------------------------
def _seeds() -> dict[str, bytes]:
    from langboot.bn import WordAffordanceModel
    from langboot.data import Corpus, Schema, write_corpus
    from langboot.language.describer import describe_experiments
    from langboot.speech.audio import write_wav
    from langboot.world import make_instructions, simulate, write_descriptors

    root = WORK / "seed"
    schema = Schema.paper()
    sim = simulate(12, seed=np.random.default_rng(0), descriptors=True)
    desc = describe_experiments(sim.records, 1, seed=np.random.default_rng(1))
    ins = make_instructions()
    ins = type(ins)(ins.texts[:6], ins.columns, ins.votes[:6], ins.n_judges)
    write_corpus(Corpus(root, schema, {"sent-lab": desc.dataset(schema)}, sim.experiments(schema), ins), root)
    write_descriptors(sim.descriptors, sim.ids, root / "descriptors.txt")
    from tests.helpers import tiny_dataset

    WordAffordanceModel().fit(tiny_dataset(n=40)).save(root / "model.json")
    WordAffordanceModel().fit(tiny_dataset(n=40)).write_bif(root / "model.bif")
    t = np.arange(3200) / 16000
    write_wav(root / "a.wav", 0.3 * np.sin(2 * np.pi * 440 * t))
    return {
        "schema": (root / "config" / "networkDefinition.txt").read_bytes(),
        "bag": (root / "data" / "sent-lab_aff_bag.txt").read_bytes(),
        "experiments": (root / "config" / "affdata.txt").read_bytes(),
        "instructions": (root / "data" / "instructions_judgement.txt").read_bytes(),
        "descriptors": (root / "descriptors.txt").read_bytes(),
        "model": (root / "model.json").read_bytes(),
        "bif": (root / "model.bif").read_bytes(),
        "audio": (root / "a.wav").read_bytes(),
    }


SEEDS = _seeds()
BASE_RSS = _rss_bytes()

TOKENS = [
    b"\t", b"\n", b"\r\n", b"\r", b"\xef\xbb\xbf", b"-", b"", b" ", b"9" * 5000, b"1e999", b"-1e999", b"nan",
    b"inf", b"\x00", b"\xff\xfe", "é".encode(), "\u2028".encode(), b"Action", b"grasp", b"Color.green1", b"the",
    b"\"", b"{", b"[", b"]", b"}", b",", b":", b"null", b"true", b"-1", b"0", b"5", b"6", b"2.5", b"1e308",
    b"99999999999999999999", b"[[[[[[[[[[", b"\t\t\t", b"\n\n", b"RIFF", b"WAVE", b"fmt ", b"data",
    b"\x01\x00", b"\xff\xff\xff\xff", b"\x00\x00\x00\x00",
]


def mutate(base: bytes, rnd) -> bytes:
    """One to three edits at uniformly random places (``rnd`` comes from Hypothesis).

    Most edits keep the file valid UTF-8 and swap in tokens of the file itself, so the
    reader gets past the header into the rows, where the interesting errors are.
    """
    own = [t for t in base.replace(b"\n", b"\t").split(b"\t") if t and len(t) < 40]
    data = base
    for _ in range(rnd.choice((1, 1, 1, 2, 2, 3))):
        n = len(data)
        i = rnd.randrange(n + 1)
        token = rnd.choice(own) if own and rnd.random() < 0.5 else rnd.choice(TOKENS)
        kind = rnd.choices(
            ("replace_field", "insert", "delete", "dup_line", "swap_lines", "repeat", "flip", "truncate", "bytes"),
            weights=(30, 20, 12, 10, 8, 5, 5, 5, 5),
        )[0]
        if kind == "replace_field":
            lines = data.split(b"\n")
            a = rnd.randrange(len(lines))
            fields = lines[a].split(b"\t")
            fields[rnd.randrange(len(fields))] = token
            lines[a] = b"\t".join(fields)
            data = b"\n".join(lines)
        elif kind == "insert":
            data = data[:i] + token + data[i:]
        elif kind == "delete":
            data = data[:i] + data[i + rnd.randrange(1, 16):]
        elif kind == "flip" and n:
            j = rnd.randrange(n)
            data = data[:j] + bytes([data[j] ^ (1 << rnd.randrange(8))]) + data[j + 1:]
        elif kind == "truncate":
            data = data[:i]
        elif kind == "bytes":
            data = data[:i] + rnd.randbytes(rnd.randrange(1, 8)) + data[i:]
        elif kind in ("dup_line", "swap_lines", "repeat"):
            lines = data.split(b"\n")
            a, b = rnd.randrange(len(lines)), rnd.randrange(len(lines))
            if kind == "dup_line":
                lines.insert(b, lines[a])
            elif kind == "swap_lines":
                lines[a], lines[b] = lines[b], lines[a]
            else:
                lines[a] = lines[a] * rnd.randrange(2, 6)
            data = b"\n".join(lines)
    return data


def inputs(seed: str) -> st.SearchStrategy[bytes]:
    """Mostly mutated seed files (few edits, so parsing goes deep), some random input."""
    base = SEEDS[seed]
    return st.one_of(
        st.randoms(use_true_random=True).map(lambda rnd: mutate(base, rnd)),
        st.randoms(use_true_random=True).map(lambda rnd: mutate(base, rnd)),
        st.randoms(use_true_random=True).map(lambda rnd: mutate(base, rnd)),
        st.binary(max_size=200),
        st.text(alphabet=st.sampled_from("\t\n -.:abcAgraspColr0159é\ufeff"), max_size=200).map(str.encode),
    )


def _path(name: str, data: bytes) -> Path:
    p = WORK / f"{os.getpid()}-{name}"
    p.write_bytes(data)
    return p


def _run(reader: str, fn) -> None:
    """Run one case: success or a langboot error, within :data:`MAX_CASE_SECONDS` of CPU time.

    CPU time of this process, not wall time: the machine may be shared, and a case's own
    cost is what the limit is about (the wall time is reported beside it).
    """
    import time

    CASES[reader] += 1
    if CAPPED:
        limit_memory()
        base = _status("VmRSS")
    start, cpu = time.perf_counter(), time.process_time()
    try:
        fn()
    except LangbootError:
        pass
    finally:
        took, wall = time.process_time() - cpu, time.perf_counter() - start
        SLOWEST[reader] = max(SLOWEST.get(reader, 0.0), took)
        SLOWEST_WALL[reader] = max(SLOWEST_WALL.get(reader, 0.0), wall)
        if CAPPED:
            LARGEST[reader] = max(LARGEST.get(reader, 0), _status("VmHWM") - base)
    assert took < MAX_CASE_SECONDS, f"a {reader} case took {took:.1f} s of CPU time"


@pytest.fixture(scope="module")
def paper_schema():
    from langboot.data import Schema

    return Schema.paper()


@FUZZ
@given(inputs("schema"))
def test_schema_reader(data):
    from langboot.data import read_schema

    p = _path("networkDefinition.txt", data)
    _run("schema", lambda: read_schema(p))


@FUZZ
@given(inputs("bag"))
def test_bag_reader(data):
    from langboot.data import Schema, read_bag_dataset

    p = _path("x_aff_bag.txt", data)
    _run("bags", lambda: read_bag_dataset(p, Schema.paper()))


@FUZZ
@given(inputs("experiments"))
def test_experiments_reader(data):
    from langboot.data import Schema
    from langboot.data.io import read_experiments

    p = _path("affdata.txt", data)
    _run("experiments", lambda: read_experiments(p, Schema.paper()))


@FUZZ
@given(inputs("instructions"))
def test_instructions_reader(data):
    from langboot.data import Schema, read_instructions

    p = _path("instructions_judgement.txt", data)

    def run():
        ins = read_instructions(p, Schema.paper())
        ins.compatible_masks(Schema.paper())

    _run("instructions", run)


@FUZZ
@given(inputs("descriptors"))
def test_descriptors_reader(data):
    from langboot.world import read_descriptors

    p = _path("descriptors.txt", data)
    _run("descriptors", lambda: read_descriptors(p))


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=4),
    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=4), c, max_size=3),
    max_leaves=6,
)


def _json_paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _json_paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _json_paths(v, prefix + (i,))


MODEL = json.loads(SEEDS["model"])
MODEL_PATHS = [p for p in _json_paths(MODEL) if p]


def _set(obj, path, value):
    obj = json.loads(json.dumps(obj))
    target = obj
    for k in path[:-1]:
        target = target[k]
    target[path[-1]] = value
    return obj


model_inputs = st.one_of(
    inputs("model"),
    st.tuples(st.sampled_from(MODEL_PATHS), json_values).map(
        lambda pv: json.dumps(_set(MODEL, pv[0], pv[1])).encode()),
    st.tuples(st.sampled_from(MODEL_PATHS),
              st.sampled_from(["1e999", "-1e999", "NaN", "9" * 5000, "[" * 200 + "]" * 200]))
    .map(lambda pv: json.dumps(_set(MODEL, pv[0], "@@")).replace('"@@"', pv[1]).encode()),
)


@FUZZ
@given(model_inputs)
def test_model_reader(data):
    from langboot.bn import WordAffordanceModel

    p = _path("model.json", data)

    def run():
        m = WordAffordanceModel.load(p)
        # A loaded model must also answer a query (or refuse it with a langboot error).
        m.posterior([m.schema_.affordance_names[0]], words=" ".join(m.vocabulary[:2]))

    _run("model JSON", run)


@FUZZ
@given(inputs("bif"))
def test_bif_reader(data):
    from langboot.bn import WordAffordanceModel

    p = _path("model.bif", data)

    def run():
        m = WordAffordanceModel.from_bif(p)
        m.posterior([m.schema_.affordance_names[0]], words=" ".join(m.vocabulary[:2]))

    _run("BIF", run)


@FUZZ
@given(inputs("audio"))
def test_audio_reader(data):
    from langboot.speech.audio import decode_audio_bytes

    _run("audio", lambda: decode_audio_bytes(data, source="fuzz.wav"))
