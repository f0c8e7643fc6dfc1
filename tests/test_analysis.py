"""Correlation, ANOVA and confidence intervals against independent computations."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import neckopt
from neckopt.analysis import anova_table, confidence_intervals, correlation
from neckopt.space import Region

LINMODEL = """
import numpy as np
T = np.linspace(0.0, 1.0, 50)
def simulate(params):
    return {"histories": {"y": (T, params["a"] + params["b"] * T)}}
"""


def test_correlation_matches_scipy_and_marks_constant_columns():
    rng = np.random.default_rng(0)
    df = pd.DataFrame({"p": rng.normal(size=30), "q": rng.normal(size=30)})
    df["r"] = 2 * df["p"] + 0.5 * rng.normal(size=30)
    df["const"] = 1.0
    R, P = correlation(df, ["p", "q"], ["p", "q", "r", "const"], "pearson")
    ref = stats.pearsonr(df["p"], df["r"])
    assert R.loc["p", "r"] == pytest.approx(ref[0]) and P.loc["p", "r"] == pytest.approx(ref[1])
    assert R.loc["p", "p"] == pytest.approx(1.0)
    assert np.isnan(R.loc["q", "const"])
    Rs, _ = correlation(df, ["p"], ["r"], "spearman")
    assert Rs.loc["p", "r"] == pytest.approx(stats.spearmanr(df["p"], df["r"])[0])


def test_anova_t_values_of_a_linear_surface_match_ols():
    rng = np.random.default_rng(1)
    X = rng.uniform([0, 10], [1, 20], (20, 2))
    y = 3 * X[:, 0] + 0.0 * X[:, 1] + rng.normal(0, 0.1, 20)
    region = Region(np.array([0.0, 10.0]), np.array([1.0, 20.0]))
    table = anova_table(X, {"y": y}, region, ["a", "b"])
    F = np.column_stack([np.ones(20), region.to_unit(X)])
    beta, res, *_ = np.linalg.lstsq(F, y, rcond=None)
    se = np.sqrt(res[0] / 17 * np.diag(np.linalg.inv(F.T @ F)))
    assert list(table["t_value"]) == pytest.approx(list(beta[1:] / se[1:]))
    assert list(table["significant"]) == [True, False]


def test_confidence_interval_formula_on_a_linear_model():
    t = np.linspace(0, 1, 40)
    rng = np.random.default_rng(2)
    y = 1.0 + 2.0 * t + rng.normal(0, 0.05, 40)
    X = np.column_stack([np.ones(40), t])
    beta = np.linalg.lstsq(X, y, rcond=None)[0]
    r = X @ beta - y
    ci = confidence_intervals(beta, r, X, ["a", "b"], 0.95)
    s2 = r @ r / 38
    se = np.sqrt(np.diag(s2 * np.linalg.inv(X.T @ X)))
    q = stats.t.ppf(0.975, 38)
    assert list(ci["lower"]) == pytest.approx(list(beta - q * se))
    assert list(ci["upper"]) == pytest.approx(list(beta + q * se))


@pytest.mark.slow
def test_study_confidence_intervals_equal_ordinary_least_squares(tmp_path):
    """A model linear in its parameters: SRSM's optimum is the OLS fit and its intervals are the
    OLS intervals (the study's function lives beside the study file, imported from there)."""
    (tmp_path / "linmodel.py").write_text(LINMODEL)
    T = np.linspace(0.0, 1.0, 50)
    rng = np.random.default_rng(5)
    y = 0.3 + 1.7 * T + rng.normal(0, 0.02, 50)
    pd.DataFrame({"time": T, "y": y}).to_csv(tmp_path / "obs.csv", index=False)
    (tmp_path / "lin.yaml").write_text("""
name: lin
parameters: {a: {lower: -1, upper: 1}, b: {lower: 0, upper: 3}}
evaluator: {type: python, function: "linmodel:simulate"}
responses: {y: {history: y}}
targets: {obs: {file: obs.csv}}
objective: {terms: [{type: curve_mse, response: y, target: obs.y}]}
strategy: {iterations: 4}
""")
    neckopt.run_study(tmp_path / "lin.yaml", output=tmp_path / "out")
    X = np.column_stack([np.ones(50), T])
    beta = np.linalg.lstsq(X, y, rcond=None)[0]
    r = X @ beta - y
    se = np.sqrt(np.diag(r @ r / 48 * np.linalg.inv(X.T @ X)))
    ci = pd.read_csv(tmp_path / "out" / "confidence.csv").set_index("parameter")
    assert list(ci["value"]) == pytest.approx(list(beta), abs=1e-5)
    assert list(ci["std_error"]) == pytest.approx(list(se), rel=1e-3)
