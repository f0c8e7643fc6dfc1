"""Shared pieces of the non-polynomial surfaces: diagnostics and a reduced basis for histories."""
from __future__ import annotations

import numpy as np

from .polynomial import FitDiagnostics


def diagnostics(Y, fitted, loo_residuals, n_params=np.nan) -> FitDiagnostics:
    """R², RMSE and PRESS-style errors (from leave-one-out residuals), per output."""
    Y = np.asarray(Y, float)
    Y = Y[:, None] if Y.ndim == 1 else Y
    fitted = np.asarray(fitted, float).reshape(Y.shape)
    loo = np.asarray(loo_residuals, float).reshape(Y.shape)
    N = len(Y)
    sse = np.sum((Y - fitted) ** 2, axis=0)
    sst = np.sum((Y - Y.mean(axis=0)) ** 2, axis=0)
    press = np.sum(loo ** 2, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        r2 = np.where(sst > 0, 1 - sse / sst, 1.0)
        r2_pred = np.where(sst > 0, 1 - press / sst, np.nan)
    nan = np.full_like(r2, np.nan)
    return FitDiagnostics(N, n_params, r2, nan, np.sqrt(sse / N), nan, press, np.sqrt(press / N), r2_pred)


class ReducedBasis:
    """Principal components of the curves (N runs x P samples): the history is the mean curve
    plus k component scores, k the fewest that keep ``energy`` of the variance (at most N - 1).
    One model per score instead of one per sample (python-ecosystem.md §4: a GP per sample of
    3000-sample curves is far too slow)."""

    def __init__(self, Y, energy: float = 0.9999, max_components: int | None = None):
        Y = np.asarray(Y, float)
        self.mean = Y.mean(axis=0)
        U, s, Vt = np.linalg.svd(Y - self.mean, full_matrices=False)
        var = s ** 2
        total = var.sum()
        if total <= 0:
            k = 1
        else:
            k = int(np.searchsorted(np.cumsum(var) / total, energy) + 1)
        k = max(1, min(k, len(Y) - 1 if len(Y) > 1 else 1, max_components or k))
        self.components = Vt[:k]                    # (k x P)
        self.scores = (Y - self.mean) @ self.components.T

    def expand(self, scores):
        return self.mean + np.asarray(scores) @ self.components
