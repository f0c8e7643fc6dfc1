"""Metamodel optimisers: ``asa``, ``lfopc`` and ``hybrid_sa`` (ASA then LFOPC, LS-OPT's Hybrid SA)."""
from __future__ import annotations

from .asa import asa
from .lfopc import lfop, lfopc
from .problem import OptimizeResult, Problem

METHODS = ("hybrid_sa", "asa", "lfopc")


def minimize(problem: Problem, method: str = "hybrid_sa", *, x0=None, rng=None,
             asa_options: dict | None = None, lfopc_options: dict | None = None) -> OptimizeResult:
    """Minimise ``problem`` with one of :data:`METHODS`; seeded and deterministic."""
    asa_options = dict(asa_options or {})
    lfopc_options = dict(lfopc_options or {})
    if method == "asa":
        return asa(problem, x0, rng=rng, **asa_options)
    if method == "lfopc":
        return lfopc(problem, x0, **lfopc_options)
    if method != "hybrid_sa":
        raise ValueError(f"unknown optimizer {method!r}; choose from {METHODS}")
    glob = asa(problem, x0, rng=rng, **asa_options)
    if not problem.smooth:
        # LFOPC follows gradients; on a rating (piecewise, with jumps where the best time shift
        # changes) finite differences mislead it and cost thousands of evaluations.
        glob.method = "hybrid_sa"
        glob.message += "; lfopc skipped: non-smooth objective"
        return glob
    loc = lfopc(problem, glob.x, **lfopc_options)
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


__all__ = ["minimize", "Problem", "OptimizeResult", "asa", "lfopc", "lfop", "METHODS"]
