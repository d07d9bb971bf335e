"""BIF export with constraint nodes, and BIF import (langboot.bn.bif).

The oracle side (pgmpy's check_model and exact inference, pyAgrum) is in
``test_oracles.py``; here: our own round trip, files written by pyAgrum, and clear
errors (file and line) for malformed files.
"""

from __future__ import annotations

import numpy as np
import pytest

from langboot.bn import Prior, Structure, WordAffordanceModel
from langboot.bn.bif import bif_evidence, constraint_nodes, parse_bif, read_bif, to_bif
from langboot.data import Dataset
from langboot.errors import DataFormatError, NotFittedError
from tests.helpers import tiny_dataset


def zero_row_model(**params) -> WordAffordanceModel:
    """'rolls' depends on ObjVel, learned on slow objects only: ObjVel=fast is unseen."""
    ds = tiny_dataset(n=2000)
    slow = ds.subset(np.nonzero(ds.column("ObjVel") == 0)[0])
    structure = WordAffordanceModel(non_stochastic=("Action",)).fit(ds).structure_
    assert structure.parents_of("rolls") == ("ObjVel",)
    return WordAffordanceModel(non_stochastic=("Action",), **params).fit_parameters(slow, structure)


def test_zero_rows_become_constraint_nodes():
    m = zero_row_model()
    text = m.to_bif()
    zero = {n for n in m.structure_.nodes if (m.network_.cpts[n].sum(axis=-1) == 0).any()}
    assert zero  # the test needs unseen configurations
    assert constraint_nodes(m) == {f"seen_{n}": n for n in zero}
    assert m.bif_evidence() == bif_evidence(m.network_) == {f"seen_{n}": "seen" for n in zero}
    assert "variable seen_rolls {" in text and "property constrains = rolls ;" in text
    assert "probability ( seen_rolls | ObjVel ) {\n  (slow) 1.0, 0.0;\n  (fast) 0.0, 1.0;\n}" in text
    assert "  (fast) 0.5, 0.5;" in text  # the unseen row of rolls, written uniform
    assert "//   seen_" in text and "property langboot_evidence = seen_" in text  # the evidence, documented
    # a smoothed model has no unseen configurations: no constraint node
    smooth = zero_row_model(word_prior=Prior.dirichlet(1.0))
    assert constraint_nodes(smooth) == {} and "seen_" not in smooth.to_bif().split("network")[1]
    with pytest.raises(NotFittedError):
        WordAffordanceModel().to_bif()


@pytest.mark.parametrize("smooth", [False, True])
def test_own_round_trip_is_exact(tmp_path, smooth):
    m = zero_row_model(word_prior=Prior.dirichlet(0.5) if smooth else "ml", max_fan_in=3)
    path = tmp_path / "m.bif"
    m.write_bif(path)
    back = WordAffordanceModel.from_bif(path)
    assert back.schema_ == m.schema_ and back.structure_ == m.structure_
    for n in m.structure_.nodes:
        np.testing.assert_array_equal(back.network_.cpts[n], m.network_.cpts[n], err_msg=n)
    assert back.settings_ == m.settings_ and back.n_examples_ == m.n_examples_
    assert back.trained_on_confidences_ is False
    for words in ("rolls", "grasps the", ""):
        a, b = m.posterior(["Action", "ObjVel"], words=words), back.posterior(["Action", "ObjVel"], words=words)
        np.testing.assert_array_equal(a.probabilities, b.probabilities)
        np.testing.assert_array_equal(a.evidence_probability, b.evidence_probability)
    # and the re-export is the same text
    assert back.to_bif() == m.to_bif()


@pytest.mark.shared
def test_round_trip_of_the_default_model(labeled_model, tmp_path):
    labeled_model.write_bif(tmp_path / "lab.bif")
    back = WordAffordanceModel.from_bif(tmp_path / "lab.bif")
    assert back.to_dict() == labeled_model.to_dict() | {"langboot_version": back.to_dict()["langboot_version"]}
    assert len(labeled_model.bif_evidence()) > 0


def test_a_network_without_model_settings_reads_with_defaults(tmp_path):
    m = zero_row_model()
    (tmp_path / "n.bif").write_text(to_bif(m.network_))  # a BayesNet: no langboot_* settings
    back = WordAffordanceModel.from_bif(tmp_path / "n.bif")
    assert back.n_examples_ == 0 and dict(back.settings_) == dict(WordAffordanceModel()._validated_params())
    np.testing.assert_array_equal(back.network_.cpts["rolls"], m.network_.cpts["rolls"])


def test_reads_a_file_written_by_pyagrum(tmp_path):
    gum = pytest.importorskip("pyagrum")
    m = zero_row_model()
    m.write_bif(tmp_path / "ours.bif")
    bn = gum.loadBN(str(tmp_path / "ours.bif"))
    gum.saveBN(bn, str(tmp_path / "theirs.bif"))  # pyAgrum's layout: no commas, quoted name, no kinds
    text = (tmp_path / "theirs.bif").read_text()
    assert "aGrUM" in text and "property kind" not in text
    doc = read_bif(tmp_path / "theirs.bif")
    net = doc.network
    # no kind properties: words are recognised by their values, the constraint node by its shape
    assert net.schema == m.schema_ and net.structure == m.structure_
    for n in m.structure_.nodes:
        want = m.network_.cpts[n]
        np.testing.assert_array_equal(net.cpts[n] == 0, want == 0, err_msg=n)  # the zero row is back
        np.testing.assert_allclose(net.cpts[n], want, rtol=2e-7, atol=0, err_msg=n)  # pyAgrum's single precision
        np.testing.assert_allclose(net.cpts[n].sum(axis=-1)[want.sum(axis=-1) > 0], 1.0, rtol=0, atol=1e-12)


def test_default_rows_and_comments():
    text = """/* a network */
network "x" { }
variable a { type discrete [ 2 ] { p, q }; }
variable b {
  type discrete [ 3 ] { r, s, t };   // three values
}
probability ( a ) { table 0.25 0.75 ; }
probability ( b | a ) {
  default 0.2, 0.3, 0.5;
  (q) 1, 0, 0;
}
"""
    net = parse_bif(text).network
    np.testing.assert_array_equal(net.cpts["b"], [[0.2, 0.3, 0.5], [1.0, 0.0, 0.0]])
    assert net.structure == Structure((("a", ()), ("b", ("a",))))


GOOD = """network x { }
variable a { type discrete [ 2 ] { p, q }; }
variable b { type discrete [ 2 ] { absent, b }; property kind = word ; }
probability ( a ) { table 0.25, 0.75; }
probability ( b | a ) {
  (p) 0.5, 0.5;
  (q) 0.1, 0.9;
}
"""


@pytest.mark.parametrize(
    ("old", "new", "line", "match"),
    [
        ("(q) 0.1, 0.9;", "(q) 0.1, 0.8;", 5, r"a row of 'b' \(q\) sums to 0.9, not 1"),
        ("(q) 0.1, 0.9;", "(r) 0.1, 0.9;", 7, r"unknown value 'r' of parent 'a' \(known: p, q\)"),
        ("(q) 0.1, 0.9;", "(q) 0.1, zero;", 7, "expected a probability, got 'zero'"),
        ("(q) 0.1, 0.9;", "(q) 0.1, 1.9;", 7, r"probabilities must lie in \[0, 1\]; got 1.9"),
        ("(q) 0.1, 0.9;", "(q) 0.1;", 7, "a row of 'b' has 1 probabilities, expected 2"),
        ("(q) 0.1, 0.9;", "", 5, r"the probability block of 'b' has no row for \(q\) and no default"),
        ("(p) 0.5, 0.5;", "(p) 0.5, 0.5", 7, "expected a probability, got '\\('"),
        ("[ 2 ] { p, q }", "[ 3 ] { p, q }", 2, r"variable 'a' declares \[3\] values but lists 2"),
        ("probability ( b | a )", "probability ( b | c )", 5, "probability of an undeclared variable 'c'"),
        ("probability ( a ) { table 0.25, 0.75; }\n", "", 2, "variable 'a' has no probability block"),
        ("{ absent, b }", "{ no, yes }", 3, r"word variable 'b' must have the values \{ absent, b \}"),
        ("kind = word", "kind = noun", 3, "variable 'b' has unknown kind 'noun'"),
        ("table 0.25, 0.75;", "(p) 0.25, 0.75;", 4, "too many parent values for 'a'"),
        ("network x { }\n", "", 1, "no network block"),
        ("network x", 'network "x', 1, "unterminated quoted name"),
        ("  (q) 0.1, 0.9;\n}\n", "  (q) 0.1, 0.9;\n", 7, "unexpected end of file"),
    ],
)
def test_malformed_files_name_the_file_and_line(tmp_path, old, new, line, match):
    assert old in GOOD
    path = tmp_path / "bad.bif"
    path.write_text(GOOD.replace(old, new))
    with pytest.raises(DataFormatError, match=match) as info:
        read_bif(path)
    assert info.value.path == path and info.value.line == line, str(info.value)
    assert str(info.value).startswith(f"{path}, line {line}: BIF: ")


def test_other_bad_files(tmp_path):
    parse_bif(GOOD)  # the base file is fine
    with pytest.raises(DataFormatError, match="BIF file not found"):
        read_bif(tmp_path / "missing.bif")
    cyclic = GOOD.replace("probability ( a ) { table 0.25, 0.75; }",
                          "probability ( a | b ) { (absent) 1, 0; (b) 0, 1; }")
    with pytest.raises(DataFormatError, match="directed cycle"):
        parse_bif(cyclic, "c.bif")
    m = zero_row_model()
    fuzzy = m.to_bif().replace("  (fast) 0.0, 1.0;\n}", "  (fast) 0.5, 0.5;\n}")
    assert fuzzy != m.to_bif()
    with pytest.raises(DataFormatError, match="constraint node 'seen_rolls' must be deterministic"):
        parse_bif(fuzzy, "f.bif")


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("langboot_structure_score = bic", "langboot_structure_score = best",
         "invalid langboot property langboot_structure_score: the parameter structure_score of WordAffordanceModel "
         "must be one of 'bic', 'bdeu', 'k2'; got 'best' instead"),
        ("langboot_structure_score = bic", "langboot_score = best",  # the property's name before version 2
         "invalid langboot property langboot_score: the parameter structure_score of WordAffordanceModel"),
        ("langboot_max_fan_in = 10", "langboot_max_fan_in = ten",
         r"langboot_max_fan_in: the parameter max_fan_in of WordAffordanceModel must be an int in the range "
         r"\[0, inf\); got 'ten' instead"),
        ("langboot_max_fan_in = 10", "langboot_max_fan_in = -2", "max_fan_in .* got -2 instead"),
        ("langboot_ess = 1.0", "langboot_ess = 0", r"langboot_ess: .* real number in the range \(0, inf\); got 0.0"),
        ("langboot_with_affordances = True", "langboot_with_affordances = yes",
         "langboot_with_affordances: the parameter with_affordances of WordAffordanceModel must be a bool; got 'yes'"),
        ("langboot_word_prior = ml", "langboot_word_prior = flat", "langboot_word_prior: .*got 'flat' instead"),
        ("langboot_n_examples = 1059", "langboot_n_examples = -1",
         "langboot_n_examples: must be a non-negative integer"),
    ],
)
def test_invalid_langboot_properties_name_the_file_and_property(tmp_path, old, new, match):
    text = zero_row_model().to_bif()
    assert old in text
    path = tmp_path / "s.bif"
    path.write_text(text.replace(old, new))
    with pytest.raises(DataFormatError, match=match) as info:
        WordAffordanceModel.from_bif(path)
    assert str(info.value).startswith(f"{path}: BIF: invalid langboot property langboot_")


def test_the_old_name_of_the_structure_score_property_is_read(tmp_path):
    m = zero_row_model(structure_score="k2")
    text = m.to_bif()
    assert "langboot_structure_score = k2" in text and "langboot_score" not in text
    (tmp_path / "old.bif").write_text(text.replace("langboot_structure_score = k2", "langboot_score = k2"))
    back = WordAffordanceModel.from_bif(tmp_path / "old.bif")
    assert back.settings_ == m.settings_ and back.structure_score == "k2"


def test_names_that_clash_as_identifiers_are_refused():
    from langboot.data import Schema, Variable

    schema = Schema((Variable("a-b", "affordance", ("x", "y")), Variable("a_b", "affordance", ("x", "y"))))
    m = WordAffordanceModel(non_stochastic=()).fit_parameters(
        Dataset(schema, np.array([[0, 1], [1, 0]])), Structure.empty(schema.names)
    )
    with pytest.raises(ValueError, match="two nodes are written as the same BIF identifier 'a_b'"):
        m.to_bif()
