"""Radial basis functions: scipy's RBFInterpolator (thin-plate spline with a linear tail) on
normalised inputs; all outputs (every sample of a history) share one solve.  The smoothing is
chosen by leave-one-out error over a grid, with Rippa's formula extended to the polynomial tail
(Rippa 1999, Adv. Comput. Math. 11:193): for ``M = [[Φ + sI, P], [Pᵀ, 0]]`` and weights ``c``,
the leave-one-out residual is ``e_i = c_i / (M⁻¹)_ii`` — no refits."""

from __future__ import annotations

import numpy as np

from .base import Surface, diagnostics

SMOOTHING = (0.0, 1e-8, 1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0)


def _tps(r):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(r > 0, r * r * np.log(r), 0.0)


def rippa_loo(Z, Y, smoothing: float) -> np.ndarray:
    """Leave-one-out residuals (N x m) of the thin-plate spline with a linear tail."""
    N, n = Z.shape
    Phi = _tps(np.linalg.norm(Z[:, None, :] - Z[None, :, :], axis=2)) + smoothing * np.eye(N)
    P = np.column_stack([np.ones(N), Z])
    M = np.block([[Phi, P], [P.T, np.zeros((n + 1, n + 1))]])
    Minv = np.linalg.pinv(M)
    rhs = np.vstack([Y, np.zeros((n + 1, Y.shape[1]))])
    c = (Minv @ rhs)[:N]
    return c / np.diag(Minv)[:N, None]


class RBFSurface(Surface):
    def __init__(self, seed: int = 0, smoothing=None):
        super().__init__(seed)
        self.smoothing = smoothing

    def fit(self, X, Y, region):
        from scipy.interpolate import RBFInterpolator

        X = np.atleast_2d(np.asarray(X, float))
        Y = np.asarray(Y, float)
        self._single = Y.ndim == 1
        Y2 = Y[:, None] if self._single else Y
        self.region = region
        Z = region.to_unit(X)
        if len(Z) < Z.shape[1] + 2:
            raise ValueError(f"{len(Z)} points are too few for an RBF surface in {Z.shape[1]} dimensions")
        grid = SMOOTHING if self.smoothing is None else (self.smoothing,)
        scores = [(float(np.sum(rippa_loo(Z, Y2, s) ** 2)), s) for s in grid]
        self.press, self.smoothing_ = min(scores)
        self.model = RBFInterpolator(Z, Y2, kernel="thin_plate_spline", degree=1, smoothing=self.smoothing_)
        self.loo_residuals = rippa_loo(Z, Y2, self.smoothing_)
        self.diagnostics = diagnostics(Y2, self.model(Z), self.loo_residuals)
        if self._single:
            self.loo_residuals = self.loo_residuals[:, 0]
        return self

    def predict(self, X):
        X = np.asarray(X, float)
        one = X.ndim == 1
        out = self.model(self.region.to_unit(np.atleast_2d(X)))
        if self._single:
            out = out[:, 0]
        return out[0] if one else out

    def gradient(self, x, h=1e-6):
        z = self.region.to_unit(np.asarray(x, float))
        n = len(z)
        pts = np.vstack([z + h * np.eye(n)[k] * s for k in range(n) for s in (1, -1)])
        v = self.model(pts).reshape(n, 2, -1)
        G = ((v[:, 0] - v[:, 1]) / (2 * h)).T * (2.0 / self.region.width)[None, :]
        return G[0] if self._single else G
