"""Two-way ANOVA and logistic deviance tests against textbook and hand-computed answers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from langboot.evaluation.statistics import analyse_scores, two_way_anova, two_way_deviance

# The "kidney" data of statsmodels' ANOVA documentation and test suite
# (statsmodels/stats/tests/test_anova.py): days of hospital stay by Duration (2 levels)
# x Weight (3 levels), 10 patients per cell.
KIDNEY_DAYS = """
0 2 1 3 0 2 0 5 6 8   2 4 7 12 15 4 3 1 5 20   15 10 8 5 25 16 7 30 3 27
0 1 1 0 4 2 7 4 0 3   5 3 2 0 1 1 3 6 7 9   10 8 12 3 7 15 4 9 6 1
"""


def kidney() -> pd.DataFrame:
    days = np.array(KIDNEY_DAYS.split(), dtype=float)
    duration = np.repeat([1, 2], 30)
    weight = np.tile(np.repeat([1, 2, 3], 10), 2)
    return pd.DataFrame({"logdays": np.log(days + 1), "duration": duration, "weight": weight})


def test_anova_reproduces_the_kidney_example():
    # Reference values: R's anova(lm(log(Days + 1) ~ factor(Duration) * factor(Weight))),
    # as quoted by statsmodels' test_anova.py (TestAnovaLM). Balanced: type I = type II.
    res = two_way_anova(kidney(), "logdays", "duration", "weight")
    assert [t.term for t in res.terms] == ["duration", "weight", "duration:weight"]
    assert [t.df for t in res.terms] == [1, 2, 2]
    assert res.residual_df == 54
    np.testing.assert_allclose([t.statistic for t in res.terms], [2.339693, 16.97129, 0.6356584], rtol=1e-5)
    assert res.residual == pytest.approx(28.9892, rel=1e-5)
    np.testing.assert_allclose([t.test for t in res.terms], [4.358293, 15.80674, 0.5920404], rtol=1e-5)
    np.testing.assert_allclose([t.p_value for t in res.terms], [0.0415617, 3.944502e-06, 0.5567479], rtol=1e-5)


def test_anova_hand_computed_2x2():
    # Cells (a, b): values; grand mean 5.
    #   (0,0): 1, 3   mean 2      (0,1): 5, 7   mean 6
    #   (1,0): 3, 5   mean 4      (1,1): 7, 9   mean 8
    # SS_A = 4 obs x ((3-5)^2 + (7-5)^2)... by hand: A means 4 and 6 -> SS_A = 8 * 1 = 8;
    # B means 3 and 7 -> SS_B = 8 * 4 = 32; interaction 0; within: each cell +-1 -> 8.
    frame = pd.DataFrame({
        "y": [1, 3, 5, 7, 3, 5, 7, 9],
        "a": [0, 0, 0, 0, 1, 1, 1, 1],
        "b": [0, 0, 1, 1, 0, 0, 1, 1],
    })
    res = two_way_anova(frame, "y", "a", "b")
    ss = {t.term: t.statistic for t in res.terms}
    assert ss["a"] == pytest.approx(8.0)
    assert ss["b"] == pytest.approx(32.0)
    assert ss["a:b"] == pytest.approx(0.0, abs=1e-12)
    assert res.residual == pytest.approx(8.0) and res.residual_df == 4
    # F = (8/1) / (8/4) = 4 on (1, 4) df: p = 0.1161165235 (F distribution, by scipy)
    from scipy.stats import f

    assert res.terms[0].test == pytest.approx(4.0)
    assert res.p_value("a") == pytest.approx(f.sf(4.0, 1, 4))
    assert res.p_value("b") == pytest.approx(f.sf(16.0, 1, 4))


def test_deviance_first_term_is_the_likelihood_ratio_g_test():
    # With one binary factor entered first, the deviance drop is the G statistic of the
    # 2 x 2 contingency table (independent oracle: scipy's chi2_contingency).
    from scipy.stats import chi2_contingency

    rng = np.random.default_rng(0)
    a = np.repeat([0, 1], 60)
    b = np.tile([0, 1], 60)
    y = (rng.random(120) < np.where(a == 1, 0.8, 0.5)).astype(int)
    frame = pd.DataFrame({"y": y, "a": a, "b": b})
    res = two_way_deviance(frame, "y", "a", "b")
    table = np.array([[np.sum((a == i) & (y == j)) for j in (0, 1)] for i in (0, 1)])
    g, p, dof, _ = chi2_contingency(table, correction=False, lambda_="log-likelihood")
    assert res.terms[0].statistic == pytest.approx(g, rel=1e-7)
    assert res.terms[0].p_value == pytest.approx(p, rel=1e-6)
    assert [t.df for t in res.terms] == [1, 1, 1]
    # the drops add up to null deviance - residual deviance of the full model
    import statsmodels.api as sm

    null = sm.GLM(y, np.ones((120, 1)), family=sm.families.Binomial()).fit().deviance
    assert sum(t.statistic for t in res.terms) == pytest.approx(null - res.residual, rel=1e-7)


def test_analyse_scores_on_the_papers_four_networks(conditions):
    stats = analyse_scores(conditions.evaluations)
    assert stats.soft.n == stats.hard.n == 4 * 53
    for res in (stats.soft, stats.hard):
        assert [t.term for t in res.terms] == ["data", "topology", "data:topology"]
        for t in res.terms:
            assert 0 <= t.p_value <= 1
    # both training data and topology matter for soft accuracy on the authors' data
    assert stats.soft.p_value("data") < 0.05
    assert stats.soft.p_value("topology") < 0.05
    from langboot._json import to_jsonable

    d = to_jsonable(stats)
    assert set(d) == {"soft", "hard"} and d["soft"]["kind"] == "anova" and d["hard"]["kind"] == "deviance"
    f = stats.frame()
    assert list(f["term"]) == ["data", "topology", "data:topology"] * 2
    assert f.loc[f["analysis"] == "anova", "p_value"].tolist() == [t.p_value for t in stats.soft.terms]


def test_analyse_scores_needs_two_levels(labeled_model, corpus):
    from langboot.evaluation import evaluate

    ev = evaluate(labeled_model, corpus.instructions)
    with pytest.raises(ValueError, match="two levels of data"):
        analyse_scores({("labeled", "with_affordances"): ev, ("labeled", "without_affordances"): ev})


def test_constant_cells_give_undefined_tests_not_noise():
    frame = pd.DataFrame({"y": [1.0] * 8 + [0.5] * 8, "a": [0] * 8 + [1] * 8, "b": [0, 1] * 8})
    res = two_way_anova(frame, "y", "a", "b")
    assert all(np.isnan(t.p_value) for t in res.terms)
    assert "residual variance is zero" in res.note
    frame["h"] = 1
    dev = two_way_deviance(frame, "h", "a", "b")  # all successes: no information, no crash
    assert all(t.statistic == pytest.approx(0.0, abs=1e-6) for t in dev.terms)
