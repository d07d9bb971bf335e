"""Fuzzing from grammars: generated BIF networks, audio in every format libsndfile
writes, and the service's form fields.

Mutations of one seed file mostly stop at the first malformed token; a grammar reaches
the checks behind it: table sizes that add up, joint sizes, ``default`` rows, constraint
nodes, ``langboot_*`` properties. What :meth:`WordAffordanceModel.from_bif` accepts must
also be saved and loaded again. The same rules as ``test_readers.py``: success or a
:class:`LangbootError` (for the service: any answer but a 5xx), no case over 10 s or over
the memory cap.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.fuzz.test_readers import FUZZ, WORK, _path, _run, mutate

# -- BIF from a grammar ----------------------------------------------------------------

NAMES = ["Action", "Color", "Shape", "Size", "ObjVel", "a", "b", "x_1", "grasps", "ball", "the", "rolls",
         "seen_rolls", "seen_a", "v_1", "A", "bäll", "\"q r\"", "absent", "9lives"]
PROPERTIES = {
    "langboot_format": ["1", "2", ""],
    "langboot_score": ["bic", "bdeu", "k2", "best"],
    "langboot_with_affordances": ["True", "False", "yes"],
    "langboot_affordance_prior": ["bdeu:1", "ml", "dirichlet:1e308", "dirichlet:0.5", "bdeu:-1"],
    "langboot_word_prior": ["ml", "dirichlet:1", "dirichlet:1e300", "bdeu:nan"],
    "langboot_max_fan_in": ["10", "0", "-3", "9" * 900, "2.5"],
    "langboot_ess": ["1.0", "0", "inf", "1e308"],
    "langboot_non_stochastic": ["Action", "Action Color Shape Size", "Nowhere", "rolls", ""],
    "langboot_n_examples": ["0", "40", "-1270", "9" * 30, "x"],
    "langboot_word_confidences": ["True", "False", "maybe"],
    "langboot_evidence": ["none", "seen_rolls"],
}
NUMBERS = ["0", "1", "0.5", "1e-300", "1e999", "-0", "nan", "0.25", "9" * 400, ".5", "1.0000001"]


@st.composite
def bif_networks(draw) -> str:
    """A BIF file from the grammar: a network block, variables, probability blocks, comments."""
    n = draw(st.integers(1, 7))
    names = draw(st.lists(st.sampled_from(NAMES), min_size=n, max_size=n, unique=True))
    cards = [draw(st.sampled_from([2, 2, 2, 3, 4, 1, 30, 1000])) for _ in names]
    kinds = [draw(st.sampled_from(["affordance", "word", "constraint", None, "noun"])) for _ in names]
    out = []

    def comment() -> str:
        return draw(st.sampled_from(["", "", "", " /* c */ ", " // c\n", " /* ", "\n/*/ */"]))

    props = draw(st.dictionaries(st.sampled_from(sorted(PROPERTIES)), st.none(), max_size=5))
    block = [f"  property {k} = {draw(st.sampled_from(PROPERTIES[k]))} ;" for k in props]
    if draw(st.booleans()) and block:
        block.append(block[0])  # a duplicated property
    net_name = draw(st.sampled_from(["net", '"my net"', "n"]))
    out.append(f"network {net_name} {{{comment()}\n" + "\n".join(block) + "\n}")
    for name, card, kind in zip(names, cards, kinds, strict=True):
        if kind == "word" or (kind is None and card == 2 and draw(st.booleans())):
            values = ["absent", name]
            card = 2
        else:
            values = [f"v{k}" for k in range(card)]
        if draw(st.integers(0, 20)) == 0:
            values = values[:-1] + [values[0]]  # repeated value
        declared = card if draw(st.integers(0, 20)) else draw(st.sampled_from([0, card + 1, 10**900]))
        extra = f" property kind = {kind} ;" if kind is not None else ""
        if kind == "constraint":
            extra += f" property constrains = {draw(st.sampled_from(names))} ;"
        out.append(f"variable {name} {{{comment()} type discrete [ {declared} ] {{ {', '.join(values)} }};{extra} }}")
    parents: dict[str, list[str]] = {}
    for i, name in enumerate(names):
        pool = names[:i] if draw(st.integers(0, 10)) else names  # now and then a cycle or a self-parent
        parents[name] = draw(st.lists(st.sampled_from(pool), max_size=min(4, len(pool)), unique=True)) if pool else []
    order = list(names)
    if draw(st.integers(0, 10)) == 0 and order:
        order.pop(draw(st.integers(0, len(order) - 1)))  # a variable without a probability block
    for name in order:
        ps = parents[name]
        card = 2 if "absent" in out[names.index(name) + 1] else cards[names.index(name)]
        head = f"probability ( {name}{' | ' + ', '.join(ps) if ps else ''} ) {{{comment()}"

        def row(k: int = card) -> str:
            if draw(st.integers(0, 8)) == 0:
                return ", ".join(draw(st.sampled_from(NUMBERS)) for _ in range(draw(st.integers(0, k + 1))))
            w = np.asarray(draw(st.lists(st.integers(0, 9), min_size=k, max_size=k)), dtype=float)
            w = w / w.sum() if w.sum() > 0 else w
            return ", ".join(repr(float(x)) for x in w)

        lines = [head]
        if not ps:
            lines.append(f"  table {row()};")
        else:
            pcards = [2 if "absent" in out[names.index(p) + 1] else cards[names.index(p)] for p in ps]
            if draw(st.booleans()) or np.prod(pcards) > 64:
                lines.append(f"  default {row()};")
            n_rows = draw(st.integers(0, min(8, int(np.prod(pcards)))))
            for _ in range(n_rows):
                combo = []
                for p, c in zip(ps, pcards, strict=True):
                    vals = ["absent", p] if "absent" in out[names.index(p) + 1] else [f"v{k}" for k in range(c)]
                    combo.append(draw(st.sampled_from(vals + ["nope"])) if draw(st.integers(0, 30)) == 0
                                 else draw(st.sampled_from(vals)))
                lines.append(f"  ({', '.join(combo)}) {row()};{comment()}")
        lines.append("}")
        out.append("\n".join(lines))
    text = "\n".join(out) + "\n"
    if draw(st.integers(0, 4)) == 0:
        text = mutate(text.encode(), draw(st.randoms(use_true_random=True))).decode("utf-8", "replace")
    return text


@FUZZ
@given(bif_networks())
def test_bif_from_a_grammar(text):
    from langboot.bn import WordAffordanceModel

    p = _path("grammar.bif", text.encode())

    def run():
        m = WordAffordanceModel.from_bif(p)
        # What from_bif accepts, save writes and load reads back (the same network).
        saved = WORK / f"{p.name}.json"
        m.save(saved)
        back = WordAffordanceModel.load(saved)
        assert back.schema_ == m.schema_ and back.structure_ == m.structure_
        m.posterior([m.schema_.affordance_names[0]], words=" ".join(m.vocabulary[:2]))

    _run("BIF grammar", run)


# -- audio in every format libsndfile writes -----------------------------------------------

def _audio_seeds() -> list[tuple[str, str, bytes]]:
    import soundfile as sf

    t = np.arange(1600) / 8000
    tone = 0.3 * np.sin(2 * np.pi * 440 * t)
    out = []
    for fmt in sorted(sf.available_formats()):
        for sub in sorted(sf.available_subtypes(fmt)):
            for channels in (1, 2):
                buf = io.BytesIO()
                x = tone if channels == 1 else np.stack([tone, -tone], axis=1)
                try:
                    sf.write(buf, x, 8000, format=fmt, subtype=sub)
                except Exception:  # noqa: BLE001 - not every format/subtype/rate combination is writable
                    continue
                if buf.getvalue():
                    out.append((fmt, sub, buf.getvalue()))
    return out


AUDIO_SEEDS = _audio_seeds()
AUDIO_TOKENS = [b"\x00" * 4, b"\xff" * 4, (384000).to_bytes(4, "little"), (1).to_bytes(4, "little"),
                (64).to_bytes(2, "little"), (7).to_bytes(2, "little"), b"fLaC", b"RIFF", b"OggS", b"FORM", b".snd"]


@st.composite
def audio_inputs(draw) -> bytes:
    fmt, sub, data = draw(st.sampled_from(AUDIO_SEEDS))
    kind = draw(st.sampled_from(["as is", "mutate", "mutate", "header", "header", "truncate"]))
    if kind == "as is":
        return data
    if kind == "truncate":
        return data[: draw(st.integers(0, len(data)))]
    if kind == "header":  # overwrite a field of the first 64 bytes with a hostile value
        i = draw(st.integers(0, min(60, len(data))))
        token = draw(st.sampled_from(AUDIO_TOKENS))
        return data[:i] + token + data[i + len(token):]
    return mutate(data, draw(st.randoms(use_true_random=True)))


def test_every_writable_format_is_a_seed():
    formats = {f for f, _, _ in AUDIO_SEEDS}
    assert {"WAV", "FLAC", "AIFF", "AU", "OGG", "CAF", "W64"} <= formats, formats
    assert len(AUDIO_SEEDS) > 100


@FUZZ
@given(audio_inputs())
def test_audio_in_every_format(data):
    from langboot.speech.audio import decode_audio_bytes

    _run("audio formats", lambda: decode_audio_bytes(data, source="fuzz"))


# -- the service's form fields ---------------------------------------------------------------

json_text = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=12)
    | st.sampled_from(["yellow small circle", "green2 small box", "blue big box", "Color=red", "x" * 300]),
    lambda c: st.lists(c, max_size=4) | st.dictionaries(
        st.sampled_from(["Color", "Shape", "Size", "Action", "x", ""]), c, max_size=4),
    max_leaves=8,
).map(json.dumps)
nested = st.tuples(st.sampled_from(["[", '{"Color":', '[{"a":']), st.integers(1, 3000)).map(
    lambda t: "[" + t[0] * t[1] + "1" + ("]" if t[0] == "[" else "}" if t[0].startswith("{") else "}]") * t[1] + "]")
form_text = st.one_of(json_text, nested, st.text(max_size=60), st.sampled_from(["9" * 5000, "1e999", "NaN", "[]"]))


@pytest.fixture(scope="module")
def service_client():
    pytest.importorskip("fastapi")
    from fastapi.testclient import TestClient

    from langboot.service import ModelRegistry, create_app
    from langboot.service.registry import demo_models

    with TestClient(create_app(ModelRegistry(demo_models(seed=3, n_experiments=60)))) as c:
        yield c


@FUZZ
@given(objects=form_text, instruction=form_text, model=st.sampled_from(["demo", "nope", "x" * 50, "%00"]),
       audio=st.sampled_from([b"", b"RIFF", b"\x00" * 64]))
def test_service_form_fields(service_client, objects, instruction, model, audio):
    def run():
        r = service_client.post(f"/api/models/{model}/speech", files={"audio": ("a.wav", audio, "audio/wav")},
                                data={"objects": objects})
        assert r.status_code < 500, r.text[:300]
        try:  # the same values as a JSON body, where they parse (else the raw text is the body)
            content = json.dumps({"objects": json.loads(objects), "instruction": instruction})
        except (TypeError, ValueError, RecursionError):
            content = objects
        r = service_client.post(f"/api/models/{model}/instruct", content=content,
                                headers={"content-type": "application/json"})
        assert r.status_code < 500, r.text[:300]

    _run("service forms", run)
