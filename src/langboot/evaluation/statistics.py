"""Two-way analysis of the per-instruction scores (docs/method.md#statistics).

Factors: training data (e.g. labeled / recognized) x topology (with / without
affordances). Soft accuracy: a linear model and its ANOVA table. Hard accuracy (0/1
per instruction): a logistic model (binomial GLM) and its analysis of deviance, each
term tested by the chi-square distribution of the drop in deviance, as R's
``anova(glm(...), test = "Chisq")`` does.

statsmodels, pandas and scipy are imported lazily: they are only needed here.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from langboot.evaluation.accuracy import Evaluation


@dataclass(frozen=True)
class TermTest:
    """One row of an ANOVA or deviance table."""

    term: str
    df: float
    statistic: float  # sum of squares (ANOVA) or deviance drop (logistic)
    test: float  # F (ANOVA) or chi-square (logistic; equal to the deviance drop)
    p_value: float


@dataclass(frozen=True)
class TwoWayResult:
    """ANOVA of one response over two factors.

    ``residual`` holds the residual degrees of freedom and sum of squares (ANOVA) or the
    residual deviance (logistic). ``note`` says when the fit was degenerate (e.g. a
    response constant in a cell, perfect separation).
    """

    kind: str  # "anova" or "deviance"
    response: str
    factors: tuple[str, str]
    terms: tuple[TermTest, ...]
    residual_df: float
    residual: float
    n: int
    note: str = ""

    def p_value(self, term: str) -> float:
        """The p-value of one term (``"data"``, ``"topology"`` or the interaction).

        Raises
        ------
        KeyError
            For an unknown term (the message lists the terms).
        """
        for t in self.terms:
            if t.term == term:
                return t.p_value
        raise KeyError(f"no term {term!r}; terms: {', '.join(t.term for t in self.terms)}")


def _term_names(a: str, b: str) -> dict[str, str]:
    return {f"C({a})": a, f"C({b})": b, f"C({a}):C({b})": f"{a}:{b}"}


def two_way_anova(frame, response: str, factor_a: str, factor_b: str, *, typ: int = 2) -> TwoWayResult:
    """Linear model ``response ~ A * B`` and its ANOVA table (statsmodels ``anova_lm``).

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per observation.
    response, factor_a, factor_b : str
        Column names; the factors are treated as categorical.
    typ : {1, 2, 3}
        Sums of squares type (for a balanced design all types agree).
    """
    from statsmodels.formula.api import ols
    from statsmodels.stats.anova import anova_lm

    formula = f"{response} ~ C({factor_a}) * C({factor_b})"
    fit = ols(formula, data=frame).fit()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # F of a zero residual: reported as nan
        table = anova_lm(fit, typ=typ)
    names = _term_names(factor_a, factor_b)
    y = np.asarray(frame[response], dtype=np.float64)
    # A response constant within every cell leaves a residual of rounding noise only:
    # the F ratios would be noise over noise. Report them as undefined.
    degenerate = float(table.loc["Residual", "sum_sq"]) <= 1e-12 * max(1.0, float(((y - y.mean()) ** 2).sum()))
    terms = []
    for idx, row in table.iterrows():
        if idx in names:
            f_value, p_value = (float("nan"), float("nan")) if degenerate else (float(row["F"]), float(row["PR(>F)"]))
            terms.append(TermTest(names[idx], float(row["df"]), float(row["sum_sq"]), f_value, p_value))
    note = ""
    if not np.isfinite([t.p_value for t in terms]).all():
        note = "the residual variance is zero (the scores are constant within each cell): F tests are undefined"
    return TwoWayResult("anova", response, (factor_a, factor_b), tuple(terms),
                        float(table.loc["Residual", "df"]), float(table.loc["Residual", "sum_sq"]),
                        int(fit.nobs), note)


def two_way_deviance(frame, response: str, factor_a: str, factor_b: str) -> TwoWayResult:
    """Logistic model ``response ~ A * B`` with a sequential chi-square deviance test.

    The terms enter in the order A, B, A:B; each row gives the drop in deviance when the
    term is added, its degrees of freedom and ``P(chi2(df) > drop)``.
    """
    import statsmodels.api as sm
    from scipy.stats import chi2
    from statsmodels.formula.api import glm

    formulas = [
        f"{response} ~ 1",
        f"{response} ~ C({factor_a})",
        f"{response} ~ C({factor_a}) + C({factor_b})",
        f"{response} ~ C({factor_a}) * C({factor_b})",
    ]
    note = ""
    fits = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for f in formulas:
            fits.append(glm(f, data=frame, family=sm.families.Binomial()).fit())
    if any("separation" in str(w.message).lower() for w in caught):
        note = "perfect separation in some cell (a cell is all 0 or all 1): deviances are limits"
    labels = [factor_a, factor_b, f"{factor_a}:{factor_b}"]
    terms = []
    for label, small, big in zip(labels, fits[:-1], fits[1:], strict=True):
        drop = max(float(small.deviance - big.deviance), 0.0)
        df = float(small.df_resid - big.df_resid)
        p = float(chi2.sf(drop, df)) if df > 0 else float("nan")
        terms.append(TermTest(label, df, drop, drop, p))
    full = fits[-1]
    return TwoWayResult("deviance", response, (factor_a, factor_b), tuple(terms), float(full.df_resid),
                        float(full.deviance), int(full.nobs), note)


def score_frame(evaluations: Mapping[tuple[str, str], Evaluation]):
    """Per-instruction scores as a long table.

    Parameters
    ----------
    evaluations : mapping (data, topology) -> Evaluation
        E.g. ``{("labeled", "with_affordances"): evaluate(model, instructions), ...}``.

    Returns
    -------
    pandas.DataFrame
        Columns ``data, topology, instruction, soft, hard``.
    """
    import pandas as pd

    rows = []
    for (data, topology), ev in evaluations.items():
        for i, (s, h) in enumerate(zip(ev.soft_scores.tolist(), ev.hard_scores.tolist(), strict=True)):
            rows.append({"data": data, "topology": topology, "instruction": i, "soft": s, "hard": int(h)})
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class ScoreStatistics:
    """The two analyses of docs/method.md#statistics."""

    soft: TwoWayResult
    hard: TwoWayResult

    def frame(self):
        """Both tables as one pandas frame: analysis, term, df, statistic, test, p_value."""
        import pandas as pd

        return pd.DataFrame([{"analysis": r.kind, "term": t.term, "df": t.df, "statistic": t.statistic,
                              "test": t.test, "p_value": t.p_value}
                             for r in (self.soft, self.hard) for t in r.terms])


def analyse_scores(evaluations: Mapping[tuple[str, str], Evaluation]) -> ScoreStatistics:
    """ANOVA of soft scores and deviance test of hard scores over (data x topology).

    Raises
    ------
    ValueError
        If either factor has fewer than two levels.
    """
    frame = score_frame(evaluations)
    for f in ("data", "topology"):
        if frame[f].nunique() < 2:
            raise ValueError(f"the two-way analysis needs two levels of {f}; got {sorted(frame[f].unique())}")
    return ScoreStatistics(
        two_way_anova(frame, "soft", "data", "topology"),
        two_way_deviance(frame, "hard", "data", "topology"),
    )
