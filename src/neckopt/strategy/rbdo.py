"""Reliability-based and robust design on the metamodels: constraints ``P(response beyond its
bound) ≤ p`` kept by sequential optimisation and reliability assessment (SORA; Du & Chen 2004,
J. Mech. Des. 126:225), objectives with standard-deviation terms minimised over the design
variables alone.  Each SRSM iteration, on its surfaces (fitted over the design and the noise
variables):

1. at the current design d, each probabilistic constraint's inverse most probable point x* —
   the response's β_t-percentile, β_t = Φ⁻¹(1 − p) — by inverse FORM
   (:mod:`neckopt.probabilistic.inverse_form`); its shift s = μ(d) − x*;
2. a deterministic optimisation over the design variables with each probabilistic constraint
   evaluated at the shifted point x(d) − s (the noise variables at their means elsewhere);
3. again from the new design, until it stops moving (a handful of cycles).

For normal variables with constant standard deviations and a linear response this is the exact
RBDO optimum; otherwise it converges to the performance-measure (PMA) optimum.  The optimiser is
the study's own (``strategy.optimizer``); a noise variable never moves."""

from __future__ import annotations

import numpy as np
from scipy.stats import norm

from ..optimize import Problem, minimize
from ..probabilistic.inverse_form import inverse_mpp
from ..probabilistic.problem import marginals

#: SORA cycles at most per iteration, and the design move (of the region's width) that ends them
MAX_CYCLES = 10
CYCLE_TOL = 1e-6


def sora(model, spec, space, x_start, region, optimizer: str, rng, options) -> tuple[np.ndarray, float, str]:
    """``(x_opt, predicted objective, message)``: the design that keeps every probabilistic
    constraint of ``model`` (a :class:`~neckopt.objectives.SurrogateObjective`) inside ``region``."""
    D = space.design
    S = np.array([i for i, s in enumerate(space.scatter) if s > 0], int)
    cons = model.cons
    prob = [j for j, c in enumerate(cons) if c.probability is not None]
    base = np.clip(np.asarray(x_start, float), region.lower, region.upper)
    noise = np.asarray(space.noise, bool) if space.noise else np.zeros(space.n, bool)
    base[noise] = np.asarray(x_start, float)[noise]  # the noise variables at their means
    d = base[D].copy()
    shifts = {j: np.zeros(len(S)) for j in prob}  # per probabilistic constraint, updated each cycle

    def full(d):
        x = base.copy()
        x[D] = d
        return x

    def point(j, dd):
        """Where constraint ``j`` is evaluated for the design ``dd``: shifted by its percentile point."""
        x = full(dd)
        if j in shifts:
            x[S] = x[S] - shifts[j]
        return x

    def response(j, x):
        return float(model.predict(x)[cons[j].response][0])

    def response_grad(j, x):
        return np.asarray(model.jacobian(x)[cons[j].response][0], float)

    def at_points(dd, evaluate):
        """``evaluate`` (the surfaces' predict or jacobian) once at the design and once at each
        probabilistic constraint's shifted point; per constraint, the output at its point."""
        plain = evaluate(full(dd))
        return [evaluate(point(j, dd)) if j in shifts else plain for j in range(len(cons))]

    message = ""
    lo, hi = region.lower[D], region.upper[D]
    for cycle in range(1, MAX_CYCLES + 1):
        x_d = full(d)
        at_d = marginals(spec, x_d)  # the design variables' laws move with d
        ms = [at_d[i] for i in S]
        for j in prob:
            c = cons[j]

            def value(xs, j=j):
                x = x_d.copy()
                x[S] = xs
                return response(j, x)

            def gradient(xs, j=j):
                x = x_d.copy()
                x[S] = xs
                return response_grad(j, x)[S]

            mpp = inverse_mpp(value, gradient, ms, float(norm.isf(c.probability)), c.side)
            shifts[j] = x_d[S] - mpp.x

        def constraints(dd):
            return np.array([c.g(float(out[c.response][0])) for c, out in zip(cons, at_points(dd, model.predict))])

        def constraints_jac(dd):
            return np.array(
                [c.dg(np.asarray(out[c.response][0], float))[D] for c, out in zip(cons, at_points(dd, model.jacobian))]
            )

        problem = Problem(
            lambda dd: model.fun(full(dd)),
            lo,
            hi,
            grad=(lambda dd: np.asarray(model.grad(full(dd)), float)[D]) if model.smooth else None,
            constraints=constraints,
            constraints_jac=constraints_jac,
            smooth=model.smooth,
        )
        if cycle == 1:  # the study's optimiser first (a global search), then from there
            opt = minimize(problem, optimizer, x0=np.clip(d, lo, hi), rng=rng, options=options)
            d_new, how = np.clip(opt.x, lo, hi), opt.message
        else:
            d_new, how = _slsqp(problem, np.clip(d, lo, hi))
        moved = float(np.max(np.abs(d_new - d) / np.maximum(hi - lo, 1e-300)))
        d = d_new
        message = f"SORA: {cycle} cycles, last move {moved:.2g} of the region; {how}"
        if moved < CYCLE_TOL and cycle > 1:
            break
    return full(d), float(model.fun(full(d))), message


def _slsqp(problem: Problem, x0) -> tuple[np.ndarray, str]:
    """A SORA cycle after the first: the last cycle's design moved by the new shifts — a local
    problem, solved by SLSQP (scipy) on the surfaces; kept only if it is feasible there."""
    from scipy.optimize import minimize as sp_minimize

    cons = [
        {
            "type": "ineq",
            "fun": lambda x: -problem.constraints(x),
            "jac": (lambda x: -problem.constraints_jac(x)) if problem.constraints_jac else None,
        }
    ]
    res = sp_minimize(
        problem.fun,
        x0,
        jac=problem.grad,
        method="SLSQP",
        bounds=list(zip(problem.lower, problem.upper)),
        constraints=cons,
        options={"maxiter": 200, "ftol": 1e-12},
    )
    x = np.clip(res.x, problem.lower, problem.upper)
    if np.max(problem.constraints(x), initial=0.0) > 1e-6:
        return x0, f"SLSQP: {res.message} (infeasible; kept the last design)"
    return x, f"SLSQP: {res.nit} iterations"
