"""Correlation matrices with p-values (Pearson, Spearman; scipy.stats)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats


def correlation(df: pd.DataFrame, rows: list[str], cols: list[str], method: str = "pearson"):
    """``(r, p)`` DataFrames: rows x cols correlation coefficients and two-sided p-values.
    A constant column gives NaN."""
    fn = {"pearson": stats.pearsonr, "spearman": stats.spearmanr}[method]
    R = pd.DataFrame(np.nan, index=rows, columns=cols)
    P = pd.DataFrame(np.nan, index=rows, columns=cols)
    for a in rows:
        xa = df[a].to_numpy(float)
        for b in cols:
            xb = df[b].to_numpy(float)
            m = np.isfinite(xa) & np.isfinite(xb)
            if m.sum() < 3 or np.ptp(xa[m]) == 0 or np.ptp(xb[m]) == 0:
                continue
            res = fn(xa[m], xb[m])
            R.loc[a, b], P.loc[a, b] = float(res[0]), float(res[1])
    return R, P
