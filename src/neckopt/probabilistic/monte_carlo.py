"""Statistics of Monte Carlo samples of a response: moments, quantiles, a histogram, and the
probability of passing a bound with its exact (Clopper & Pearson 1934) confidence interval."""

from __future__ import annotations

import numpy as np

QUANTILES = (0.01, 0.05, 0.5, 0.95, 0.99)


def describe(y) -> dict:
    """Mean, standard deviation (n − 1), the quantiles :data:`QUANTILES` and the count of ``y``'s
    finite values."""
    y = np.asarray(y, float)
    y = y[np.isfinite(y)]
    out = {
        "samples": int(len(y)),
        "mean": float(np.mean(y)) if len(y) else np.nan,
        "std": float(np.std(y, ddof=1)) if len(y) > 1 else np.nan,
    }
    out.update({f"q{round(100 * q):02d}": float(np.quantile(y, q)) if len(y) else np.nan for q in QUANTILES})
    return out


def exceedance(y, threshold: float, side: str = "upper", level: float = 0.95) -> dict:
    """The share of finite ``y`` above ``threshold`` (``side`` upper) or below it, with the exact
    binomial confidence interval at ``level``: ``{"probability", "ci": (lo, hi), "failures", "samples"}``."""
    from scipy.stats import binomtest

    y = np.asarray(y, float)
    y = y[np.isfinite(y)]
    k = int(np.sum(y > threshold) if side == "upper" else np.sum(y < threshold))
    if not len(y):
        return {"probability": np.nan, "ci": (np.nan, np.nan), "failures": 0, "samples": 0}
    ci = binomtest(k, len(y)).proportion_ci(level, method="exact")
    return {"probability": k / len(y), "ci": (float(ci.low), float(ci.high)), "failures": k, "samples": int(len(y))}


def histogram(y, bins: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """``(counts, edges)`` of ``y``'s finite values."""
    y = np.asarray(y, float)
    return np.histogram(y[np.isfinite(y)], bins=bins)
