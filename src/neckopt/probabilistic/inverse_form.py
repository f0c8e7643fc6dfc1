"""Inverse FORM (the performance measure approach, Tu, Choi & Park 1999, J. Mech. Des. 121:557):
the most probable point on the sphere ‖u‖ = β_t of the standard normal space where a response is
largest (its bound an upper one) or smallest, found by the advanced mean value iteration
u ← ±β_t ∇_u r / ‖∇_u r‖ (Wu et al. 1990), with the steps averaged when it oscillates (the
conjugate mean value idea of Youn, Choi & Park 2003).  The response there is the β_t-percentile
the bound must hold: P(r > bound) ≤ Φ(−β_t) ⟺ r(x*) ≤ bound, to first order."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import norm

from .distributions import quantiles


@dataclass
class InverseMPP:
    x: np.ndarray  # the point, physical units
    u: np.ndarray  # the point, standard normal space
    value: float  # the response there (the β_t-percentile)
    iterations: int
    converged: bool


def to_physical(marginals, u) -> np.ndarray:
    """x_i = F_i⁻¹(Φ(u_i)) (independent marginals: the Rosenblatt transform)."""
    return quantiles(marginals, norm.cdf(np.asarray(u, float))[None, :])[0]


def _dx_du(marginals, u, x) -> np.ndarray:
    """dx_i/du_i = φ(u_i) / f_i(x_i)."""
    return np.array([norm.pdf(ui) / max(m.computePDF(float(xi)), 1e-300) for m, ui, xi in zip(marginals, u, x)])


def inverse_mpp(
    value, gradient, marginals, beta: float, side: str = "upper", *, max_iterations: int = 50, tol: float = 1e-7
) -> InverseMPP:
    """``value(x) -> float`` and ``gradient(x) -> array`` of the response over the variables with
    ``marginals`` (a variable without scatter is left out by the caller); the point on
    ‖u‖ = ``beta`` where it is largest (``side`` upper) or smallest."""
    sign = 1.0 if side == "upper" else -1.0
    n = len(marginals)
    u = np.zeros(n)
    best = None
    prev_dir = None
    for k in range(1, max_iterations + 1):
        x = to_physical(marginals, u)
        g_u = np.asarray(gradient(x), float) * _dx_du(marginals, u, x)
        norm_g = float(np.linalg.norm(g_u))
        if norm_g == 0.0:  # the response does not vary: any point is the percentile
            return InverseMPP(x, u, float(value(x)), k, True)
        direction = sign * g_u / norm_g
        if prev_dir is not None and float(direction @ prev_dir) < 0:  # oscillating: average the steps
            direction = direction + prev_dir
            direction /= max(float(np.linalg.norm(direction)), 1e-300)
        u_new = beta * direction
        x_new = to_physical(marginals, u_new)
        v = float(value(x_new))
        if best is None or sign * v > sign * best.value:
            best = InverseMPP(x_new, u_new, v, k, False)
        if np.linalg.norm(u_new - u) < tol * max(beta, 1.0):
            return InverseMPP(x_new, u_new, v, k, True)
        prev_dir, u = direction, u_new
    return best
