"""Word nodes must be words an instruction can say (a node no tokenized instruction
matches is never evidence): refused with file and line otherwise."""

from __future__ import annotations

import unicodedata

import pytest

from langboot.data import read_schema
from langboot.data.vocabulary import tokenize, word_name_problem
from langboot.errors import DataFormatError

HEAD = "Action\tgrasp\ttap\ttouch\nColor\tgreen1\tyellow\nShape\tcircle\tbox\nSize\tsmall\tbig\n"


def _schema(tmp_path, word: str):
    path = tmp_path / "networkDefinition.txt"
    path.write_text(HEAD + f"taps\t-\ttaps\n{word}\t-\t{word}\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("word", "heard"),
    [("Ball", "'ball'"), ("BALL", "'ball'"), (unicodedata.normalize("NFD", "bäll"), "'bäll'"), ("Straße", "'strasse'"),
     ("pick up", "['pick', 'up']"), ("rock-n-roll", "['rock', 'n', 'roll']")],
)
def test_unhearable_word_nodes_are_refused_with_file_and_line(tmp_path, word, heard):
    path = _schema(tmp_path, word)
    with pytest.raises(DataFormatError) as info:
        read_schema(path)
    msg = str(info.value)
    assert str(path) in msg and "line 6" in msg and "can never be heard" in msg and heard in msg


@pytest.mark.parametrize("word", ["ball", "bäll", "東京", "don't"])
def test_hearable_word_nodes_are_read(tmp_path, word):
    schema = read_schema(_schema(tmp_path, word))
    assert schema.word_names == ("taps", word) and tokenize(word.upper()) == [word]


def test_affordance_values_may_keep_their_case(tmp_path):
    """Only word nodes are heard: affordance nodes and values are names, not words."""
    path = tmp_path / "networkDefinition.txt"
    path.write_text(HEAD + "Contact\tShort\tLong\nball\t-\tball\n", encoding="utf-8")
    assert read_schema(path).affordance_names[-1] == "Contact"
    assert word_name_problem("Contact") is not None  # would be refused as a word


def test_bif_word_variables_are_checked(tmp_path):
    from langboot.bn import WordAffordanceModel
    from langboot.bn.bif import read_bif, write_bif
    from langboot.data import Schema
    from langboot.data.dataset import Dataset

    schema = Schema.paper(("Ball", "taps"))
    rows = [({"Action": "tap", "Color": "yellow", "Shape": "circle", "Size": "small", "ObjVel": "fast",
              "ObjHandVel": "fast", "HandVel": "fast", "Contact": "short"}, ["Ball", "taps"])] * 3
    m = WordAffordanceModel().fit(Dataset.from_experiences(schema, [r for r, _ in rows], [w for _, w in rows]))
    path = tmp_path / "m.bif"
    write_bif(m, path)
    with pytest.raises(DataFormatError, match=r"line \d+.*word node 'Ball' can never be heard"):
        read_bif(path)
