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
    se = np.sqrt(s2 * _inverse_diagonal(J))
    tq = stats.t.ppf(0.5 + level / 2, dof)
    rows = [{"parameter": nm, "value": float(x), "std_error": float(e), "lower": float(x - tq * e),
             "upper": float(x + tq * e), "confidence": level, "dof": dof} for nm, x, e in zip(names, x_star, se)]
    return pd.DataFrame(rows, columns=cols)


def _inverse_diagonal(J):
    """diag((JᵀJ)⁻¹) by the SVD J = U Σ Vᵀ: Σ_i V_ki² / σ_i².  A direction whose singular value is
    at rounding level (the columns are dependent) has no finite variance: the parameters on it
    get inf, where inverting JᵀJ gives rounding noise, sometimes negative (a zero interval)."""
    try:
        _, sv, Vt = np.linalg.svd(J, full_matrices=False)
    except np.linalg.LinAlgError:
        return np.full(J.shape[1], np.nan)
    if not len(sv) or sv[0] == 0:
        return np.full(J.shape[1], np.inf)
    tol = max(J.shape) * np.finfo(float).eps * sv[0]          # numpy.linalg.matrix_rank's rank tolerance
    V2 = Vt.T ** 2
    out = V2[:, sv > tol] @ (1.0 / sv[sv > tol] ** 2)
    on_null = (V2[:, sv <= tol] > 1e-12).any(axis=1)
    return np.where(on_null, np.inf, out)
