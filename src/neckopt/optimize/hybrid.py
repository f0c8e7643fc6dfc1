"""``hybrid_sa``: LS-OPT's Hybrid SA — adaptive simulated annealing for the global search, then
LFOPC from its best point (docs/reference/lsopt-methods.md §3); reads the ``asa`` and ``lfopc`` blocks.

LFOPC is a penalty method: on an active constraint it ends a little outside, by about 1/μ_max
(2e-5 of the bound on a plain projection).  That point is moved back onto the constraints by
Gauss–Newton steps on the violated ones (Nocedal & Wright, *Numerical Optimization*, §18.5,
the feasibility restoration of SQP filter methods) before it is compared with ASA's point —
without it, the comparison's feasibility-first merit threw every polish on an active
constraint away and kept ASA's rougher point."""

from __future__ import annotations

import numpy as np

from .asa import ASA
from .base import Optimizer
from .lfopc import LFOPC
from .problem import OptimizeResult


class HybridSA(Optimizer):
    reads = ("asa", "lfopc")

    @classmethod
    def minimize(cls, problem, x0, rng, options):
        glob = ASA.minimize(problem, x0, rng, options)
        if not problem.smooth:
            # LFOPC follows gradients; on a rating (piecewise, with jumps where the best time shift
            # changes) finite differences mislead it and cost thousands of evaluations.
            glob.method = "hybrid_sa"
            glob.message += "; lfopc skipped: non-smooth objective"
            return glob
        loc = _restored(problem, LFOPC.minimize(problem, glob.x, rng, options))
        loc.nfev += glob.nfev
        loc.method = "hybrid_sa"
        loc.message = f"asa: {glob.message}; lfopc: {loc.message}"
        # keep the global result if the polish made things worse (it should not)
        if _merit(glob) < _merit(loc) - 1e-12 * max(1.0, abs(glob.fun)):
            glob.nfev = loc.nfev
            glob.method = "hybrid_sa"
            return glob
        return loc


def _restored(problem, r: OptimizeResult, steps: int = 8) -> OptimizeResult:
    """``r`` moved onto its violated constraints: u ← u − Jᵀ(JJᵀ)⁻¹ g over the violated ones (in the
    unit box, kept inside the bounds), until none is violated or ``steps`` are spent."""
    if not len(r.constraints) or r.max_violation <= 0:
        return r
    u = (np.asarray(r.x, float) - problem.lower) / problem.width
    for _ in range(steps):
        g = problem.g(u)
        bad = g > 0
        if not bad.any():
            break
        J = problem.dg(u)[bad]
        du = -J.T @ np.linalg.lstsq(J @ J.T, g[bad] * (1 + 1e-6) + 1e-12, rcond=None)[0]
        u = np.clip(u + du, 0.0, 1.0)
    g = problem.g(u)
    if np.max(g, initial=0.0) >= r.max_violation:  # no better: keep LFOPC's point
        return r
    r.x, r.fun, r.constraints = problem.x(u), problem.f(u), g
    r.feasible = bool(np.all(g <= 0))
    r.message += "; moved onto the active constraints"
    return r


def _merit(r: OptimizeResult) -> float:
    return r.fun + 1e6 * max(abs(r.fun), 1.0) * r.max_violation
