"""The numbers of a Bayesian calibration (strategy ``bayes``): the likelihood of target curves,
the prior of the parameters, emcee's ensemble sampler run in blocks, ArviZ's diagnostics and the
posterior's summary.  Nothing here knows a study; :mod:`neckopt.strategy.bayes` builds these
from one.

Likelihood of one curve with residuals r (model − target at the target's n times) and, on an
emulator, its error's covariance E: diagonal (a variance v_i at each time), or — the history
emulator's, whose error is a combination Vᵀz of its k basis curves (orthonormal rows V, z ~ N(0,
diag d)) — of rank k, strongly correlated along the curve.  Taken as independent per sample the
latter would be counted n times over (a coherent error of one basis curve costs n·z²/(n·v) per
sample summed, not z²/d once), faking the certainty the emulator lacks; so the Gaussian is
written in the eigenbasis of σ²I + E (Woodbury): the k coordinates a = V r of variance σ² + d
and the rest, |r|² − |a|², of variance σ² (``_spectrum``):

* noise known (σ): Gaussian, log L = −½ [Σ_k a_k²/(σ² + d_k) + log 2π(σ² + d_k)
  + (|r|² − |a|²)/σ² + (n − k) log 2πσ²] (a per-sample E: a = r, d = v, k = n);
* noise unknown: σ marginalised under a log-uniform prior on [σ_lo, σ_hi] (Jeffreys' 1/σ,
  truncated so that it is proper when v > 0).  Without v the marginal is the Student-t form
  ∝ SSR^(−n/2) (Gelman et al., *Bayesian Data Analysis*, 3rd ed., §3.2), used as it is; with v
  it is integrated numerically in log σ (trapezoid rule: spectrally accurate for the smooth,
  decaying integrand).
* Correlated residuals: a curve sampled densely has residuals that are not independent.  The
  assumption is an AR(1) residual process; its n samples carry the information of
  n_eff = n (1 − ρ)/(1 + ρ) independent ones (the variance of the mean of an AR(1) series, e.g.
  Wilks, *Statistical Methods in the Atmospheric Sciences*, eq. 5.12), and the curve's
  log-likelihood is scaled by n_eff / n (a power likelihood; with unknown noise the marginal
  becomes ∝ SSR^(−n_eff/2)).  ρ is the residuals' lag-1 autocorrelation, clipped to [0, 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: an unknown noise's log-uniform prior spans these fractions of the curve's largest |value|
NOISE_PRIOR_RANGE = (1e-4, 10.0)
#: nodes of the quadrature over log σ (unknown noise with an emulator's variance)
QUADRATURE_NODES = (48, 128)  # coarse over the prior's range, fine around the peak
PEAK_SPAN = 4  # the fine nodes span this many coarse intervals each side of the peak


@dataclass
class CurveLikelihood:
    """One target curve in the likelihood: its target values, its noise (``None``: unknown) and
    the effective number of independent samples."""

    name: str
    y: np.ndarray
    sigma: float | None = None
    n_eff: float | None = None  # None: every sample independent

    def __post_init__(self):
        self.y = np.asarray(self.y, float)
        if self.n_eff is None:
            self.n_eff = float(len(self.y))
        peak = float(np.max(np.abs(self.y))) or 1.0
        self.sigma_range = (NOISE_PRIOR_RANGE[0] * peak, NOISE_PRIOR_RANGE[1] * peak)

    def log_likelihood(self, model, variance=None, components=None) -> np.ndarray:
        """log L of the model curves ``model`` (M x n, at the target's times) with an emulator's
        predictive ``variance``: (M x n) per sample, or with ``components`` (k x n, orthonormal
        rows) (M x k) along them (an error Vᵀz correlated along the curve, z ~ N(0, diag));
        None for simulated curves.  Returns (M,)."""
        r = np.atleast_2d(model) - self.y
        if self.sigma is not None:
            return gaussian_log_likelihood(r, self.sigma, variance, self.n_eff, components)
        return marginal_log_likelihood(r, variance, self.n_eff, self.sigma_range, components)


def _spectrum(r, v=None, components=None):
    """The residuals ``r`` (M x n) in the eigenbasis of their covariance σ²I + E (E the
    emulator's): ``(a2, d, q, rest)`` with a2 (M x m) the squared coordinates whose variance is
    σ² + d (d: M x m), and q (M,) the sum of squares of the ``rest`` coordinates, of variance σ².
    E diagonal (``v`` per sample): every sample its own coordinate.  E = Vᵀ diag(v) V with V =
    ``components`` orthonormal: the coordinates V r and the rest |r|² − |V r|² (by Woodbury's
    identity, rᵀ(σ²I + E)⁻¹r = q/σ² + Σ a²/(σ² + d) and log det = rest log σ² + Σ log(σ² + d))."""
    r = np.atleast_2d(r)
    M, n = r.shape
    if v is None:
        return np.zeros((M, 0)), np.zeros((M, 0)), np.sum(r * r, axis=1), n
    v = np.atleast_2d(np.asarray(v, float))
    if components is None:
        return r * r, np.broadcast_to(v, r.shape), np.zeros(M), 0
    V = np.atleast_2d(np.asarray(components, float))
    p = r @ V.T
    a2 = p * p
    q = np.maximum(np.sum(r * r, axis=1) - np.sum(a2, axis=1), 0.0)
    return a2, np.broadcast_to(v, a2.shape), q, n - V.shape[0]


def _log_gaussian(a2, d, q, rest, s2):
    """Σ log N of :func:`_spectrum`'s parts at noise variances ``s2`` (broadcast against the
    trailing axes of a2 and d, and against q)."""
    var = s2[..., None] + d
    out = -0.5 * np.sum(a2 / var + np.log(2 * np.pi * var), axis=-1)
    return out - 0.5 * (q / s2 + rest * np.log(2 * np.pi * s2))


def gaussian_log_likelihood(r, sigma, v=None, n_eff=None, components=None) -> np.ndarray:
    """Σ log N(r; 0, σ²I + E) per row of ``r``, scaled by n_eff / n; E the emulator's covariance
    (:func:`_spectrum`: ``v`` per sample, or along ``components``)."""
    r = np.atleast_2d(r)
    n = r.shape[1]
    a2, d, q, rest = _spectrum(r, v, components)
    ll = _log_gaussian(a2, d, q, rest, np.full(len(r), float(sigma) ** 2))
    return ll * ((n_eff if n_eff is not None else n) / n)


def marginal_log_likelihood(r, v=None, n_eff=None, sigma_range=(1e-12, 1e12), components=None) -> np.ndarray:
    """log ∫ L(σ)^(n_eff/n) p(σ) dσ with p log-uniform on ``sigma_range`` (its normalising
    constant left out: it is the same for every θ); L(σ) = N(r; 0, σ²I + E) (:func:`_spectrum`).
    Without an emulator's variance: −(n_eff/2) log SSR (the range taken as wide enough to hold the
    peak)."""
    r = np.atleast_2d(r)
    M, n = r.shape
    w = (n_eff if n_eff is not None else n) / n
    if v is None or not np.any(v):
        ssr = np.sum(r * r, axis=1)
        return -0.5 * w * n * np.log(np.maximum(ssr, 1e-300))
    a2, d, q, rest = _spectrum(r, v, components)
    lo, hi = np.log(sigma_range[0]), np.log(sigma_range[1])

    def log_integrand(u):  # u: (M x G) nodes in log σ
        return w * _log_gaussian(a2[:, None, :], d[:, None, :], q[:, None], rest, np.exp(2 * u))

    # coarse nodes over the prior's range, then fine ones over PEAK_SPAN coarse intervals each
    # side of the coarse maximum (the peak, ~1/√(2 n_eff) wide in log σ, lies there); the coarse
    # nodes inside moved onto the fine interval's start, so the spacing is even where the mass is
    coarse = np.broadcast_to(np.linspace(lo, hi, QUADRATURE_NODES[0]), (M, QUADRATURE_NODES[0]))
    fc = log_integrand(coarse)
    j = np.clip(np.argmax(fc, axis=1), PEAK_SPAN, QUADRATURE_NODES[0] - 1 - PEAK_SPAN)
    a, b = coarse[np.arange(M), j - PEAK_SPAN], coarse[np.arange(M), j + PEAK_SPAN]
    fine = a[:, None] + (b - a)[:, None] * np.linspace(0, 1, QUADRATURE_NODES[1])[None, :]
    moved = (coarse > a[:, None]) & (coarse < b[:, None])
    coarse = np.where(moved, a[:, None], coarse)
    fc = np.where(moved, fc[np.arange(M), j - PEAK_SPAN][:, None], fc)
    u = np.concatenate([coarse, fine], axis=1)
    f = np.concatenate([fc, log_integrand(fine)], axis=1)
    order = np.argsort(u, axis=1, kind="stable")
    u, f = np.take_along_axis(u, order, 1), np.take_along_axis(f, order, 1)
    # trapezoid rule in log σ (the log-uniform prior's density is flat there), in logs
    du = np.diff(u, axis=1)
    pair = np.logaddexp(f[:, 1:], f[:, :-1]) + np.log(np.maximum(du, 1e-300)) - np.log(2.0)
    pair = np.where(du > 0, pair, -np.inf)
    top = pair.max(axis=1, keepdims=True)
    return top[:, 0] + np.log(np.sum(np.exp(pair - top), axis=1))


def effective_count(residuals) -> float:
    """n (1 − ρ)/(1 + ρ), ρ the lag-1 autocorrelation of ``residuals`` clipped to [0, 1) (an
    AR(1) process's effective sample count); at least 1."""
    r = np.asarray(residuals, float)
    n = len(r)
    d = r - r.mean()
    den = float(d @ d)
    rho = float(d[1:] @ d[:-1]) / den if den > 0 and n > 2 else 0.0
    rho = min(max(rho, 0.0), 1.0 - 1.0 / n)
    return max(1.0, n * (1.0 - rho) / (1.0 + rho))


class Prior:
    """The parameters' prior: uniform on the bounds, or a parameter's ``distribution`` (around
    its start value, as everywhere in neckopt) truncated to its bounds.  ``marginals``: per
    parameter an OpenTURNS distribution or ``None`` (uniform)."""

    def __init__(self, lower, upper, marginals=None):
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.marginals = list(marginals) if marginals is not None else [None] * len(self.lower)

    def log_pdf(self, X) -> np.ndarray:
        """log p(x) up to a constant, −inf outside the bounds: (M,)."""
        X = np.atleast_2d(np.asarray(X, float))
        inside = np.all((X >= self.lower) & (X <= self.upper), axis=1)
        out = np.where(inside, 0.0, -np.inf)
        for i, m in enumerate(self.marginals):
            if m is not None and inside.any():
                import openturns as ot

                lp = np.asarray(m.computeLogPDF(ot.Sample(X[inside, i : i + 1]))).ravel()
                out[inside] += lp
        return out

    def draw(self, n: int, rng) -> np.ndarray:
        """``n`` points from the prior (a truncated distribution by rejection), from ``rng``."""
        rng = np.random.default_rng(rng)
        d = len(self.lower)
        X = rng.uniform(self.lower, self.upper, size=(n, d))
        for i, m in enumerate(self.marginals):
            if m is None:
                continue
            from .distributions import quantiles

            lo, hi = (float(m.computeCDF(b)) for b in (self.lower[i], self.upper[i]))
            X[:, i] = quantiles([m], (lo + (hi - lo) * rng.uniform(size=n))[:, None])[:, 0]
        return X


class EnsembleChain:
    """emcee's affine-invariant ensemble sampler (Goodman & Weare 2010; Foreman-Mackey et al.
    2013) advanced in blocks of steps, its random state seeded from ``seed`` (emcee draws from a
    numpy ``RandomState``; it is set through the sampler's ``random_state``).  ``log_prob`` takes
    (M x n) points and returns (M,): emcee's vectorised form, so one call is one batch of runs."""

    def __init__(self, log_prob, x0, seed: int):
        import emcee

        x0 = np.asarray(x0, float)
        self.sampler = emcee.EnsembleSampler(x0.shape[0], x0.shape[1], log_prob, vectorize=True)
        self.sampler.random_state = np.random.RandomState(seed).get_state()
        self.state = x0

    def advance(self, steps: int, restart: bool = False):
        """``steps`` more steps; ``restart``: the log-probabilities of the walkers are computed again
        first (the likelihood changed)."""
        import emcee

        if restart and isinstance(self.state, emcee.State):
            self.state = emcee.State(self.state.coords, random_state=self.state.random_state)
        self.state = self.sampler.run_mcmc(self.state, steps, skip_initial_state_check=True)
        return self.state

    @property
    def steps(self) -> int:
        return self.sampler.iteration

    def draws(self, burn: int):
        """``(samples (steps x walkers x n), log posterior (steps x walkers))`` after ``burn`` steps."""
        return self.sampler.get_chain(discard=burn), self.sampler.get_log_prob(discard=burn)

    @property
    def acceptance(self) -> float:
        return float(np.mean(self.sampler.acceptance_fraction))


def diagnostics(samples) -> dict:
    """Per parameter the rank-normalised split R-hat and the bulk and tail effective sample sizes
    (Vehtari et al. 2021, through ArviZ) of ``samples`` (steps x walkers x n), each walker taken
    as a chain: ``{"rhat": (n,), "ess_bulk": (n,), "ess_tail": (n,)}``."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ArviZ 0.x announces its 1.0 on import
        import arviz as az
    s = np.asarray(samples, float)
    out = {"rhat": [], "ess_bulk": [], "ess_tail": []}
    for i in range(s.shape[2]):
        x = np.ascontiguousarray(s[:, :, i].T)  # (chain, draw)
        out["rhat"].append(float(az.rhat(x)))
        out["ess_bulk"].append(float(az.ess(x, method="bulk")))
        out["ess_tail"].append(float(az.ess(x, method="tail")))
    return {k: np.array(v) for k, v in out.items()}


def converged(diag: dict, rhat_max: float, ess_min: float) -> tuple[bool, str]:
    """Whether every parameter has R-hat ≤ ``rhat_max`` and bulk and tail ESS ≥ ``ess_min``, and
    if not, what fails."""
    bad = []
    for i, (r, eb, et) in enumerate(zip(diag["rhat"], diag["ess_bulk"], diag["ess_tail"])):
        if not r <= rhat_max:
            bad.append(f"R-hat {r:.3f} > {rhat_max:g} (parameter {i + 1})")
        if not min(eb, et) >= ess_min:
            bad.append(f"ESS {min(eb, et):.0f} < {ess_min:g} (parameter {i + 1})")
    return not bad, "; ".join(bad)


def summary(samples, log_post, names, diag=None):
    """The posterior summary (pandas): per parameter mean, sd, 2.5/50/97.5 % quantiles, the MAP
    (the highest-posterior draw), R-hat and ESS; ``samples`` (steps x walkers x n)."""
    import pandas as pd

    flat = np.asarray(samples, float).reshape(-1, len(names))
    lp = np.asarray(log_post, float).ravel()
    x_map = flat[int(np.argmax(lp))]
    q = np.quantile(flat, [0.025, 0.5, 0.975], axis=0)
    table = pd.DataFrame(
        {
            "parameter": list(names),
            "mean": flat.mean(axis=0),
            "sd": flat.std(axis=0, ddof=1),
            "q2.5": q[0],
            "q50": q[1],
            "q97.5": q[2],
            "map": x_map,
        }
    )
    if diag is not None:
        table["rhat"], table["ess_bulk"], table["ess_tail"] = diag["rhat"], diag["ess_bulk"], diag["ess_tail"]
    return table


def predicted(response: str, predict) -> bool:
    """Whether ``response`` (``case.name``) belongs to a load case of ``predict``."""
    return "." in response and response.split(".", 1)[0] in predict


def likelihood_terms(composite, predict) -> list:
    """The composite's curve terms the likelihood is built from: those of no ``predict`` case."""
    return [t for t in composite.curve_terms if not predicted(t.response, predict)]
