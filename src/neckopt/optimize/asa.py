"""Adaptive simulated annealing (Ingber 1989, "Very fast simulated re-annealing"; Ingber 1996,
"ASA: lessons learned"), per docs/reference/lsopt-methods.md §3.3.

Works in the unit box.  Generating distribution per dimension:
``y = sign(u - ½) T_i [(1 + 1/T_i)^|2u-1| - 1]``, ``x_i' = x_i + y_i`` (resampled until inside);
schedule ``T_i(k) = T_0i exp(-c k^(1/D))`` with ``c = -ln(Temperature_Ratio_Scale) ·
exp(-ln(Temperature_Anneal_Scale)/D)`` (asa.c); Metropolis acceptance with a cost temperature on the
same law (``c_cost = c · Cost_Parameter_Scale_Ratio``) starting at the mean |cost| of
``Number_Cost_Samples`` random states; re-annealing every ``Acceptance_Frequency_Modulus``
acceptances rescales ``T_i ← T_i · s_max/s_i`` from finite-difference sensitivities at the best
point and resets ``k_i = (ln(T_0i/T_i)/c)^D``.  The cost re-annealing rule below is recalled [R].
Constraints enter as a quadratic penalty (how LS-OPT does this inside ASA is undocumented [R]).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from ..registry import Options
from .base import Optimizer
from .problem import OptimizeResult, Problem


class ASAOptions(Options):
    """Ingber's ASA options (defaults of asa_usr.c except the limits, which suit metamodels)."""

    limit_acceptances: int = Field(1000, ge=10, le=10_000_000, description="stop after this many accepted states")
    limit_generated: int = Field(20000, ge=100, le=100_000_000, description="stop after this many generated states")
    temperature_ratio_scale: float = Field(
        1e-5, gt=0, lt=1, description="ASA's Temperature_Ratio_Scale (the final over the initial temperature)"
    )
    temperature_anneal_scale: float = Field(100.0, gt=1, le=1e12, description="ASA's Temperature_Anneal_Scale")
    cost_parameter_scale_ratio: float = Field(1.0, gt=0, le=1e12, description="ASA's Cost_Parameter_Scale_Ratio")
    number_cost_samples: int = Field(5, ge=1, le=10_000, description="samples of the initial cost temperature")
    acceptance_frequency_modulus: int = Field(
        100, ge=1, le=10_000_000, description="reanneal every this many acceptances"
    )
    delta_x: float = Field(1e-3, gt=0, lt=1, description="relative step of the finite-difference tangents")
    penalty: float = Field(1e3, gt=0, le=1e15, description="weight of a constraint violation in the cost")


class ASA(Optimizer):
    Options = ASAOptions
    options_key = "asa"

    @classmethod
    def minimize(cls, problem, x0, rng, options):
        return asa(problem, x0, rng=rng, **cls.block(options, "asa", ASAOptions).model_dump())


def asa(
    problem: Problem,
    x0=None,
    *,
    rng=None,
    limit_acceptances=1000,
    limit_generated=20000,
    temperature_ratio_scale=1e-5,
    temperature_anneal_scale=100.0,
    cost_parameter_scale_ratio=1.0,
    number_cost_samples=5,
    acceptance_frequency_modulus=100,
    delta_x=1e-3,
    penalty=1e3,
    maximum_cost_repeat=5,
    cost_precision=1e-18,
    f_scale=None,
) -> OptimizeResult:
    rng = np.random.default_rng(rng)
    D = problem.n
    nfev = 0

    def cost(u):
        nonlocal nfev
        nfev += 1
        f = problem.f(u) / scale
        g = problem.g(u)
        return f + penalty * float(np.sum(np.maximum(g, 0.0) ** 2)) if len(g) else f

    samples = rng.random((max(number_cost_samples, 2 * D + 2), D))
    raw = np.array([problem.f(u) for u in samples])
    nfev += len(samples)
    scale = float(f_scale) if f_scale else max(float(np.ptp(raw)), float(np.mean(np.abs(raw))) * 1e-6, 1e-300)
    u_cur = np.full(D, 0.5) if x0 is None else np.clip((np.asarray(x0, float) - problem.lower) / problem.width, 0, 1)
    e_cur = cost(u_cur)
    u_best, e_best = u_cur.copy(), e_cur

    c = -math.log(temperature_ratio_scale) * math.exp(-math.log(temperature_anneal_scale) / D)
    c_cost = c * cost_parameter_scale_ratio
    T0 = np.ones(D)
    T = T0.copy()
    k_par = np.zeros(D)
    Tc0 = float(np.mean(np.abs([cost(u) for u in samples[:number_cost_samples]]))) or 1.0
    Tc, k_cost = Tc0, 0.0
    accepted = generated = 0
    repeat, last_best = 0, e_best
    while accepted < limit_acceptances and generated < limit_generated:
        u_new = _generate(u_cur, T, rng)
        e_new = cost(u_new)
        generated += 1
        k_par += 1.0
        T = T0 * np.exp(-c * k_par ** (1.0 / D))
        de = e_new - e_cur
        if de <= 0 or rng.random() < math.exp(-de / max(Tc, 1e-300)):
            u_cur, e_cur = u_new, e_new
            accepted += 1
            k_cost += 1.0
            Tc = Tc0 * math.exp(-c_cost * k_cost ** (1.0 / D))
            if e_cur < e_best:
                u_best, e_best = u_cur.copy(), e_cur
            if accepted % acceptance_frequency_modulus == 0:
                # re-anneal parameter temperatures from sensitivities at the best point
                s = np.empty(D)
                for i in range(D):
                    h = delta_x if u_best[i] + delta_x <= 1 else -delta_x
                    up = u_best.copy()
                    up[i] += h
                    s[i] = abs((cost(up) - e_best) / h)
                smax = s.max()
                for i in range(D):
                    if s[i] > 1e-300 and smax > 0:
                        t_new = T[i] * smax / s[i]
                        if t_new < T0[i]:
                            T[i] = t_new
                            k_par[i] = (math.log(T0[i] / T[i]) / c) ** D
                # re-anneal the cost temperature towards the scale of the best cost [R]
                tc_new = max(abs(e_best), 1e-12 * Tc0)
                if tc_new < Tc0:
                    Tc0 = tc_new
                    if Tc < Tc0:
                        k_cost = (math.log(Tc0 / Tc) / c_cost) ** D
                    else:
                        Tc, k_cost = Tc0, 0.0
                if abs(e_best - last_best) <= cost_precision * max(1.0, abs(e_best)):
                    repeat += 1
                    if repeat >= maximum_cost_repeat:
                        break
                else:
                    repeat = 0
                last_best = e_best
    x = problem.x(u_best)
    g = problem.g(u_best)
    msg = f"{accepted} accepted of {generated} generated"
    return OptimizeResult(x, problem.f(u_best), g, bool(np.all(g <= 1e-9)) if len(g) else True, nfev, "asa", msg)


def _generate(u, T, rng, max_tries=100):
    """Ingber's generating distribution, per dimension, resampled until inside [0, 1].  Computed
    on Python floats, one dimension at a time (numpy's per-call cost on three numbers was half of
    an SRSM iteration's metamodel search); the same random numbers in the same order."""
    out = u.copy()
    todo = list(range(len(u)))
    for _ in range(max_tries):
        if not todo:
            break
        left = []
        for i, r in zip(todo, rng.random(len(todo)).tolist()):
            t = float(T[i])
            d = r - 0.5
            sign = 1.0 if d > 0 else -1.0 if d < 0 else 0.0
            cand = float(u[i]) + sign * t * ((1.0 + 1.0 / t) ** abs(2.0 * r - 1.0) - 1.0)
            if 0.0 <= cand <= 1.0:
                out[i] = cand
            else:
                left.append(i)
        todo = left
    if todo:
        out[todo] = rng.random(len(todo))
    return out
