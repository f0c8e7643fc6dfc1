"""Which parameters the data determine, for the report: the intervals and weak directions of
:mod:`neckopt.objectives.least_squares` at the best run, and the objective's profile along each
parameter over every run.

**Objective profile**: per parameter, its range cut in bins and the lowest objective of the
successful feasible runs in each — a profile from the runs themselves, over the whole range,
independent of any surface.  A flat profile is a parameter the objective does not pin down.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["objective_profiles"]


def objective_profiles(runs: pd.DataFrame, names, lower, upper, bins: int = 20) -> pd.DataFrame:
    """The lowest objective of the successful feasible runs per bin of each parameter's range:
    rows ``parameter, bin_lower, bin_upper, best_objective, runs`` (NaN where a bin has no run)."""
    from ..objectives import feasible

    ok = (
        runs[(runs["status"] == "ok") & runs["violation"].map(feasible) & np.isfinite(runs["objective"])]
        if len(runs)
        else runs
    )
    rows = []
    for n, lo, hi in zip(names, lower, upper):
        edges = np.linspace(float(lo), float(hi), bins + 1)
        x = ok[n].to_numpy(float) if len(ok) else np.zeros(0)
        f = ok["objective"].to_numpy(float) if len(ok) else np.zeros(0)
        which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
        for b in range(bins):
            sel = f[which == b]
            rows.append(
                {
                    "parameter": n,
                    "bin_lower": edges[b],
                    "bin_upper": edges[b + 1],
                    "best_objective": float(sel.min()) if len(sel) else np.nan,
                    "runs": int(len(sel)),
                }
            )
    return pd.DataFrame(rows)
