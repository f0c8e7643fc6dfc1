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

    def predictive_covariance(self, X):
        """``(C, f)``: the GP's posterior covariance of the latent function between the points ``X``
        (M x n) in its standardised units, C = k(Z, Z) − k(Z, X_t) K⁻¹ k(X_t, Z) (Rasmussen &
        Williams eq. 2.24; k without the fitted nugget), and per output sample the factor f_j that
        makes the variance of sample j at point a equal to C_aa f_j: the scores share the kernel
        and are modelled independently, so f_j = Σ_k s_k² V_kj² (s_k the score's standard
        deviation, V the basis)."""
        from scipy.linalg import solve_triangular
        gp = self.gp
        Z = self.region.to_unit(np.atleast_2d(np.asarray(X, float)))
        v = solve_triangular(gp.L_, gp.kernel_(gp.X_train_, Z), lower=True, check_finite=False)
        prior = sum(c * np.exp(-0.5 * np.sum(((Z[:, None, :] - Z[None, :, :]) / ell) ** 2, axis=2))
                    for c, ell in _se_terms(gp.kernel_))            # the nugget left out: no run removes it
        C = prior - v.T @ v
        s2 = np.atleast_1d(gp._y_train_std).astype(float) ** 2
        f = s2 if self._single else s2 @ self.basis.components ** 2
        return C, f

    def predict_with_variance(self, X):
        """``(mean, variance)`` at the points ``X`` (M x n): (M,) each for a scalar, (M x P) for a
        history (the variance of each sample, from :meth:`predictive_covariance`'s diagonal)."""
        gp = self.gp
        if getattr(self, "_L_inv_of", None) is not gp.L_:     # L⁻¹ once: a sampler asks thousands of times
            from scipy.linalg import solve_triangular
            self._L_inv = solve_triangular(gp.L_, np.eye(len(gp.L_)), lower=True, check_finite=False)
            self._L_inv_of = gp.L_
        Z = self.region.to_unit(np.atleast_2d(np.asarray(X, float)))
        k = sum(kk for _, _, kk in _se_cross(gp, Z))                    # k(Z, X_t): the nugget is not in it
        std = np.atleast_1d(gp._y_train_std).astype(float)
        T = (k @ gp.alpha_.reshape(len(gp.X_train_), -1)) * std + np.atleast_1d(gp._y_train_mean)
        v = self._L_inv @ k.T
        c = np.clip(gp.kernel_.diag(Z) - np.einsum("ij,ij->j", v, v), 0.0, None)
        if self._single:
            return T[:, 0], c * std[0] ** 2
        return self.basis.expand(T), c[:, None] * (std ** 2 @ self.basis.components ** 2)[None, :]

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
    gp = _gp_class()(kernel, normalize_y=True, n_restarts_optimizer=restarts, random_state=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return gp.fit(Z, T)


def fit_objective_gp(Z, y, seed=0):
    """A GP of one output ``y`` at normalised points ``Z`` with the plain kernel (anisotropic SE
    plus noise), the way :class:`KrigingSurface` fits one: what the expected-improvement infill
    models the objective values with (``predict(Z, return_std=True)`` gives mean and SD)."""
    return _fit_gp(_kernel("gaussian", Z.shape[1]), np.asarray(Z, float), np.asarray(y, float),
                   KrigingSurface.RESTARTS["gaussian"], int(np.random.default_rng(seed).integers(2 ** 31)))


_GP_CLASS = None


def _gp_class():
    """scikit-learn's GaussianProcessRegressor with the log marginal likelihood of this module's
    kernels written out (:func:`se_log_marginal_likelihood`); built on first use, so importing
    neckopt does not import scikit-learn."""
    global _GP_CLASS
    if _GP_CLASS is None:
        from sklearn.gaussian_process import GaussianProcessRegressor

        class SEGaussianProcess(GaussianProcessRegressor):
            """The hyper-parameter search calls the likelihood some hundred times a fit; sklearn's
            kernel objects spend most of each call on bookkeeping (cloning, theta packing), so
            for a given ``theta`` the value and gradient come from the closed form instead —
            the same numbers (tests/test_surrogate.py compares them), several times faster."""

            def log_marginal_likelihood(self, theta=None, eval_gradient=False, clone_kernel=True):
                if theta is None:
                    return super().log_marginal_likelihood(theta, eval_gradient, clone_kernel)
                X = self.X_train_
                if getattr(self, "_d2_of", None) is not X:
                    self._d2, self._d2_of = (X[:, None, :] - X[None, :, :]) ** 2, X
                return se_log_marginal_likelihood(theta, self._d2, self.y_train_, self.alpha, eval_gradient)
        _GP_CLASS = SEGaussianProcess
    return _GP_CLASS


def se_log_marginal_likelihood(theta, d2, y, jitter, eval_gradient=False):
    """log p(y | θ) of a GP with covariance Σ_j c_j exp(-½ Σ_k d_k²/ℓ_jk²) + σ² δ (+ ``jitter``
    on the diagonal), and its gradient in θ = [log c_1, log ℓ_1.., log c_2, log ℓ_2.., log σ²]
    (scikit-learn's order for ``_kernel``'s sums); ``d2``: the squared differences of the
    training inputs (N x N x n), ``y``: the standardised targets (N or N x m, outputs summed).
    Rasmussen & Williams, *Gaussian Processes for Machine Learning*, eqs. 2.30 and 5.9:
    ∂/∂θ = ½ tr((ααᵀ − K⁻¹) ∂K/∂θ)."""
    from scipy.linalg import cho_solve, cholesky
    theta = np.asarray(theta, float)
    N, n = d2.shape[0], d2.shape[2]
    per = n + 1
    K = np.zeros((N, N))
    dK = []
    for j in range((len(theta) - 1) // per):
        c, ell2 = np.exp(theta[j * per]), np.exp(2.0 * theta[j * per + 1:(j + 1) * per])
        S = d2 / ell2
        E = c * np.exp(-0.5 * S.sum(axis=2))
        K += E
        if eval_gradient:
            dK.append(E)
            dK.extend(E * S[:, :, k] for k in range(n))
    noise = np.exp(theta[-1])
    K[np.diag_indices(N)] += noise + jitter
    try:
        L = cholesky(K, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return (-np.inf, np.zeros_like(theta)) if eval_gradient else -np.inf
    Y = y.reshape(N, -1)
    a = cho_solve((L, True), Y, check_finite=False)
    lml = float(np.sum(-0.5 * np.einsum("ik,ik->k", Y, a) - np.log(np.diag(L)).sum() - 0.5 * N * np.log(2 * np.pi)))
    if not eval_gradient:
        return lml
    W = a @ a.T - Y.shape[1] * cho_solve((L, True), np.eye(N), check_finite=False)
    grad = [0.5 * float(np.sum(W * G)) for G in dK] + [0.5 * noise * float(np.trace(W))]
    return lml, np.array(grad)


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
