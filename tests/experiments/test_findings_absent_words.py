"""Findings about words a custom vocabulary lacks are "not applicable", not an error at the
end of ``report``."""

from __future__ import annotations

from langboot.experiments import paper as P
from langboot.experiments.paper import beside_paper


def without(parents: dict, *words: str) -> dict:
    return {n: tuple(p for p in ps if p not in words) for n, ps in parents.items() if n not in words}


def test_findings_about_absent_words_are_not_applicable(models, corpus, capsys):
    full = {name: {n: m.structure_.parents_of(n) for n in m.schema_.names} for name, m in models.items()}
    sets = {name: corpus.get(name) for name in models}  # the data findings name no absent word
    before = P.compare_structure(full, sets)
    assert all(f.applicable for f in before)
    parents = {name: without(p, "falling") for name, p in full.items()}
    after = P.compare_structure(parents, sets)
    na = [f for f in after if not f.applicable]
    named = {f.id for f in P.load_paper().structure if "falling" in f.words}
    assert named and {f.id for f in na} == named
    for f in na:
        assert not f.holds and f.held == () and "no node 'falling'" in f.note
    # every other finding is compared as before
    rest = {(f.id, f.data): f.holds for f in after if f.applicable}
    assert rest == {(f.id, f.data): f.holds for f in before if f.id not in named}
    comparison = beside_paper(findings=after)
    assert comparison.n_compared == len(after) - len(na) and comparison.n_agree == sum(rest.values())

    from langboot.cli._common import print_paper

    print_paper(comparison)
    out = capsys.readouterr().out
    assert "not applicable: this network has no node 'falling'" in out

    from langboot.report.writer import _ENV

    html = _ENV.get_template("_paper.html.j2").render(c=comparison, diff=lambda *a: "")
    assert html.count("<b>not applicable</b>") == len(na)
    assert f"{comparison.n_agree} of {comparison.n_compared} agree" in html
