"""docs/tutorial.md runs: every ``pycon`` block, in order, as one doctest session.

The tutorial shows real output (seeded simulation, learning, answers); a change that
alters what a reader would see fails here, so the page cannot drift from the code.
"""

from __future__ import annotations

import doctest
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
FENCE = re.compile(r"^```pycon\n(.*?)^```$", re.S | re.M)


def session(path: Path) -> str:
    """The ``pycon`` blocks of a Markdown page, joined into one doctest text."""
    blocks = FENCE.findall(path.read_text(encoding="utf-8"))
    return "\n".join(blocks)


def test_the_tutorial_has_examples_for_every_step():
    text = TUTORIAL.read_text(encoding="utf-8")
    steps = re.findall(r"^## \d\. (.+)$", text, re.M)
    assert steps == ["Simulate a world", "Describe it", "Learn word meanings", "Evaluate it",
                     "Follow an instruction", "Rescore a recognizer's hypotheses", "Save and load"]
    assert len(FENCE.findall(text)) >= len(steps)
    # every block is a pycon block, so none escapes the run below
    assert text.count("```pycon") * 2 == text.count("```")


def test_the_tutorial_runs_and_prints_what_it_shows(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the tutorial saves model.json in the working folder
    test = doctest.DocTestParser().get_doctest(session(TUTORIAL), {}, "docs/tutorial.md", str(TUTORIAL), 0)
    assert len(test.examples) > 30
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    failures = []
    runner.run(test, out=failures.append)
    assert runner.failures == 0, "".join(failures)
    assert (tmp_path / "model.json").is_file()
