"""``hybrid_sa``: LS-OPT's Hybrid SA — adaptive simulated annealing for the global search, then
LFOPC from its best point (lsopt-methods.md §3); reads the ``asa`` and ``lfopc`` blocks."""
from __future__ import annotations

from .asa import ASA
from .base import Optimizer
from .lfopc import LFOPC
from .problem import OptimizeResult


class HybridSA(Optimizer):
    @classmethod
    def minimize(cls, problem, x0, rng, options):
        glob = ASA.minimize(problem, x0, rng, options)
        if not problem.smooth:
            # LFOPC follows gradients; on a rating (piecewise, with jumps where the best time shift
            # changes) finite differences mislead it and cost thousands of evaluations.
            glob.method = "hybrid_sa"
            glob.message += "; lfopc skipped: non-smooth objective"
            return glob
        loc = LFOPC.minimize(problem, glob.x, rng, options)
        loc.nfev += glob.nfev
        loc.method = "hybrid_sa"
        loc.message = f"asa: {glob.message}; lfopc: {loc.message}"
        # keep the global result if the polish made things worse (it should not)
        if _merit(glob) < _merit(loc) - 1e-12 * max(1.0, abs(glob.fun)):
            glob.nfev = loc.nfev
            glob.method = "hybrid_sa"
            return glob
        return loc


def _merit(r: OptimizeResult) -> float:
    return r.fun + 1e6 * max(abs(r.fun), 1.0) * r.max_violation
