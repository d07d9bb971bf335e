"""Judgement rows that would change every score without a word: a judged node
none of whose values has a majority, and an instruction given twice."""

from __future__ import annotations

import pytest

from langboot.data import read_corpus, read_instructions
from langboot.data.io import INSTRUCTIONS
from langboot.errors import DataFormatError


@pytest.fixture
def judgements(shared_data, tmp_path):
    """The authors' header and rows (read at run time), and a writer of edited copies."""
    lines = (shared_data / INSTRUCTIONS).read_text().splitlines()
    schema = read_corpus(shared_data).schema

    def write(rows: list[str]):
        p = tmp_path / "instructions_judgement.txt"
        p.write_text("\n".join(rows) + "\n")
        return p

    return lines, schema, write


def test_the_authors_file_reads(judgements, shared_data):
    lines, schema, _ = judgements
    assert len(read_instructions(shared_data / INSTRUCTIONS, schema)) == len(lines) - 1


def test_a_node_without_a_majority_is_refused_with_its_line(judgements):
    lines, schema, write = judgements
    header = lines[0].split("\t")
    colors = [j for j, name in enumerate(header) if name in schema["Color"].values]
    row = lines[3].split("\t")
    for j in colors:
        row[j] = "0"  # no judge found any colour compatible
    path = write([*lines[:3], "\t".join(row), *lines[4:]])
    with pytest.raises(DataFormatError, match=r"no value of Color has a majority of the 5 judges") as info:
        read_instructions(path, schema)
    assert info.value.path == path and info.value.line == 4 and info.value.column == colors[0] + 1
    for j in colors:
        row[j] = "2"  # votes, but none over half of the judges
    with pytest.raises(DataFormatError, match="no value of Color has a majority"):
        read_instructions(write([*lines[:3], "\t".join(row), *lines[4:]]), schema)


@pytest.mark.parametrize("spelling", [str, str.upper, lambda t: "  " + t.replace(" ", "   ")])
def test_a_duplicated_instruction_is_refused_with_both_lines(judgements, spelling):
    lines, schema, write = judgements
    text, *votes = lines[2].split("\t")
    path = write([*lines, "\t".join([spelling(text), *votes])])
    with pytest.raises(DataFormatError, match=r"repeats line 3: it would count twice") as info:
        read_instructions(path, schema)
    assert info.value.line == len(lines) + 1
