"""What a BIF file may cost: the sum of its tables, the joint
size, a linear-time tokenizer, short error messages, and checked ``langboot_*`` properties."""

from __future__ import annotations

import json
import time
import tracemalloc

import numpy as np
import pytest

from langboot import limits
from langboot.bn import WordAffordanceModel
from langboot.bn.bif import parse_bif
from langboot.errors import DataFormatError, LimitExceededError
from tests.bn.test_bif import GOOD, zero_row_model


def default_filled(n_tables: int, n_parents: int, card: int = 2) -> str:
    """A small file whose tables are filled from one ``default`` row each: node ``c<i>`` has
    the parents ``p0 .. p<n_parents-1>``, so each table has ``card ** (n_parents + 1)`` entries."""
    values = ", ".join(f"v{k}" for k in range(card))
    uniform = ", ".join([repr(1 / card)] * card)
    parents = [f"p{j}" for j in range(n_parents)]
    children = [f"c{i}" for i in range(n_tables)]
    lines = ["network big { }"]
    lines += [f"variable {v} {{ type discrete [ {card} ] {{ {values} }}; }}" for v in parents + children]
    lines += [f"probability ( {p} ) {{ table {uniform}; }}" for p in parents]
    lines += [f"probability ( {c} | {', '.join(parents)} ) {{ default {uniform}; }}" for c in children]
    return "\n".join(lines) + "\n"


def test_tables_filled_from_default_rows_are_limited_by_their_sum():
    text = default_filled(n_tables=12, n_parents=9)  # 12 tables of 1,024 entries: each far below max_table_size
    assert len(text) < 8000
    assert parse_bif(text).network.cpts["c0"].size == 1024  # within the budget it reads
    tracemalloc.start()
    try:
        with limits.override(max_model_cells=10_000), pytest.raises(LimitExceededError) as info:
            parse_bif(text, "big.bif")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert info.value.limit == "max_model_cells" and "big.bif" in str(info.value)
    assert "LANGBOOT_MAX_MODEL_CELLS" in str(info.value)
    assert peak < 10_000 * 8 * 4  # refused before the tables past the budget were allocated


def test_the_default_budget_refuses_a_few_kilobytes_asking_for_gigabytes():
    # 8 tables of 2**25 entries (256 MiB each, within max_table_size): 2 GiB in all, from 3.7 KB
    text = default_filled(n_tables=8, n_parents=24)
    assert len(text) < 4_000
    start = time.perf_counter()
    with pytest.raises(LimitExceededError) as info:
        parse_bif(text)
    assert info.value.limit == "max_model_cells"
    assert time.perf_counter() - start < 10


def test_a_model_file_is_limited_by_the_sum_of_its_tables(tmp_path):
    m = zero_row_model()
    d = m.to_dict()
    total = sum(np.asarray(v).size for v in d["cpts"].values())
    path = tmp_path / "m.json"
    path.write_text(json.dumps(d))
    WordAffordanceModel.load(path)
    with limits.override(max_model_cells=total - 1), pytest.raises(LimitExceededError) as info:
        WordAffordanceModel.load(path)
    assert info.value.limit == "max_model_cells" and str(path) in str(info.value)
    with limits.override(max_model_cells=total):
        WordAffordanceModel.load(path)


def test_bif_applies_max_joint_size_so_what_it_reads_can_be_saved_and_loaded(tmp_path):
    values = ", ".join(f"v{k}" for k in range(300))
    row = ", ".join(["0"] * 299 + ["1"])
    text = "network j { }\n" + "".join(
        f"variable a{i} {{ type discrete [ 300 ] {{ {values} }}; }}\nprobability ( a{i} ) {{ table {row}; }}\n"
        for i in range(3)
    )  # 300**3 = 27 million joint configurations, each table 300 entries
    with pytest.raises(LimitExceededError) as info:
        parse_bif(text, "joint.bif")
    assert info.value.limit == "max_joint_size" and "joint.bif" in str(info.value)
    with limits.override(max_joint_size=300**3):  # raised, it reads; saved, it loads under the same limits
        path = tmp_path / "joint.bif"
        path.write_text(text)
        model = WordAffordanceModel.from_bif(path)
        model.save(tmp_path / "joint.json")
        assert WordAffordanceModel.load(tmp_path / "joint.json").schema_ == model.schema_


def test_a_900_digit_number_is_shortened_in_the_message():
    huge = "9" * 900
    for text in (GOOD.replace("(q) 0.1, 0.9;", f"(q) 0.1, {huge};"),
                 GOOD.replace("(q) 0.1, 0.9;", f"(q) 0.1, x{huge};"),
                 GOOD.replace("[ 2 ] { p, q }", f"[ {huge} ] {{ p, q }}")):
        with pytest.raises(DataFormatError) as info:
            parse_bif(text, "n.bif")
        assert len(str(info.value)) < 300 and "9" * 50 not in str(info.value), str(info.value)[:400]


@pytest.mark.parametrize("unit", ["/* ", "/* x", "/*\n", "/*a/"])
def test_unclosed_comments_take_linear_time(unit):
    text = GOOD + unit * (200_000 // len(unit))  # 200 KB; the quadratic stripper took minutes
    start = time.perf_counter()
    with pytest.raises(DataFormatError, match=r"unterminated /\* comment") as info:
        parse_bif(text, "c.bif")
    assert time.perf_counter() - start < 2
    assert info.value.line == GOOD.count("\n") + 1


def test_the_tokenizer_holds_the_text_and_tables_not_a_list_of_tokens():
    # one node with 11 binary parents: 2,048 explicit rows, about 80 KB of text
    parents = [f"p{j}" for j in range(11)]
    lines = ["network t { } // rows below"]
    lines += [f"variable {v} {{ type discrete [ 2 ] {{ no, yes }}; }}" for v in [*parents, "c"]]
    lines += [f"probability ( {p} ) {{ table 0.5, 0.5; }}" for p in parents]
    lines.append(f"probability ( c | {', '.join(parents)} ) {{")
    rng = np.random.default_rng(0)
    for k in range(2**11):
        combo = ", ".join("yes" if (k >> j) & 1 else "no" for j in range(11))
        x = round(float(rng.random()), 6)
        lines.append(f"  ({combo}) {x!r}, {1 - x!r}; /* row {k} */")
    lines.append("}")
    text = "\n".join(lines) + "\n"
    tracemalloc.start()
    try:
        net = parse_bif(text).network
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert net.cpts["c"].shape == (2,) * 12
    assert peak < 3 * len(text), (peak, len(text))  # the token list alone was ~57x


def test_comments_inside_and_around_properties():
    text = GOOD.replace("network x { }", "network x { property a = 1 /* ; */ 2 ; property b = 3 ; // c ;\n}")
    assert dict(parse_bif(text).properties) == {"a": "1   2", "b": "3"}
    assert parse_bif("// first\n" + GOOD.replace("variable a", "variable a/b")
                     .replace("( a )", "( a/b )").replace("| a )", "| a/b )")).network.schema.names[0] == "a/b"


def test_a_duplicated_property_is_refused_with_its_line():
    text = GOOD.replace("network x { }", "network x {\n property n = 1 ;\n property n = 2 ;\n}")
    with pytest.raises(DataFormatError, match="property 'n' is given twice") as info:
        parse_bif(text, "d.bif")
    assert info.value.line == 3
    kinds = GOOD.replace("property kind = word ;", "property kind = word ; property kind = affordance ;")
    with pytest.raises(DataFormatError, match="property 'kind' is given twice"):
        parse_bif(kinds)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("langboot_n_examples = ", "langboot_n_examples = -1270 ; property x = ", "langboot_n_examples: must be a "
         "non-negative integer; got '-1270'"),
        ("langboot_word_confidences = False", "langboot_word_confidences = maybe", "langboot_word_confidences: must"),
        ("langboot_non_stochastic = Action", "langboot_non_stochastic = Action Nowhere", "'Nowhere', which is not a "
         "node"),
        ("langboot_non_stochastic = Action", "langboot_non_stochastic = rolls", "'rolls', which is not a "
         "parentless affordance node"),
        ("langboot_max_fan_in = 10", "langboot_max_fan_in = " + "7" * 900, "must be a non-negative integer"),
    ],
)
def test_langboot_properties_are_checked(tmp_path, old, new, match):
    text = zero_row_model().to_bif()
    assert old in text
    path = tmp_path / "p.bif"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(DataFormatError, match=match) as info:
        WordAffordanceModel.from_bif(path)
    assert info.value.path == path and len(str(info.value)) < 400
    # what from_bif accepts, save writes and load reads
    path.write_text(text)
    model = WordAffordanceModel.from_bif(path)
    model.save(tmp_path / "p.json")
    assert WordAffordanceModel.load(tmp_path / "p.json").n_examples_ == model.n_examples_
