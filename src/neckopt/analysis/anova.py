"""ANOVA of a linear response surface: coefficient t-values and their significance
(Myers & Montgomery, *Response Surface Methodology*, §2.4: t = b_j / se(b_j), se from
σ² (FᵀF)⁻¹, N - p degrees of freedom)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..surrogate import PolynomialSurface


def anova_table(X, responses: dict, region, names, confidence: float = 0.95) -> pd.DataFrame:
    """Per response, the linear surface's coefficients with standard errors, t and p values."""
    rows = []
    for rname, y in responses.items():
        y = np.asarray(y, float)
        if len(y) <= len(names) + 1 or np.ptp(y) == 0:
            continue
        s = PolynomialSurface("linear").fit(X, y, region)
        for row in s.coefficient_table(list(names)):
            if row["term"] == "1":
                continue
            row = {"response": rname, "parameter": row.pop("term"), **row}
            row["significant"] = bool(np.isfinite(row["p_value"]) and row["p_value"] < 1 - confidence)
            rows.append(row)
    return pd.DataFrame(
        rows, columns=["response", "parameter", "coefficient", "std_error", "t_value", "p_value", "significant"]
    )
