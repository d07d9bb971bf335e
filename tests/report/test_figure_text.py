"""Words are data, not matplotlib markup: a word with ``$`` signs is drawn as written."""

from __future__ import annotations

from langboot.report.figures import word_histogram


def test_dollar_signs_in_words_draw(tmp_path):
    paths = word_histogram({"$x": 3, "a$b$": 1, "plain": 2}, tmp_path / "h", formats=("svg",))
    # Before the fix, matplotlib's math parser raised a ValueError on "a$b$".
    assert paths["svg"].read_text().startswith("<?xml")
