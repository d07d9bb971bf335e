"""Reading and writing the authors' layout; errors name file, line and column."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from langboot.data import (
    Corpus,
    Dataset,
    Schema,
    read_bag_dataset,
    read_corpus,
    read_instructions,
    read_schema,
    write_bag_dataset,
    write_corpus,
    write_schema,
)
from langboot.errors import DataFormatError, UnknownValueError
from tests.helpers import tiny_dataset, tiny_schema


def write(p: Path, text: str) -> Path:
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text, encoding="utf-8")
    return p


@pytest.fixture
def schema_file(tmp_path):
    write_schema(tiny_schema(), tmp_path / "net.txt")
    return tmp_path / "net.txt"


def test_schema_round_trip_and_kinds(schema_file):
    s = read_schema(schema_file)
    assert s == tiny_schema()
    assert s.affordance_names == ("Action", "ObjVel")
    assert s.word_names == ("grasps", "rolls", "the")
    assert s["grasps"].values == ("-", "grasps")


def test_dataset_round_trip(tmp_path):
    ds = tiny_dataset()
    write_bag_dataset(ds, tmp_path / "x_lab_aff_bag.txt")
    back = read_bag_dataset(tmp_path / "x_lab_aff_bag.txt", ds.schema)
    assert back == ds
    first = (tmp_path / "x_lab_aff_bag.txt").read_text().splitlines()[0]
    assert first.split("\t") == list(ds.schema.names)


def test_corpus_round_trip(tmp_path):
    ds = tiny_dataset()
    write_corpus(Corpus(tmp_path, ds.schema, {"sim_lab": ds, "sim_asr": ds.subset(range(10))}), tmp_path / "c")
    c = read_corpus(tmp_path / "c")
    assert c.labeled == ds
    assert c.recognized == ds.subset(range(10))
    assert c.labeled_name == "sim_lab" and c.recognized_name == "sim_asr"


HEADER = "Action\tObjVel\tgrasps\trolls\tthe\n"


@pytest.mark.parametrize(
    ("body", "line", "column", "message"),
    [
        ("grasp\tslow\tgrasps\t-\n", 2, 5, "truncated row"),
        ("grasp\tslow\tgrasps\t-\tthe\tx\n", 2, 6, "too many columns"),
        ("grasp\tslow\tgrasps\t-\tthe\nkick\tslow\t-\t-\tthe\n", 3, 1, "unknown value 'kick'"),
        (
            "grasp\tslow\tgrasps\trolls\tthe\ntap\tslow\t-\tgrasps\tthe\n",
            3,
            4,
            "unknown value 'grasps' of node 'rolls'",
        ),
    ],
)
def test_bag_errors_name_file_line_column(tmp_path, body, line, column, message):
    p = write(tmp_path / "bad_aff_bag.txt", HEADER + body)
    with pytest.raises(DataFormatError, match=message) as info:
        read_bag_dataset(p, tiny_schema())
    err = info.value
    assert (err.path, err.line, err.column) == (p, line, column)
    assert f"{p}, line {line}, column {column}" in str(err)


def test_header_disagreeing_with_schema(tmp_path):
    p = write(tmp_path / "h_aff_bag.txt", "Action\tObjVel\trolls\tgrasps\tthe\n")
    with pytest.raises(DataFormatError, match=r"line 1, column 3: header names 'rolls' where the schema has 'grasps'"):
        read_bag_dataset(p, tiny_schema())
    p = write(tmp_path / "h2_aff_bag.txt", "Action\tObjVel\n")
    with pytest.raises(DataFormatError, match="header has 2 columns, the schema needs 5"):
        read_bag_dataset(p, tiny_schema())


def test_empty_and_missing_files(tmp_path):
    p = write(tmp_path / "e_aff_bag.txt", "\n\n")
    with pytest.raises(DataFormatError, match="file is empty"):
        read_bag_dataset(p, tiny_schema())
    with pytest.raises(DataFormatError, match="file not found"):
        read_schema(tmp_path / "nope.txt")
    (tmp_path / "bin.txt").write_bytes(b"Action\t\xff\xfe\n")
    with pytest.raises(DataFormatError, match="line 1: not UTF-8"):
        read_schema(tmp_path / "bin.txt")


def test_schema_errors(tmp_path):
    with pytest.raises(DataFormatError, match="line 2, column 1: node 'A' is defined twice"):
        read_schema(write(tmp_path / "a.txt", "A\tx\ty\nA\tx\ty\n"))
    with pytest.raises(DataFormatError, match="line 1, column 2: node 'A' needs at least 2 values"):
        read_schema(write(tmp_path / "b.txt", "A\tx\n"))
    with pytest.raises(DataFormatError, match="follows word nodes"):
        read_schema(write(tmp_path / "c.txt", "the\t-\tthe\nA\tx\ty\n"))


def test_instructions(tmp_path):
    p = write(tmp_path / "i.txt", "Instruction\tgrasp\ttap\tslow\tfast\nrolls\t1\t5\t0\t3\nthe\t3\t3\t3\t3\n")
    ins = read_instructions(p, tiny_schema())
    assert ins.texts == ("rolls", "the")
    assert ins.columns == (("Action", "grasp"), ("Action", "tap"), ("ObjVel", "slow"), ("ObjVel", "fast"))
    masks = ins.compatible_masks(tiny_schema(), ("Action", "ObjVel"))
    np.testing.assert_array_equal(masks[0], [[False, False], [False, True]])
    assert masks[1].all()
    bad = write(tmp_path / "j.txt", "Instruction\tgrasp\tkick\nx\t1\t2\n")
    with pytest.raises(DataFormatError, match="line 1, column 3: column 'kick'"):
        read_instructions(bad, tiny_schema())
    bad = write(tmp_path / "k.txt", "Instruction\tgrasp\ttap\nx\t1\t9\n")
    with pytest.raises(DataFormatError, match="line 2, column 3: vote count 9 is outside 0..5"):
        read_instructions(bad, tiny_schema())


def test_unknown_value_suggests_close_match():
    with pytest.raises(UnknownValueError, match="did you mean 'grasp'"):
        tiny_schema()["Action"].encode("grap")
    with pytest.raises(UnknownValueError, match="unknown node 'Actoin'.*did you mean 'Action'"):
        tiny_schema().index("Actoin")


def test_dataset_validates_indices():
    with pytest.raises(ValueError, match="value index 2 of node 'Action'"):
        Dataset(tiny_schema(), np.array([[2, 0, 0, 0, 1]]))
    ds = tiny_dataset()
    with pytest.raises(ValueError):
        ds.data[0, 0] = 1  # read-only


def test_authors_corpus(corpus):
    assert len(corpus.labeled) == len(corpus.recognized) == 1270
    assert corpus.schema == Schema.paper()
    assert len(corpus.instructions) == 53
    assert len(corpus.experiments.ids) == 254
    # Labeled rows are description-major: row i belongs to experiment i mod 254 (METHOD §2).
    aff = corpus.labeled.columns(corpus.schema.affordance_names)
    np.testing.assert_array_equal(aff, np.tile(corpus.experiments.dataset.data, (5, 1)))


def test_write_is_atomic(tmp_path, monkeypatch):
    ds = tiny_dataset()
    target = tmp_path / "keep_aff_bag.txt"
    write_bag_dataset(ds, target)
    before = target.read_bytes()

    class Boom(Exception):
        pass

    def broken_records(self):
        raise Boom

    monkeypatch.setattr(Dataset, "records", broken_records)
    with pytest.raises(Boom):
        write_bag_dataset(ds, target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["keep_aff_bag.txt"]
