"""Kriging: scikit-learn's GaussianProcessRegressor on normalised inputs ([-1, 1] of the region)
and standardised outputs, optimiser restarts seeded.  The covariance is an anisotropic
correlation plus a noise term (the nugget) — by default the squared-exponential (Gaussian)
correlation, LS-OPT's Kriging correlation; Matérn ν = 3/2 or 5/2 as Dakota and LS-OPT offer
(Rasmussen & Williams, *Gaussian Processes for Machine Learning*, eq. 4.17) — or, for a scalar,
the sum of two such kernels when that has the larger log marginal likelihood (model selection by
the evidence, Rasmussen & Williams §5.4).  The sum lets the GP represent a response that is
additive in groups of parameters, e.g. Ishigami's f = g(x1, x3) + h(x2), which one product
kernel blurs into spurious interactions (Durrande et al. 2012, "Additive covariance kernels for
high-dimensional Gaussian process modeling").  The trend is the outputs' mean (constant) or a
least-squares linear function of the inputs, whose residuals the GP models (regression-kriging,
Hengl et al. 2007, "About regression-kriging"; universal Kriging as in DACE estimates the trend
by generalised least squares instead).  Histories go through a reduced basis (PCA scores, one GP
with a shared plain kernel over all scores: the sum kernel's extra fit time is not spent per
curve).  Leave-one-out residuals are analytic for the fitted hyper-parameters (Rasmussen &
Williams eq. 5.12: r_i = [K⁻¹y]_i / [K⁻¹]_ii), with a linear trend refitted without the point."""

from __future__ import annotations

import warnings
from types import SimpleNamespace
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ..registry import Options
from ._common import ScoreSurface

STRUCTURES = ("auto", "single", "additive")
#: the correlation families and their Matérn ν (the Gaussian is the limit ν → ∞)
NU = {"gaussian": np.inf, "matern32": 1.5, "matern52": 2.5}


class KrigingOptions(Options):
    """Options of the Kriging surfaces (surface: kriging): correlation, trend and nugget, as LS-OPT and Dakota offer"""

    kernel: Literal["gaussian", "matern32", "matern52"] = Field(
        "gaussian",
        description="the correlation: gaussian (squared exponential), matern32 or matern52 (Matérn "
        "ν = 3/2, 5/2: rougher responses), each with a length scale per parameter",
    )
    trend: Literal["constant", "linear"] = Field(
        "constant",
        description="what the GP models the deviations from: the mean (constant) or a least-squares "
        "linear function of the parameters (linear)",
    )
    nugget: Literal["fitted"] | Annotated[float, Field(ge=0, le=1)] = Field(
        "fitted",
        description="the noise variance as a fraction of the output's variance: fitted (by maximum "
        "likelihood, 1e-12 to 0.1) or a fixed value (0: interpolate the runs)",
    )


class KrigingSurface(ScoreSurface):
    """One GP per scalar; for a history one GP with a shared kernel over all its basis scores.

    ``kernel``, ``trend``, ``nugget``: :class:`KrigingOptions`.  ``structure``: ``single`` (one
    anisotropic kernel), ``additive`` (sum of two), ``auto`` (scalars: the one of the two with
    the larger log marginal likelihood; histories: single)."""

    Options = KrigingOptions
    options_key = "kriging"

    # optimiser restarts (random starts in the log bounds, seeded): the sum kernel's likelihood
    # is multimodal (which component takes which parameters), so it gets more; a history's
    # shared plain kernel gets none (measured: same hyper-parameters on the benchmark curves)
    RESTARTS = {"single": 3, "additive": 8, "history": 0}

    def __init__(
        self,
        seed=0,
        kernel: str = "gaussian",
        trend: str = "constant",
        nugget="fitted",
        structure: str = "auto",
        restarts: dict | None = None,
    ):
        KrigingOptions(kernel=kernel, trend=trend, nugget=nugget)  # a ValueError names a bad one
        if structure not in STRUCTURES:
            raise ValueError(f"unknown Kriging structure {structure!r}; choose from {STRUCTURES}")
        self.seed, self.kernel, self.trend, self.nugget = seed, kernel, trend, nugget
        self.structure, self.restarts = structure, {**self.RESTARTS, **(restarts or {})}

    def _fit_scores(self, Z, T):
        n = Z.shape[1]
        kinds = {"single": ["single"], "additive": ["additive"]}.get(self.structure)
        if kinds is None:
            kinds = ["single", "additive"] if self._single else ["single"]
        seed = int(np.random.default_rng(self.seed).integers(2**31))
        F = _trend_basis(Z) if self.trend == "linear" else None
        self.beta = None if F is None else np.linalg.lstsq(F, T, rcond=None)[0]
        R = T if F is None else T - F @ self.beta  # what the GP models
        fits = [
            _fit_gp(
                _kernel(kind, n, self.kernel, self.nugget),
                Z,
                R[:, 0] if self._single else R,
                self.restarts[kind if self._single else "history"],
                seed,
            )
            for kind in kinds
        ]
        self.gp = max(fits, key=lambda gp: gp.log_marginal_likelihood_value_)
        fitted = np.asarray(self.gp.predict(Z)).reshape(len(Z), -1)
        if F is None:
            return fitted, _loo(self.gp).reshape(len(Z), -1)
        return fitted + F @ self.beta, _loo_with_trend(self.gp, F, T)

    def _predict_scores(self, Z):
        """The GP mean k(z, X)ᵀ α, un-standardised, plus the trend — written out (the noise term
        does not enter k(z, X)) because the optimisers call it point by point and sklearn's
        ``predict`` spends ~10x longer validating its input than computing."""
        gp = self.gp
        k = sum(kk for _, _, kk, _ in _cross(gp, Z))
        alpha = gp.alpha_.reshape(len(gp.X_train_), -1)
        out = (k @ alpha) * np.atleast_1d(gp._y_train_std) + np.atleast_1d(gp._y_train_mean)
        return out if self.beta is None else out + _trend_basis(Z) @ self.beta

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
        at_z = SimpleNamespace(kernel_=gp.kernel_, X_train_=Z)  # k(Z, Z), of any kernel
        prior = sum(kk for _, _, kk, _ in _cross(at_z, Z))  # the nugget left out: no run removes it
        C = prior - v.T @ v
        s2 = np.atleast_1d(gp._y_train_std).astype(float) ** 2
        f = s2 if self._single else s2 @ self.basis.components**2
        return C, f

    def predict_with_variance(self, X):
        """``(mean, variance)`` at the points ``X`` (M x n): (M,) each for a scalar, (M x P) for a
        history (the variance of each sample, from :meth:`predictive_covariance`'s diagonal)."""
        mean, c, s2 = self._mean_and_latent_variance(X)
        if self._single:
            return mean, c * s2[0]
        return mean, c[:, None] * (s2 @ self.basis.components**2)[None, :]

    def predict_with_score_variance(self, X):
        """A history's ``(mean (M x P), variance (M x k))``: the emulator's error of the curve at
        a point is Vᵀz, V = ``basis.components`` (k x P, orthonormal rows), z ~ N(0, diag(variance))
        — the scores' GPs share one kernel and are independent, so the error is correlated along
        the curve (of rank k), which :meth:`predict_with_variance`'s per-sample variances omit."""
        mean, c, s2 = self._mean_and_latent_variance(X)
        return mean, c[:, None] * s2[None, :]

    def _mean_and_latent_variance(self, X):
        """The prediction at ``X`` (M x n), the GP's latent variance there in standardised units
        (M,; Rasmussen & Williams eq. 2.26, the nugget left out) and the outputs' variances s²."""
        gp = self.gp
        if getattr(self, "_L_inv_of", None) is not gp.L_:  # once per fit: a sampler asks thousands of times
            from scipy.linalg import solve_triangular

            self._L_inv = solve_triangular(gp.L_, np.eye(len(gp.L_)), lower=True, check_finite=False)
            self._L_inv_of = gp.L_
            self._prior_variance = float(gp.kernel_.diag(gp.X_train_[:1])[0])  # stationary: one value
            self._alpha = gp.alpha_.reshape(len(gp.X_train_), -1)
        Z = self.region.to_unit(np.atleast_2d(np.asarray(X, float)))
        k = sum(kk for _, _, kk, _ in _cross(gp, Z))  # k(Z, X_t): the nugget is not in it
        std = np.atleast_1d(gp._y_train_std).astype(float)
        T = (k @ self._alpha) * std + np.atleast_1d(gp._y_train_mean)
        if self.beta is not None:  # the linear trend
            T = T + _trend_basis(Z) @ self.beta
        v = self._L_inv @ k.T
        c = np.clip(self._prior_variance - np.einsum("ij,ij->j", v, v), 0.0, None)
        return (T[:, 0] if self._single else self.basis.expand(T)), c, std**2

    def gradient(self, x):
        """Analytic: d/dz Σ_j Σ_i α_i k_j(z, z_i), times the output scale, plus the trend's slope;
        dk/dz_k = -g(r) d_k/ℓ_k with g = k for the Gaussian, c·3 e^{-√3 r} for Matérn 3/2 and
        c·(5/3)(1 + √5 r) e^{-√5 r} for Matérn 5/2 (r = |d|, d = (z - z_i)/ℓ)."""
        gp = self.gp
        z = self.region.to_unit(np.asarray(x, float))
        dk = np.zeros_like(gp.X_train_)
        for ell, d, _, g in _cross(gp, z[None, :]):
            dk -= g[0][:, None] * d[0] / ell  # (N x n)
        alpha = gp.alpha_.reshape(len(dk), -1)  # (N x outputs)
        std = np.atleast_1d(gp._y_train_std).astype(float)
        G = (alpha.T @ dk) * std[:, None]
        if self.beta is not None:
            G = G + self.beta[1:].T
        return self._to_outputs(G * (2.0 / self.region.width)[None, :])


def _trend_basis(Z):
    """The linear trend's regressors [1, z_1 … z_n] at normalised points (M x (n + 1))."""
    return np.column_stack([np.ones(len(Z)), Z])


def _kernel(kind, n, shape: str = "gaussian", nugget="fitted"):
    """``single``: c·ρ(d) + nugget; ``additive``: c₁·ρ(d/ℓ₁) + c₂·ρ(d/ℓ₂) + nugget, with ρ the
    ``shape``'s correlation and ℓ a length scale per input."""
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel

    def term(scale):
        ell = scale * np.ones(n)
        rho = RBF(ell, (1e-2, 1e3)) if shape == "gaussian" else Matern(ell, (1e-2, 1e3), nu=NU[shape])
        return ConstantKernel(1.0, (1e-3, 1e3)) * rho

    noise = WhiteKernel(1e-6, (1e-12, 1e-1)) if nugget == "fitted" else WhiteKernel(float(nugget), "fixed")
    return term(1.0) + noise if kind == "single" else term(1.0) + term(3.0) + noise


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
    return _fit_gp(
        _kernel("single", Z.shape[1]),
        np.asarray(Z, float),
        np.asarray(y, float),
        KrigingSurface.RESTARTS["single"],
        int(np.random.default_rng(seed).integers(2**31)),
    )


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
            for a given ``theta`` the value and gradient of a squared-exponential kernel come
            from the closed form instead — the same numbers (tests/test_metamodels.py compares
            them), several times faster.  Matérn kernels take sklearn's own."""

            def fit(self, X, y):
                self._closed = _closed_form(self.kernel)
                return super().fit(X, y)

            def log_marginal_likelihood(self, theta=None, eval_gradient=False, clone_kernel=True):
                closed = getattr(self, "_closed", None)
                if theta is None or closed is None:
                    return super().log_marginal_likelihood(theta, eval_gradient, clone_kernel)
                X = self.X_train_
                if getattr(self, "_d2_of", None) is not X:
                    self._d2, self._d2_of = squared_differences(X), X
                return se_log_marginal_likelihood(
                    theta, self._d2, self.y_train_, self.alpha, eval_gradient, noise=closed[1]
                )

        _GP_CLASS = SEGaussianProcess
    return _GP_CLASS


def se_log_marginal_likelihood(theta, d2, y, jitter, eval_gradient=False, noise=None):
    """log p(y | θ) of a GP with covariance Σ_j c_j exp(-½ Σ_k d_k²/ℓ_jk²) + σ² δ (+ ``jitter``
    on the diagonal), and its gradient in θ = [log c_1, log ℓ_1.., log c_2, log ℓ_2.., log σ²]
    (scikit-learn's order for ``_kernel``'s sums; without log σ² when ``noise`` fixes σ²);
    ``d2``: the squared differences of the training inputs, an N x N matrix per input
    (n x N x N, :func:`squared_differences`), ``y``: the standardised targets (N or N x m, outputs
    summed).  Rasmussen & Williams, *Gaussian Processes for Machine Learning*, eqs. 2.30 and 5.9:
    ∂/∂θ = ½ tr((ααᵀ − K⁻¹) ∂K/∂θ).  The factorisation and solves call LAPACK's potrf and potrs
    as scipy's ``cholesky`` and ``cho_solve`` do (the same numbers, without their checks, which
    cost as much as the solves at these sizes)."""
    from scipy.linalg.lapack import dpotrf, dpotrs

    theta = np.asarray(theta, float)
    n, N = d2.shape[0], d2.shape[1]
    per = n + 1
    K = np.zeros((N, N))
    dK = []
    fitted_noise = noise is None
    for j in range((len(theta) - fitted_noise) // per):
        c, ell2 = np.exp(theta[j * per]), np.exp(2.0 * theta[j * per + 1 : (j + 1) * per])
        S = d2 / ell2[:, None, None]
        E = c * np.exp(-0.5 * S.sum(axis=0))
        K += E
        if eval_gradient:
            dK.append(E)
            dK.extend(E * S[k] for k in range(n))
    if fitted_noise:
        noise = np.exp(theta[-1])
    K[np.diag_indices(N)] += noise + jitter
    L, info = dpotrf(K, lower=1, clean=1)
    if info != 0:  # not positive definite
        return (-np.inf, np.zeros_like(theta)) if eval_gradient else -np.inf
    Y = y.reshape(N, -1)
    a = dpotrs(L, Y, lower=1)[0]
    lml = float(np.sum(-0.5 * np.einsum("ik,ik->k", Y, a) - np.log(np.diag(L)).sum() - 0.5 * N * np.log(2 * np.pi)))
    if not eval_gradient:
        return lml
    W = a @ a.T - Y.shape[1] * dpotrs(L, np.eye(N), lower=1)[0]
    grad = [0.5 * float(np.sum(W * G)) for G in dK] + ([0.5 * noise * float(np.trace(W))] if fitted_noise else [])
    return lml, np.array(grad)


def squared_differences(X):
    """(X_ik − X_jk)² arranged for :func:`se_log_marginal_likelihood`: one N x N matrix per input k
    (n x N x N), so the sum over inputs adds whole matrices."""
    Xt = np.asarray(X, float).T
    return (Xt[:, :, None] - Xt[:, None, :]) ** 2


def _closed_form(kernel):
    """``("se", None)`` for a sum of ConstantKernel * RBF terms plus a fitted WhiteKernel,
    ``("se", σ²)`` with a fixed one: the kernels whose likelihood has the closed form of
    :func:`se_log_marginal_likelihood`; ``None`` for any other (Matérn)."""
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Product, Sum, WhiteKernel

    parts, todo = [], [kernel]
    while todo:
        k = todo.pop()
        if isinstance(k, Sum):
            todo += [k.k2, k.k1]
        else:
            parts.append(k)
    noise = [k for k in parts if isinstance(k, WhiteKernel)]
    se = [k for k in parts if isinstance(k, Product) and isinstance(k.k1, ConstantKernel) and isinstance(k.k2, RBF)]
    if len(noise) != 1 or len(se) + 1 != len(parts) or parts[-1] is not noise[0]:
        return None
    return "se", (noise[0].noise_level if noise[0].hyperparameter_noise_level.fixed else None)


def _terms(kernel):
    """(constant, length scales, ν) of every ConstantKernel * RBF or Matern product in a fitted
    sum kernel (ν = inf for the RBF)."""
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, Product, Sum

    if isinstance(kernel, Sum):
        return _terms(kernel.k1) + _terms(kernel.k2)
    if isinstance(kernel, Product) and isinstance(kernel.k1, ConstantKernel) and isinstance(kernel.k2, (RBF, Matern)):
        nu = kernel.k2.nu if isinstance(kernel.k2, Matern) else np.inf
        return [(kernel.k1.constant_value, np.asarray(kernel.k2.length_scale, float), nu)]
    return []  # the noise term


def _cross(gp, Z):
    """Per correlation term of the fitted kernel: its length scales, the scaled differences
    d = (z - x_i)/ℓ (M x N x n), k(z, x_i) (M x N) and g with dk/dz_k = -g d_k/ℓ_k (M x N)."""
    cached = getattr(gp, "_neckopt_terms", None)  # parsed once per fitted kernel
    if cached is None or cached[0] is not gp.kernel_:
        cached = (gp.kernel_, _terms(gp.kernel_))
        gp._neckopt_terms = cached
    for c, ell, nu in cached[1]:
        d = (Z[:, None, :] - gp.X_train_[None, :, :]) / ell
        if nu == np.inf:
            k = c * np.exp(-0.5 * np.sum(d * d, axis=2))
            yield ell, d, k, k
            continue
        r = np.sqrt(np.sum(d * d, axis=2))
        if nu == 1.5:
            e = c * np.exp(-np.sqrt(3.0) * r)
            yield ell, d, (1.0 + np.sqrt(3.0) * r) * e, 3.0 * e
        else:  # ν = 5/2
            e = c * np.exp(-np.sqrt(5.0) * r)
            yield ell, d, (1.0 + np.sqrt(5.0) * r + 5.0 / 3.0 * r * r) * e, 5.0 / 3.0 * (1.0 + np.sqrt(5.0) * r) * e


def _loo(gp) -> np.ndarray:
    """Leave-one-out residuals y_i - μ_{-i} of a fitted GP with its hyper-parameters fixed."""
    K = gp.kernel_(gp.X_train_)
    K[np.diag_indices_from(K)] += gp.alpha  # the jitter fit() adds
    Kinv = np.linalg.inv(K)
    y = gp.y_train_.reshape(len(K), -1)  # standardised targets
    return (Kinv @ y) / np.diag(Kinv)[:, None] * np.atleast_1d(gp._y_train_std)[None, :]


def _loo_with_trend(gp, F, T) -> np.ndarray:
    """Leave-one-out residuals of regression-kriging: for each point the linear trend refitted
    without it (β₋ᵢ by least squares), and the GP, with its hyper-parameters fixed, predicting the
    point's residual from the others': y_i - f_iβ₋ᵢ - μ₋ᵢ = [K⁻¹r⁽ⁱ⁾]_i / [K⁻¹]_ii for the
    standardised residuals r⁽ⁱ⁾ = (y - Fβ₋ᵢ - m)/s (Rasmussen & Williams eq. 5.12)."""
    K = gp.kernel_(gp.X_train_)
    K[np.diag_indices_from(K)] += gp.alpha
    Kinv = np.linalg.inv(K)
    T = T.reshape(len(K), -1)
    mean, std = np.atleast_1d(gp._y_train_mean), np.atleast_1d(gp._y_train_std)
    out = np.empty_like(T, dtype=float)
    for i in range(len(T)):
        keep = np.arange(len(T)) != i
        beta = np.linalg.lstsq(F[keep], T[keep], rcond=None)[0]
        r = (T - F @ beta - mean) / std
        out[i] = (Kinv[i] @ r) / Kinv[i, i] * std
    return out
