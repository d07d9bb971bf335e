"""Readers meet careless and hostile files with clear errors, and never score silently wrong."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from langboot.data import read_corpus
from langboot.data.io import read_bag_dataset, read_instructions, read_schema, write_corpus
from langboot.data.schema import Schema
from langboot.errors import DataFormatError, LimitExceededError
from langboot.evaluation.accuracy import evaluate
from langboot.experiments.conditions import paper_conditions
from tests.helpers import tiny_dataset, tiny_schema

JUDGED = "grasp\ttap\ttouch\tgreen1\tgreen2\tyellow\tblue\tcircle\tbox\tsmall\tmedium\tbig"


def paper_corpus(tmp_path, n=60):
    """A small corpus in the authors' layout, written by langboot itself."""
    from langboot.data import Corpus, Dataset
    from langboot.language.describer import describe_experiments
    from langboot.world import make_instructions, simulate

    schema = Schema.paper()
    sim = simulate(n, seed=np.random.default_rng(0))
    desc = describe_experiments(sim.records, 2, seed=np.random.default_rng(1))
    ds = desc.dataset(schema)
    assert isinstance(ds, Dataset)
    root = tmp_path / "bn"
    write_corpus(Corpus(root, schema, {"sent-lab": ds}, sim.experiments(schema), make_instructions()), root)
    return root


def test_a_byte_order_mark_is_accepted_everywhere(tmp_path):
    root = paper_corpus(tmp_path)
    for rel in ("config/networkDefinition.txt", "data/sent-lab_aff_bag.txt", "config/affdata.txt",
                "data/instructions_judgement.txt"):
        p = root / rel
        p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())
    c = read_corpus(root)
    assert c.schema.names[0] == "Action" and len(c.labeled) == 120 and c.instructions is not None


def test_fifos_and_dev_zero_in_data_are_not_read_unless_used(tmp_path):
    root = paper_corpus(tmp_path)
    os.mkfifo(root / "data" / "pipe_aff_bag.txt")
    (root / "data" / "zero_aff_bag.txt").symlink_to("/dev/zero")
    t0 = time.perf_counter()
    c = read_corpus(root)  # would hang on the FIFO, or exhaust memory on /dev/zero
    assert len(c.get("sent-lab")) == 120
    assert time.perf_counter() - t0 < 30  # generous: the point is "does not hang"
    with pytest.raises(DataFormatError, match="pipe_aff_bag.txt: expected a file \\(a regular file\\), found a FIFO"):
        c.get("pipe")
    with pytest.raises(DataFormatError, match="zero_aff_bag.txt: expected a file \\(a regular file\\), found a device"):
        c.get("zero")


def test_a_stray_bag_file_never_silently_becomes_the_recognized_set(tmp_path):
    root = paper_corpus(tmp_path)
    good = root / "data" / "sent-lab_aff_bag.txt"
    (root / "data" / "asr_aff_bag.txt").write_bytes(good.read_bytes())
    (root / "data" / "copy_aff_bag.txt").write_bytes(good.read_bytes())
    c = read_corpus(root)
    with pytest.raises(DataFormatError, match="2 bag files could be the recognized descriptions "
                                              r"\(asr_aff_bag.txt, copy_aff_bag.txt\)"):
        _ = c.recognized
    with pytest.raises(DataFormatError, match="langboot will not guess"):
        paper_conditions(c)
    (root / "data" / "copy_aff_bag.txt").unlink()
    sources = read_corpus(root).sources()
    assert sources["recognized"].endswith("asr_aff_bag.txt") and sources["labeled"].endswith("sent-lab_aff_bag.txt")
    assert paper_conditions(read_corpus(root)).sources == sources  # every result says where it came from


def test_extra_sets_cannot_replace_the_real_columns(corpus):
    with pytest.raises(ValueError, match="would replace the corpus's own labeled descriptions"):
        paper_conditions(corpus, extra={"labeled": corpus.recognized})


@pytest.fixture(scope="module")
def judged(shared_data):
    """The authors' instructions, rewritten (as text) with changed headers."""
    text = (shared_data / "data" / "instructions_judgement.txt").read_text(encoding="utf-8")
    header, _, body = text.partition("\n")
    return header, body


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda h: h.replace("\tbig", "\tsmall"), "column 'small' repeats Size=small \\(first in column 11\\)"),
        (lambda h: h.replace("\ttouch", "\tball"), "column 'ball' is a word node"),
        (lambda h: h.replace("\ttouch", "\tslow"), "no column for Action=touch, ObjVel=medium, ObjVel=fast"),
        (lambda h: h.replace("\ttouch", "\tthe.the"), "'the' is a word node"),
        (lambda h: h.replace("\ttouch", "\tColor.touch"), "'touch' is not a value of 'Color'"),
    ],
)
def test_judged_columns_that_would_change_every_score_are_errors(tmp_path, corpus, judged, change, match):
    header, body = judged
    p = tmp_path / "instructions_judgement.txt"
    p.write_text(change(header) + "\n" + body, encoding="utf-8")
    with pytest.raises(DataFormatError, match="line 1(, column \\d+)?: .*" + match):
        read_instructions(p, corpus.schema)


def test_a_missing_judged_column_is_an_error(tmp_path, corpus, judged):
    header, body = judged
    cols = header.split("\t")
    k = cols.index("tap")
    rows = ["\t".join(c for j, c in enumerate(r.split("\t")) if j != k) for r in body.splitlines()]
    p = tmp_path / "i.txt"
    p.write_text("\t".join(c for j, c in enumerate(cols) if j != k) + "\n" + "\n".join(rows) + "\n")
    with pytest.raises(DataFormatError, match="line 1: no column for Action=tap"):
        read_instructions(p, corpus.schema)


def test_the_authors_judgements_still_score_090(corpus, labeled_model):
    # The checks above change nothing for valid files: the paper's soft accuracy stays.
    assert round(evaluate(labeled_model, corpus.instructions).soft, 4) == 0.9009


def test_header_only_and_huge_votes(tmp_path, corpus):
    p = tmp_path / "i.txt"
    p.write_text("Instruction\t" + JUDGED + "\n")
    with pytest.raises(DataFormatError, match="i.txt: no instructions: the file holds only its header"):
        read_instructions(p, corpus.schema)
    p.write_text("Instruction\t" + JUDGED + "\nrolls\t" + "9" * 5000 + "\t0" * 11 + "\n")
    with pytest.raises(DataFormatError, match=r"line 2, column 2: vote count '9{40}'... \(5000 characters\)"):
        read_instructions(p, corpus.schema)


def test_schema_errors_name_the_file_and_line(tmp_path):
    p = tmp_path / "net.txt"
    p.write_text("Action\tgrasp\ttap\n\tsmall\tbig\n")
    with pytest.raises(DataFormatError, match="net.txt, line 2, column 1: empty node name"):
        read_schema(p)
    p.write_text("Acton\tgrasp\ttap\nColor\tgreen\tblue\n")
    with pytest.raises(DataFormatError, match="line 1, column 1: affordance node 'Acton': did you mean 'Action'"):
        read_schema(p)
    p.write_text("Action\t" + "\t".join(f"v{i}" for i in range(1001)) + "\n")
    with pytest.raises(LimitExceededError, match="node 'Action' has too many values: 1001 exceeds the limit "
                                                 "max_cardinality = 1000 .*LANGBOOT_MAX_CARDINALITY"):
        read_schema(p)
    # 8 nodes of 10 values: small file, 10^8 joint configurations.
    p.write_text("".join(f"N{k}\t" + "\t".join(f"v{i}" for i in range(10)) + "\n" for k in range(8)))
    with pytest.raises(LimitExceededError, match="joint size of the affordance nodes.*100000000 exceeds the "
                                                 "limit max_joint_size"):
        read_schema(p)


def test_a_bag_file_with_a_bom_and_short_messages(tmp_path):
    ds = tiny_dataset(n=5)
    p = tmp_path / "b_aff_bag.txt"
    lines = ["\t".join(ds.schema.names)] + ["\t".join(r) for r in ds.records()]
    p.write_bytes(b"\xef\xbb\xbf" + ("\n".join(lines) + "\n").encode())
    assert len(read_bag_dataset(p, tiny_schema())) == 5
    lines[2] = "x" * 500 + lines[2][lines[2].index("\t"):]
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataFormatError, match=r"line 3, column 1: unknown value 'x{40}'... \(500 characters\)"):
        read_bag_dataset(p, tiny_schema())
