"""Confidence intervals of identified parameters for curve-matching objectives.

Nonlinear least squares at the optimum x* (lsopt-methods.md §4, "Parameter-ID statistics"; Seber &
Wild, *Nonlinear Regression*, §5.1): residuals r_p (weighted, scaled), Jacobian J = ∂r/∂x from the
history surfaces, ``s² = Σ r² / (P - n)``, ``Σ = s² (JᵀJ)⁻¹``, interval
``x*_i ± t_{(1+c)/2, P-n} √Σ_ii``.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats


def confidence_intervals(x_star, residuals: np.ndarray, jacobian: np.ndarray, names, level: float = 0.95) -> pd.DataFrame:
    r = np.asarray(residuals, float)
    J = np.asarray(jacobian, float)
    P, n = J.shape
    dof = P - n
    cols = ["parameter", "value", "std_error", "lower", "upper", "confidence", "dof"]
    if dof <= 0:
        return pd.DataFrame(columns=cols)
    s2 = float(r @ r) / dof
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        cov = np.full((n, n), np.nan)
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    tq = stats.t.ppf(0.5 + level / 2, dof)
    rows = [{"parameter": nm, "value": float(x), "std_error": float(e), "lower": float(x - tq * e),
             "upper": float(x + tq * e), "confidence": level, "dof": dof} for nm, x, e in zip(names, x_star, se)]
    return pd.DataFrame(rows, columns=cols)
