"""The metamodel optimum of a problem with discrete variables (integer, listed values).

The continuous optimum comes first (any registered optimiser, the variables relaxed to their
bounds); then a discrete search on the metamodel, which is cheap: when the region holds at most
:data:`EXHAUSTIVE` combinations of allowed values, every one is evaluated (an exact discrete
search, up to the continuous variables held at the continuous optimum); otherwise the 2ᵈ
combinations of the allowed values just below and above the continuous optimum (LS-OPT's "nearest
discrete points").  The best by feasibility first, then objective, wins; its continuous variables
are then polished by LFOPC with the discrete ones held.
"""

from __future__ import annotations

import itertools

import numpy as np

from .problem import OptimizeResult, Problem

EXHAUSTIVE = 4096  # combinations evaluated one by one at most
FEASIBLE = 1e-6


def discrete_optimum(problem: Problem, x, levels, lfopc_options=None) -> tuple[np.ndarray, str]:
    """``(x, what was done)``: the best point whose discrete coordinates take allowed values;
    ``levels[k]`` the allowed values of variable ``k`` (``None``: continuous)."""
    x = np.asarray(x, float)
    discrete = [k for k, lv in enumerate(levels) if lv is not None]
    if not discrete:
        return x, ""
    allowed = []
    for k in discrete:
        lv = np.asarray(levels[k], float)
        inside = lv[(lv >= problem.lower[k] - 1e-12) & (lv <= problem.upper[k] + 1e-12)]
        allowed.append(inside if len(inside) else lv[[np.argmin(np.abs(lv - x[k]))]])
    total = float(np.prod([len(a) for a in allowed]))
    if total <= EXHAUSTIVE:
        combos, how = itertools.product(*allowed), f"all {int(total)} discrete combinations in the region"
    else:
        near = [
            np.unique(a[np.clip(np.searchsorted(a, x[k]) - np.array([1, 0]), 0, len(a) - 1)])
            for k, a in zip(discrete, allowed)
        ]
        combos, how = itertools.product(*near), "the combinations of the allowed values around the continuous optimum"
    best, best_key = None, None
    for combo in combos:
        cand = x.copy()
        cand[discrete] = combo
        u = (cand - problem.lower) / problem.width
        g = problem.g(u)
        viol = float(max(0.0, np.max(g))) if len(g) else 0.0
        key = (viol > FEASIBLE, viol if viol > FEASIBLE else 0.0, problem.f(u))
        if best_key is None or key < best_key:
            best, best_key = cand, key
    continuous = [k for k in range(len(x)) if levels[k] is None]
    if continuous:
        best = _polish(problem, best, continuous, lfopc_options)
    return best, f"discrete: best of {how}"


def _polish(problem, x, free, lfopc_options):
    """LFOPC on the variables ``free`` with the others held at ``x``."""
    from .lfopc import lfopc

    held = np.asarray(x, float)

    def full(z):
        out = held.copy()
        out[free] = z
        return out

    sub = Problem(
        lambda z: problem.fun(full(z)),
        problem.lower[free],
        problem.upper[free],
        grad=None if problem.grad is None else (lambda z: np.asarray(problem.grad(full(z)))[free]),
        constraints=None if problem.constraints is None else (lambda z: problem.constraints(full(z))),
        constraints_jac=None
        if problem.constraints_jac is None
        else (lambda z: np.atleast_2d(problem.constraints_jac(full(z)))[:, free]),
        smooth=problem.smooth,
    )
    r: OptimizeResult = lfopc(sub, held[free], **(lfopc_options or {}))
    if r.max_violation <= FEASIBLE or not problem.constraints:
        out = full(r.x)
        if problem.fun(out) <= problem.fun(held) or len(r.constraints) and r.max_violation <= FEASIBLE:
            return out
    return held
