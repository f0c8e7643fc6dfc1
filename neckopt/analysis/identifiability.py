"""Which parameters the data determine: the width of each parameter's confidence interval against
its range, the directions in parameter space the curves hardly see, and the objective's profile
along each parameter over every run.

- **Interval width**: the interval of :func:`~neckopt.analysis.confidence.confidence_intervals`
  over the parameter's range; a parameter counts as determined when it is narrower than
  :data:`DETERMINED_WIDTH` of it (the criterion of issue #21; E, configurable per call).
- **Weak directions**: the singular values of the Jacobian of the residuals with each column
  scaled by its parameter's range (a move of a whole range per parameter), and the right
  singular vector of the smallest — the combination of parameters the data barely constrain
  (e.g. KP and KD trading off along a flat valley).  The ratio of the largest to the smallest is
  the condition number of the calibration (Seber & Wild, *Nonlinear Regression*, §3.4).
- **Objective profile**: per parameter, its range cut in bins and the lowest objective of the
  successful feasible runs in each — a profile from the runs themselves, over the whole range,
  independent of any surface.  A flat profile is a parameter the objective does not pin down.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

DETERMINED_WIDTH = 0.10


def identifiability_table(ci: pd.DataFrame, jacobian, lower, upper, determined_width: float = DETERMINED_WIDTH
                          ) -> pd.DataFrame:
    """Per parameter of ``ci``: the interval's width over the range, whether it is determined,
    its loading in the weakest direction, and (on every row) the scaled singular values' extremes
    and condition number.  ``jacobian``: d residuals / d parameters (P x n, physical units)."""
    ranges = np.asarray(upper, float) - np.asarray(lower, float)
    J = np.asarray(jacobian, float) * ranges[None, :]
    s, Vt = _svd(J)
    width = (ci["upper"].to_numpy(float) - ci["lower"].to_numpy(float)) / ranges
    width = np.where(np.isfinite(width), width, np.inf)
    out = pd.DataFrame({"parameter": ci["parameter"], "value": ci["value"], "interval_width_of_range": width,
                        "determined": width < determined_width,
                        "weakest_direction": Vt[-1] * np.sign(Vt[-1][np.argmax(np.abs(Vt[-1]))]),
                        "singular_value_max": s[0], "singular_value_min": s[-1],
                        "condition_number": s[0] / s[-1] if s[-1] > 0 else np.inf})
    return out


def _svd(J):
    try:
        _, s, Vt = np.linalg.svd(J, full_matrices=False)
    except np.linalg.LinAlgError:
        n = J.shape[1]
        return np.full(n, np.nan), np.full((n, n), np.nan)
    return s, Vt


def objective_profiles(runs: pd.DataFrame, names, lower, upper, bins: int = 20) -> pd.DataFrame:
    """The lowest objective of the successful feasible runs per bin of each parameter's range:
    rows ``parameter, bin_lower, bin_upper, best_objective, runs`` (NaN where a bin has no run)."""
    from ..objectives import feasible
    ok = runs[(runs["status"] == "ok") & runs["violation"].map(feasible) & np.isfinite(runs["objective"])] \
        if len(runs) else runs
    rows = []
    for n, lo, hi in zip(names, lower, upper):
        edges = np.linspace(float(lo), float(hi), bins + 1)
        x = ok[n].to_numpy(float) if len(ok) else np.zeros(0)
        f = ok["objective"].to_numpy(float) if len(ok) else np.zeros(0)
        which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
        for b in range(bins):
            sel = f[which == b]
            rows.append({"parameter": n, "bin_lower": edges[b], "bin_upper": edges[b + 1],
                         "best_objective": float(sel.min()) if len(sel) else np.nan, "runs": int(len(sel))})
    return pd.DataFrame(rows)
