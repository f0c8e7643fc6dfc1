"""Least-squares statistics of a curve-matching fit: the residuals of the ``curve_mse`` terms and
their Jacobian, the parameters' confidence intervals, and which parameters the data determine.
Used by the analysis (at the best run) and by SRSM's end-game (on an iteration's surfaces).

- **Intervals** — nonlinear least squares at the optimum x* (docs/reference/lsopt-methods.md §4, "Parameter-ID
  statistics"; Seber & Wild, *Nonlinear Regression*, §5.1): residuals r_p (weighted, scaled),
  Jacobian J = ∂r/∂x, ``s² = Σ r² / (P - n)``, ``Σ = s² (JᵀJ)⁻¹``, interval
  ``x*_i ± t_{(1+c)/2, P-n} √Σ_ii``.
- **Interval width** over the parameter's range; a parameter counts as determined when it is
  narrower than :data:`DETERMINED_WIDTH` of it (the criterion of issue #21; E, configurable).
- **Weak directions** — the singular values of J with each column scaled by its parameter's
  range (a move of a whole range per parameter), and the right singular vector of the smallest:
  the combination of parameters the data barely constrain (e.g. KP and KD trading off along a
  flat valley).  The ratio of the largest to the smallest is the condition number of the
  calibration (Seber & Wild, §3.4).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

# pandas and scipy.stats are imported where they are used: `neckopt check` imports this module
# (through SRSM's options) and should not pay a second for them
if TYPE_CHECKING:
    import pandas as pd

DETERMINED_WIDTH = 0.10


def mse_terms(composite) -> list:
    """The composite's ``curve_mse`` terms: the ones these statistics are about."""
    return [t for t in composite.curve_terms if t.kind == "curve_mse"]


def curve_residuals(terms, values: dict, jacobians: dict):
    """The weighted, scaled residuals of the ``curve_mse`` ``terms`` and their Jacobian, stacked:
    ``(r, J)`` with ``Σ r²`` the terms' weighted sum, from the curves ``values[term]`` (a run's
    samples, or a surface's prediction) and ``jacobians[term]`` (d values / d x)."""
    r, J = [], []
    for t in terms:
        w = np.sqrt(t.weight / len(t.t))
        r.append(w * t.residuals(np.asarray(values[t.name], float)))
        J.append(w * np.atleast_2d(jacobians[t.name]) / t.scale)
    return np.concatenate(r), np.vstack(J)


def confidence_intervals(
    x_star, residuals: np.ndarray, jacobian: np.ndarray, names, level: float = 0.95
) -> pd.DataFrame:
    r = np.asarray(residuals, float)
    J = np.asarray(jacobian, float)
    P, n = J.shape
    dof = P - n
    import pandas as pd
    from scipy import stats

    cols = ["parameter", "value", "std_error", "lower", "upper", "confidence", "dof"]
    if dof <= 0:
        return pd.DataFrame(columns=cols)
    s2 = float(r @ r) / dof
    se = np.sqrt(s2 * _inverse_diagonal(J))
    tq = stats.t.ppf(0.5 + level / 2, dof)
    rows = [
        {
            "parameter": nm,
            "value": float(x),
            "std_error": float(e),
            "lower": float(x - tq * e),
            "upper": float(x + tq * e),
            "confidence": level,
            "dof": dof,
        }
        for nm, x, e in zip(names, x_star, se)
    ]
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
    tol = max(J.shape) * np.finfo(float).eps * sv[0]  # numpy.linalg.matrix_rank's rank tolerance
    V2 = Vt.T**2
    out = V2[:, sv > tol] @ (1.0 / sv[sv > tol] ** 2)
    on_null = (V2[:, sv <= tol] > 1e-12).any(axis=1)
    return np.where(on_null, np.inf, out)


def identifiability_table(
    ci: "pd.DataFrame", jacobian, lower, upper, determined_width: float = DETERMINED_WIDTH
) -> "pd.DataFrame":
    """Per parameter of ``ci``: the interval's width over the range, whether it is determined,
    its loading in the weakest direction, and (on every row) the scaled singular values' extremes
    and condition number.  ``jacobian``: d residuals / d parameters (P x n, physical units)."""
    import pandas as pd

    ranges = np.asarray(upper, float) - np.asarray(lower, float)
    J = np.asarray(jacobian, float) * ranges[None, :]
    s, Vt = _svd(J)
    width = (ci["upper"].to_numpy(float) - ci["lower"].to_numpy(float)) / ranges
    width = np.where(np.isfinite(width), width, np.inf)
    out = pd.DataFrame(
        {
            "parameter": ci["parameter"],
            "value": ci["value"],
            "interval_width_of_range": width,
            "determined": width < determined_width,
            "weakest_direction": Vt[-1] * np.sign(Vt[-1][np.argmax(np.abs(Vt[-1]))]),
            "singular_value_max": s[0],
            "singular_value_min": s[-1],
            "condition_number": s[0] / s[-1] if s[-1] > 0 else np.inf,
        }
    )
    return out


def _svd(J):
    try:
        _, s, Vt = np.linalg.svd(J, full_matrices=False)
    except np.linalg.LinAlgError:
        n = J.shape[1]
        return np.full(n, np.nan), np.full((n, n), np.nan)
    return s, Vt


def surface_identifiability(
    composite, model, x, names, lower, upper, level: float = 0.95, determined_width: float = DETERMINED_WIDTH
) -> "pd.DataFrame | None":
    """:func:`identifiability_table` at ``x`` from the surfaces alone — the residuals and
    Jacobian the composite on them (``model``) predicts — as an SRSM iteration sees its fit
    before its optimum is run; ``None`` without a ``curve_mse`` term."""
    terms = mse_terms(composite)
    if not terms:
        return None
    x = np.asarray(x, float)
    r, J = curve_residuals(terms, model.predict(x), model.jacobian(x))
    ci = confidence_intervals(x, r, J, list(names), level)
    return identifiability_table(ci, J, lower, upper, determined_width) if len(ci) else None
