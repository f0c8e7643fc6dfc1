"""LFOPC: Snyman's leap-frog dynamic-trajectory method with the three-phase penalty.

Sources (recalled, [R]; none of the texts was available — docs/reference/lsopt-methods.md §3.2): Snyman, Appl.
Math. Modelling 6 (1982) 449 and 7 (1983) 216 (LFOP1(b)); Snyman, Comput. Math. Appl. 40 (2000)
1085 (LFOPC).  Minimisation as the motion of a unit mass in the potential ``P``: leap-frog steps
``v ← v + a Δt``, ``x ← x + v Δt`` with ``a = -∇P``; when the kinetic energy drops the particle is
moved back to the midpoint and its velocity damped; the step length is capped at ``δ``; the time
step grows while successive accelerations agree.  Penalty
``P = f + μ Σ max(0, g_j)²`` (bounds are constraints too).  Phase 0 with ``μ``, phase 1 with
``mumax``, phase 2 moves onto the active set of phase 1 by minimising ``Σ_active g_j²``.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from ..registry import Options
from .base import Optimizer
from .problem import OptimizeResult, Problem


class LFOPCOptions(Options):
    """Snyman's LFOPC options (LS-OPT names; defaults as recalled, [R])."""

    mu: float = Field(1e2, gt=0, le=1e15, description="initial penalty on constraint violations")
    mumax: float = Field(1e4, gt=0, le=1e15, description="final penalty")
    xtol: float = Field(1e-8, gt=0, lt=1, description="stop when a step is shorter than this (normalised)")
    eg: float = Field(1e-5, gt=0, lt=1, description="stop when the gradient norm is below this")
    delt: float | None = Field(None, gt=0, le=1e3, description="maximum step in normalised units")
    steps: int = Field(10000, ge=10, le=10_000_000, description="at most this many steps")


class LFOPC(Optimizer):
    Options = LFOPCOptions
    options_key = "lfopc"

    @classmethod
    def minimize(cls, problem, x0, rng, options):
        return lfopc(problem, x0, **cls.block(options, "lfopc", LFOPCOptions).model_dump())


def _norm(v) -> float:
    """``np.linalg.norm`` of a vector, the same number (its sqrt of ``v.dot(v)``) without its
    per-call cost: four a leap-frog step."""
    return math.sqrt(v.dot(v))


def lfop(grad, x0, *, dt=0.5, delta=None, m=3, delta1=1e-3, eg=1e-5, xtol=1e-8, steps=10000):
    """The unconstrained leap-frog core (LFOP1(b), Snyman & Wilke 2005, alg. 6.2) on a gradient
    function; returns (x, steps)."""
    x = np.asarray(x0, float).copy()
    n = len(x)
    delta = 0.1 * np.sqrt(n) if delta is None else delta
    a = -grad(x)
    if _norm(a) <= eg:
        return x, 0
    dt = min(dt, float(np.sqrt(delta / _norm(a))))  # first step at most delta/2
    v = 0.5 * a * dt
    x_prev, v_prev = x.copy(), v.copy()
    p, s, i = 1.0, 0, 0
    k = 0
    while k < steps:
        vn = _norm(v)
        if vn * dt < delta:  # free step: grow the time step
            p += delta1
            dt *= p
        else:  # step limited to delta
            v = v * (delta / (dt * vn))
        if s >= m:  # accelerations keep reversing: halve dt
            dt *= 0.5
            s = 0
            x = 0.5 * (x + x_prev)
            v = 0.25 * (v + v_prev)
        x_prev, v_prev = x, v
        x = x + v * dt
        while k < steps:
            k += 1
            a_new = -grad(x)
            v_new = v + a_new * dt
            if a_new @ a > 0:
                s = 0
            else:
                s += 1
                p = 1.0
            a = a_new
            if _norm(a) <= eg or _norm(x - x_prev) < xtol:
                return x, k
            if _norm(v_new) > _norm(v):
                i = 0
                v = v_new
                break
            # kinetic energy fell: back to the midpoint, damp (or kill) the velocity
            x = 0.5 * (x + x_prev)
            i += 1
            if i <= m:
                v = 0.25 * (v_new + v)
            else:
                v = np.zeros(n)
                i = 0
    return x, k


def lfopc(
    problem: Problem, x0=None, *, mu=1e2, mumax=1e4, xtol=1e-8, eg=1e-5, delt=None, steps=10000, f_scale=None
) -> OptimizeResult:
    """Constrained minimisation of ``problem`` from ``x0`` (physical units) by LFOPC."""
    n = problem.n
    u0 = np.full(n, 0.5) if x0 is None else np.clip((np.asarray(x0, float) - problem.lower) / problem.width, 0, 1)
    nfev = [0]
    if f_scale is None:
        g0 = _norm(problem.df(u0))
        f_scale = max(g0, abs(problem.f(u0)), 1e-300)

    def all_g(u):
        return np.concatenate([problem.g(u), -u, u - 1.0])

    bounds_dg = np.vstack([-np.eye(n), np.eye(n)])

    def all_dg(u):
        return np.vstack([problem.dg(u), bounds_dg])

    def penalty_grad(mu_, active=None):
        def grad(u):
            nfev[0] += 1
            g = all_g(u)
            J = all_dg(u)
            viol = np.maximum(g, 0.0) if active is None else np.where(active, g, 0.0)
            gp = 2.0 * mu_ * (J.T @ viol)
            return gp if active is not None else problem.df(u) / f_scale + gp

        return grad

    delta0 = 0.1 * np.sqrt(n) if delt is None else delt
    # The stiffer penalty of phases 1 and 2 gets a proportionally shorter maximum step (the
    # penalty's curvature grows with mu): without it the particle rattles across the constraint
    # faces for thousands of steps.  A choice of ours; LS-OPT's rule is not documented [I].
    delta1 = delta0 * np.sqrt(mu / mumax)
    u, k0 = lfop(penalty_grad(mu), u0, delta=delta0, eg=eg, xtol=xtol, steps=steps)
    u, k1 = lfop(penalty_grad(mumax), u, delta=delta1, eg=eg, xtol=xtol, steps=steps)
    active = all_g(u) > 0
    k2 = 0
    if active.any():
        u, k2 = lfop(penalty_grad(mumax, active), u, delta=delta1, eg=eg * 1e-3, xtol=xtol, steps=steps)
    u = np.clip(u, 0.0, 1.0)
    g = problem.g(u)
    return OptimizeResult(
        problem.x(u),
        problem.f(u),
        g,
        bool(np.all(g <= 1e-6)) if len(g) else True,
        nfev[0],
        "lfopc",
        f"steps per phase {k0}/{k1}/{k2}, {int(active.sum())} active",
    )
