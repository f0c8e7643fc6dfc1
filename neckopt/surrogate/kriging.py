"""Kriging: scikit-learn's GaussianProcessRegressor with an anisotropic squared-exponential
kernel and a noise term, on normalised inputs ([-1, 1] of the region) and standardised outputs,
optimiser restarts seeded.  Histories go through a reduced basis (PCA scores, one GP each).
Leave-one-out residuals are analytic for the fitted hyper-parameters (Rasmussen & Williams,
*Gaussian Processes for Machine Learning*, eq. 5.12: r_i = [K⁻¹y]_i / [K⁻¹]_ii)."""
from __future__ import annotations

import numpy as np

from ._common import ScoreSurface


class KrigingSurface(ScoreSurface):
    """One GP per scalar; for a history one GP with a shared kernel over all its basis scores."""

    def __init__(self, seed=0, restarts: int = 3, history_restarts: int = 1, energy: float = 0.9999):
        self.seed, self.restarts, self.history_restarts, self.energy = seed, restarts, history_restarts, energy

    def _fit_scores(self, Z, T):
        import warnings

        from sklearn.exceptions import ConvergenceWarning
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
        n = Z.shape[1]
        kernel = ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.ones(n), (1e-2, 1e2)) + WhiteKernel(1e-6, (1e-12, 1e-1))
        restarts = self.restarts if self._single else self.history_restarts
        gp = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=restarts,
                                      random_state=int(np.random.default_rng(self.seed).integers(2 ** 31)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.gp = gp.fit(Z, T[:, 0] if self._single else T)
        fitted = np.asarray(self.gp.predict(Z)).reshape(len(Z), -1)
        return fitted, _loo(self.gp).reshape(len(Z), -1)

    def _predict_scores(self, Z):
        return self.gp.predict(Z)

    def gradient(self, x):
        """Analytic: d/dz Σ α_i c exp(-½ Σ_k ((z_k - z_ik)/ℓ_k)²), times the output scale."""
        gp = self.gp
        z = self.region.to_unit(np.asarray(x, float))
        c, ell = gp.kernel_.k1.k1.constant_value, np.asarray(gp.kernel_.k1.k2.length_scale, float)
        d = (z[None, :] - gp.X_train_) / ell
        k = c * np.exp(-0.5 * np.sum(d * d, axis=1))
        dk = -k[:, None] * d / ell                                    # (N x n)
        alpha = gp.alpha_.reshape(len(dk), -1)                         # (N x outputs)
        std = np.atleast_1d(gp._y_train_std).astype(float)
        return self._to_outputs((alpha.T @ dk) * std[:, None] * (2.0 / self.region.width)[None, :])


def _loo(gp) -> np.ndarray:
    """Leave-one-out residuals y_i - μ_{-i} of a fitted GP with its hyper-parameters fixed."""
    K = gp.kernel_(gp.X_train_)
    Kinv = np.linalg.inv(K)
    y = gp.y_train_.reshape(len(K), -1)                                # standardised targets
    return (Kinv @ y) / np.diag(Kinv)[:, None] * np.atleast_1d(gp._y_train_std)[None, :]
