"""Every section of the report shows the paper's figures beside ours (docs/paper.md)."""

from __future__ import annotations

import json
import re

from langboot.data.paper import load_paper

PAPER = load_paper()


def test_every_report_section_shows_the_paper(report_dir):
    from langboot.report.writer import SECTIONS

    page = (report_dir / "index.html").read_text(encoding="utf-8")
    bodies = dict(re.findall(r'<section id="([a-z0-9-]+)">(.*?)</section>', page, flags=re.S))
    # The iteration section is beyond the paper: its conclusions only suggest iterating,
    # they publish no figure to show beside ours. So is the refusal section: the paper
    # counts no refusals (its Table IV only marks inputs of probability 0, shown above).
    beyond_the_paper = {"iterate", "refusals"}
    for sid in SECTIONS:
        if sid in beyond_the_paper:
            continue
        assert '<div class="paper">' in bodies[sid], f"section {sid} has no paper block"
        assert PAPER.citation.doi in bodies[sid]
    accuracy = bodies["accuracy"]
    assert re.search(r"<th>labeled, without affordances, hard</th><td>0\.72</td><td>0\.71</td><td>\+0\.0070</td>"
                     r"<td>≠</td>", accuracy)
    assert "7 of 8 agree" in accuracy
    assert "42 of 42 agree" not in bodies["table4"] and "84 of 84 agree" in bodies["table4"]
    assert "5.361e-9" in bodies["statistics"] and "not significant" in bodies["statistics"]
    assert "holds</b>, labeled (robot just the he baltazar has)" in bodies["networks"]
    assert "differs</b>, recognized" in bodies["networks"]
    assert "relatively flat above 300" in bodies["staged"]
    report = json.loads((report_dir / "data" / "report.json").read_text(encoding="utf-8"))
    sections = report["paper"]["sections"]
    assert set(sections) == set(SECTIONS) - beyond_the_paper
    assert {f["key"] for f in sections["accuracy"]["figures"]} == {f"table6.{d}.{t}.{m}" for d, t, m in PAPER.table6}
