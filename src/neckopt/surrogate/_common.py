"""Shared pieces of the non-polynomial surfaces: a reduced basis for histories and the score surface."""

from __future__ import annotations

import numpy as np

from .base import Surface, diagnostics


class ReducedBasis:
    """Principal components of the curves (N runs x P samples): the history is the mean curve
    plus k component scores, k the fewest that keep ``energy`` of the variance (at most N - 1).
    One model per score instead of one per sample (python-ecosystem.md §4: a GP per sample of
    3000-sample curves is far too slow)."""

    def __init__(self, Y, energy: float = 0.9999, max_components: int | None = None):
        Y = np.asarray(Y, float)
        self.mean = Y.mean(axis=0)
        A = Y - self.mean
        # principal axes from the small N x N Gram matrix (N runs << P samples): A Aᵀ = U S² Uᵀ,
        # V = Aᵀ U / S; the same as the SVD of A for the kept components, many times faster
        var, U = np.linalg.eigh(A @ A.T)
        var, U = np.clip(var[::-1], 0.0, None), U[:, ::-1]
        total = var.sum()
        if total <= 0:
            k = 1
        else:
            k = int(np.searchsorted(np.cumsum(var) / total, energy) + 1)
        k = max(1, min(k, len(Y) - 1 if len(Y) > 1 else 1, max_components or k))
        scale = np.sqrt(var[:k])
        Vt = (U[:, :k] / np.where(scale > 0, scale, 1.0)).T @ A
        if total <= 0:
            Vt = np.zeros((1, Y.shape[1]))
        self.components = Vt  # (k x P), orthonormal rows
        self.scores = A @ self.components.T

    def expand(self, scores):
        return self.mean + np.asarray(scores) @ self.components


class ScoreSurface(Surface):
    """Base of the surfaces that model a scalar, or the basis scores of a history: subclasses
    give ``_fit_scores(Z, T) -> (fitted, loo)`` and ``_predict_scores(Z)`` on normalised inputs."""

    energy = 0.9999

    def fit(self, X, Y, region):
        X = np.atleast_2d(np.asarray(X, float))
        Y = np.asarray(Y, float)
        self._single = Y.ndim == 1
        self.region = region
        self.basis = None if self._single else ReducedBasis(Y, self.energy)
        T = Y[:, None] if self._single else self.basis.scores
        fitted_t, loo_t = self._fit_scores(region.to_unit(X), T)
        if self._single:
            self.loo_residuals = loo_t[:, 0]
            self.diagnostics = diagnostics(Y, fitted_t[:, 0], self.loo_residuals)
        else:
            self.loo_residuals = loo_t @ self.basis.components
            self.diagnostics = diagnostics(Y, self.basis.expand(fitted_t), self.loo_residuals)
        return self

    def predict(self, X):
        X = np.asarray(X, float)
        one = X.ndim == 1
        Z = self.region.to_unit(np.atleast_2d(X))
        T = np.asarray(self._predict_scores(Z)).reshape(len(Z), -1)
        out = T[:, 0] if self._single else self.basis.expand(T)
        return out[0] if one else out

    def _to_outputs(self, G_scores):
        """A gradient of the scores (k x n, physical units) as one of the outputs."""
        return G_scores[0] if self._single else self.basis.components.T @ G_scores
