"""Polynomial response surfaces (LS-OPT's linear / elliptic / interaction / quadratic).

Fitted by least squares in the region's normalised coordinates; several outputs (for example
every sample of a history on a common time grid) share one QR factorisation, so a history
surface is one solve.  Diagnostics from the hat matrix ``H = F(FᵀF)⁻¹Fᵀ``: R², adjusted R²,
RMSE, PRESS = Σ (e_i / (1 - h_ii))² (Myers & Montgomery, *Response Surface Methodology*, §2.7 —
exactly the leave-one-out error without refits), and coefficient standard errors and t-values.
"""

from __future__ import annotations

import numpy as np

from ..space import Region
from ..terms import exponents, model_gradient, model_matrix, n_terms, term_labels
from .base import FitDiagnostics, Surface


class PolynomialSurface(Surface):
    """``fit(X, Y, region)`` / ``predict(X)`` / ``gradient(x)`` for one or many outputs."""

    term_set = "linear"

    def __init__(self, term_set: str | None = None, seed: int = 0):
        super().__init__(seed)
        self.term_set = term_set or type(self).term_set
        self.design_terms = self.term_set

    @classmethod
    def min_points(cls, n: int) -> int:
        return n_terms(cls.term_set, n)

    def fit(self, X, Y, region: Region) -> "PolynomialSurface":
        X = np.atleast_2d(np.asarray(X, float))
        Y = np.asarray(Y, float)
        self._single = Y.ndim == 1
        Y2 = Y[:, None] if self._single else Y
        self.region = region
        self.E = exponents(self.term_set, X.shape[1])
        F = model_matrix(region.to_unit(X), self.E)
        N, p = F.shape
        if N < p:
            raise ValueError(f"{N} points cannot fit a {self.term_set} surface of {p} terms")
        Q, R = np.linalg.qr(F)
        rank = int(np.sum(np.abs(np.diag(R)) > 1e-10 * max(1.0, np.abs(R).max())))
        if rank < p:
            raise ValueError(f"the points do not determine a {self.term_set} surface (rank {rank} of {p})")
        self.coef = np.linalg.solve(R, Q.T @ Y2)  # (p x m)
        self._Rinv = np.linalg.inv(R)
        h = np.sum(Q * Q, axis=1)
        resid = Y2 - F @ self.coef
        sse = np.sum(resid**2, axis=0)
        sst = np.sum((Y2 - Y2.mean(axis=0)) ** 2, axis=0)
        dof = N - p
        with np.errstate(divide="ignore", invalid="ignore"):
            r2 = np.where(sst > 0, 1.0 - sse / sst, 1.0)
            r2_adj = 1.0 - (1.0 - r2) * (N - 1) / dof if dof > 0 else np.full_like(r2, np.nan)
            loo = resid / (1.0 - h)[:, None]
            press = np.where(np.all(h < 1 - 1e-10), np.sum(loo**2, axis=0), np.inf)
            r2_pred = np.where(sst > 0, 1.0 - press / sst, np.nan)
            sigma = np.sqrt(sse / dof) if dof > 0 else np.full_like(sse, np.nan)
        self.loo_residuals = loo[:, 0] if self._single else loo  # PRESS residuals e_i / (1 - h_ii)
        self.diagnostics = FitDiagnostics(N, p, r2, r2_adj, np.sqrt(sse / N), sigma, press, np.sqrt(press / N), r2_pred)
        return self

    # ------------------------------------------------------------------ prediction
    def predict(self, X) -> np.ndarray:
        X = np.asarray(X, float)
        one = X.ndim == 1
        F = model_matrix(self.region.to_unit(np.atleast_2d(X)), self.E)
        out = F @ self.coef
        if self._single:
            out = out[:, 0]
        return out[0] if one else out

    def gradient(self, x) -> np.ndarray:
        """d prediction / dx in physical units at one point: (n,) or (m x n)."""
        z = self.region.to_unit(np.asarray(x, float))
        G = model_gradient(z, self.E) * (2.0 / self.region.width)[None, :]  # (p x n)
        J = self.coef.T @ G  # (m x n)
        return J[0] if self._single else J

    # ------------------------------------------------------------------ statistics
    def coefficient_table(self, names: list[str], output: int = 0) -> list[dict]:
        """Coefficients (normalised coordinates) with standard errors, t-values and p-values."""
        from scipy import stats

        d = self.diagnostics
        dof = d.n_points - d.n_terms
        cov_unit = self._Rinv @ self._Rinv.T  # (FᵀF)⁻¹
        rows = []
        labels = term_labels(self.E, names)
        for j, lab in enumerate(labels):
            c = float(self.coef[j, output])
            if dof > 0:
                se = float(d.sigma[output] * np.sqrt(cov_unit[j, j]))
                t = c / se if se > 0 else (np.inf if c else 0.0)
                pval = float(2 * stats.t.sf(abs(t), dof)) if np.isfinite(t) else 0.0
            else:
                se, t, pval = np.nan, np.nan, np.nan
            rows.append({"term": lab, "coefficient": c, "std_error": se, "t_value": t, "p_value": pval})
        return rows


class LinearSurface(PolynomialSurface):
    term_set = design_terms = "linear"


class EllipticSurface(PolynomialSurface):
    term_set = design_terms = "elliptic"


class InteractionSurface(PolynomialSurface):
    term_set = design_terms = "interaction"


class QuadraticSurface(PolynomialSurface):
    term_set = design_terms = "quadratic"
