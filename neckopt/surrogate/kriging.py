"""Kriging: scikit-learn's GaussianProcessRegressor on normalised inputs ([-1, 1] of the region)
and standardised outputs, optimiser restarts seeded.  The covariance is an anisotropic
squared-exponential (Gaussian) kernel plus a noise term — LS-OPT's Kriging correlation — or,
for a scalar, the sum of two such kernels when that has the larger log marginal likelihood
(model selection by the evidence, Rasmussen & Williams, *Gaussian Processes for Machine
Learning*, §5.4).  The sum lets the GP represent a response that is additive in groups of
parameters, e.g. Ishigami's f = g(x1, x3) + h(x2), which one product kernel blurs into spurious
interactions (Durrande et al. 2012, "Additive covariance kernels for high-dimensional Gaussian
process modeling").  Histories go through a reduced basis (PCA scores, one GP with a shared
plain kernel over all scores: the sum kernel's extra fit time is not spent per curve).
Leave-one-out residuals are analytic for the fitted hyper-parameters (Rasmussen & Williams
eq. 5.12: r_i = [K⁻¹y]_i / [K⁻¹]_ii)."""
from __future__ import annotations

import warnings

import numpy as np

from ._common import ScoreSurface

KERNELS = ("auto", "gaussian", "additive")


class KrigingSurface(ScoreSurface):
    """One GP per scalar; for a history one GP with a shared kernel over all its basis scores.

    ``kernel``: ``gaussian`` (one anisotropic SE kernel), ``additive`` (sum of two), ``auto``
    (scalars: the one of the two with the larger log marginal likelihood; histories: gaussian)."""

    # optimiser restarts (random starts in the log bounds, seeded): the sum kernel's likelihood
    # is multimodal (which component takes which parameters), so it gets more; a history's
    # shared plain kernel gets none (measured: same hyper-parameters on the benchmark curves)
    RESTARTS = {"gaussian": 3, "additive": 8, "history": 0}

    def __init__(self, seed=0, kernel: str = "auto", restarts: dict | None = None):
        if kernel not in KERNELS:
            raise ValueError(f"unknown Kriging kernel {kernel!r}; choose from {KERNELS}")
        self.seed, self.kernel, self.restarts = seed, kernel, {**self.RESTARTS, **(restarts or {})}

    def _fit_scores(self, Z, T):
        n = Z.shape[1]
        kinds = {"gaussian": ["gaussian"], "additive": ["additive"]}.get(self.kernel)
        if kinds is None:
            kinds = ["gaussian", "additive"] if self._single else ["gaussian"]
        seed = int(np.random.default_rng(self.seed).integers(2 ** 31))
        fits = [_fit_gp(_kernel(kind, n), Z, T[:, 0] if self._single else T,
                        self.restarts[kind if self._single else "history"], seed) for kind in kinds]
        self.gp = max(fits, key=lambda gp: gp.log_marginal_likelihood_value_)
        fitted = np.asarray(self.gp.predict(Z)).reshape(len(Z), -1)
        return fitted, _loo(self.gp).reshape(len(Z), -1)

    def _predict_scores(self, Z):
        """The GP mean k(z, X)ᵀ α, un-standardised — written out (the noise term does not enter
        k(z, X)) because the optimisers call it point by point and sklearn's ``predict`` spends
        ~10x longer validating its input than computing."""
        gp = self.gp
        k = sum(kk for _, _, kk in _se_cross(gp, Z))
        alpha = gp.alpha_.reshape(len(gp.X_train_), -1)
        return (k @ alpha) * np.atleast_1d(gp._y_train_std) + np.atleast_1d(gp._y_train_mean)

    def gradient(self, x):
        """Analytic: d/dz Σ_j Σ_i α_i c_j exp(-½ Σ_k ((z_k - z_ik)/ℓ_jk)²), times the output scale."""
        gp = self.gp
        z = self.region.to_unit(np.asarray(x, float))
        dk = np.zeros_like(gp.X_train_)
        for ell, d, k in _se_cross(gp, z[None, :]):
            dk -= k[0][:, None] * d[0] / ell                           # (N x n)
        alpha = gp.alpha_.reshape(len(dk), -1)                         # (N x outputs)
        std = np.atleast_1d(gp._y_train_std).astype(float)
        return self._to_outputs((alpha.T @ dk) * std[:, None] * (2.0 / self.region.width)[None, :])


def _kernel(kind, n):
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    def se(scale):
        return ConstantKernel(1.0, (1e-3, 1e3)) * RBF(scale * np.ones(n), (1e-2, 1e3))
    noise = WhiteKernel(1e-6, (1e-12, 1e-1))
    return se(1.0) + noise if kind == "gaussian" else se(1.0) + se(3.0) + noise


def _fit_gp(kernel, Z, T, restarts, seed):
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    gp = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=restarts, random_state=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return gp.fit(Z, T)


def _se_terms(kernel):
    """(constant, length scales) of every ConstantKernel * RBF product in a fitted sum kernel."""
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Product, Sum
    if isinstance(kernel, Sum):
        return _se_terms(kernel.k1) + _se_terms(kernel.k2)
    if isinstance(kernel, Product) and isinstance(kernel.k1, ConstantKernel) and isinstance(kernel.k2, RBF):
        return [(kernel.k1.constant_value, np.asarray(kernel.k2.length_scale, float))]
    return []                                                          # the noise term


def _se_cross(gp, Z):
    """Per squared-exponential term of the fitted kernel: its length scales, the scaled
    differences d = (z - x_i)/ℓ (M x N x n) and k(z, x_i) = c exp(-½ |d|²) (M x N)."""
    for c, ell in _se_terms(gp.kernel_):
        d = (Z[:, None, :] - gp.X_train_[None, :, :]) / ell
        yield ell, d, c * np.exp(-0.5 * np.sum(d * d, axis=2))


def _loo(gp) -> np.ndarray:
    """Leave-one-out residuals y_i - μ_{-i} of a fitted GP with its hyper-parameters fixed."""
    K = gp.kernel_(gp.X_train_)
    K[np.diag_indices_from(K)] += gp.alpha                              # the jitter fit() adds
    Kinv = np.linalg.inv(K)
    y = gp.y_train_.reshape(len(K), -1)                                # standardised targets
    return (Kinv @ y) / np.diag(Kinv)[:, None] * np.atleast_1d(gp._y_train_std)[None, :]
