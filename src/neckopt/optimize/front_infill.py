"""Hypervolume infill for several objectives (``strategy.front_infill: hypervolume`` of ``moo``): the
points of a batch are those whose optimistic prediction would add the most hypervolume to the
front computed so far — SMS-EGO's criterion (Ponweiser, Wagner, Biermann & Vincze 2008,
"Multiobjective optimization on a limited budget of evaluations using model-assisted S-metric
selection", PPSN X) on one Kriging model per objective:

    score(x) = HVI(μ(x) − β s(x) | P)            if that lower confidence bound is not dominated by P,
             = −max_p min_j (μ_j − β s_j − p_j)   otherwise (how far it is from not being dominated),

P the computed front, μ, s the GP mean and standard deviation of each objective, HVI the
hypervolume the point adds up to the reference point.  The variance term sends points where the
surfaces are unsure that the front could be; where they are sure, the criterion is the predicted
front's own hypervolume gain.  A batch of q points by the Kriging believer (Ginsbourger, Le Riche
& Carraro 2010, §4.1): each chosen point's mean prediction is added to the GPs (hyper-parameters
kept, so its neighbourhood's s shrinks) and to the front, and the next point is chosen.
Candidates: seeded random points, the points of the predicted fronts handed in (NSGA-II on the
surfaces and on the lower confidence bounds), each pick refined by sampling around it.
"""

from __future__ import annotations

import numpy as np

from .infill import MIN_DISTANCE, _clear_of, _refit

#: the lower confidence bound μ − β s the hypervolume improvement is measured at: one standard
#: deviation, not tuned (SMS-EGO derives its gain from the budget instead; other values were not
#: measured)
BETA = 1.0
CANDIDATES = 2000
#: refinement rounds: (samples, half-width in the normalised [-1, 1] coordinates)
REFINE = ((300, 0.05), (300, 0.01))
#: with 3 or more objectives the exact improvement (pymoo's hypervolume) is computed for the
#: candidates best by the dominance margin only
EXACT_3D = 150


def fit_objective_models(Z, F, seed):
    """One GP per objective (columns of ``F``) at normalised points ``Z``."""
    from ..surrogate.kriging import fit_objective_gp

    return [fit_objective_gp(Z, F[:, j], seed + 7919 * j) for j in range(F.shape[1])]


def predict(gps, Z):
    """``(μ, s)``: (M x m) each."""
    out = [gp.predict(Z, return_std=True) for gp in gps]
    return np.column_stack([o[0] for o in out]), np.column_stack([o[1] for o in out])


def improvement(Y, P, reference) -> np.ndarray:
    """The score of objective vectors ``Y`` (M x m) against the front ``P`` (non-dominated, k x m)
    up to ``reference``: the hypervolume each adds (> 0), or minus the margin by which it is
    dominated or beyond the reference (<= 0)."""
    Y = np.atleast_2d(Y)
    ref = np.asarray(reference, float)
    P = P[np.all(P < ref, axis=1)] if len(P) else np.zeros((0, Y.shape[1]))
    beyond = np.max(Y - ref, axis=1)  # > 0: outside the box
    if len(P):
        margin = np.max(np.min(Y[:, None, :] - P[None, :, :], axis=2), axis=1)  # >= 0: dominated
    else:
        margin = np.full(len(Y), -np.inf)
    score = -np.maximum(np.maximum(beyond, margin), 0.0)
    open_ = (beyond < 0) & (margin < 0)
    if open_.any():
        score[open_] = _hvi2(Y[open_], P, ref) if Y.shape[1] == 2 else _hvi_exact(Y[open_], P, ref)
    return score


def _hvi2(Y, P, ref):
    """Exact hypervolume improvement in two objectives, vectorised: the front's staircase
    h(t) = min {p₂ : p₁ <= t} (r₂ left of it), integrated as Σ length × max(0, h − y₂) over
    [y₁, r₁]."""
    P = P[np.argsort(P[:, 0])]
    a = np.r_[-np.inf, P[:, 0]]  # segment starts
    b = np.r_[P[:, 0], np.inf]  # segment ends
    h = np.r_[ref[1], P[:, 1]]  # the staircase on each segment
    L = np.clip(np.minimum(b[None, :], ref[0]) - np.maximum(a[None, :], Y[:, :1]), 0.0, None)
    return np.sum(L * np.clip(np.minimum(h[None, :], ref[1]) - Y[:, 1:2], 0.0, None), axis=1)


def _hvi_exact(Y, P, ref):
    """Three or more objectives: HV(P ∪ {y}) − HV(P) by pymoo, for the :data:`EXACT_3D` vectors
    farthest from being dominated (the others get a tenth of their margin, still > 0)."""
    from ..metrics.pareto import hypervolume

    margin = -np.max(np.min(Y[:, None, :] - P[None, :, :], axis=2), axis=1) if len(P) else np.ones(len(Y))
    out = 1e-3 * margin
    base = hypervolume(P, ref) if len(P) else 0.0
    for i in np.argsort(-margin)[:EXACT_3D]:
        out[i] = hypervolume(np.vstack([P, Y[i]]) if len(P) else Y[i : i + 1], ref) - base
    return out


def hypervolume_batch(X, F, front, n_points, bounds, rng, reference, *, extra=(), beta=BETA, seed=0, feasible=None):
    """``n_points`` new points (physical units) of the largest score (module docstring) over the
    runs ``X`` (N x n) with objectives ``F`` (N x m, every successful run) and computed front
    ``front`` (feasible, non-dominated), a batch by the Kriging believer.  ``extra``: candidate
    points (physical units) besides the random ones; ``feasible``: a function of physical points
    giving a mask of those predicted feasible (the others are chosen only when none is).
    Returns ``(points, their predicted means)``."""
    from ..surrogate import one_blas_thread

    with one_blas_thread():
        return _batch(X, F, front, n_points, bounds, rng, reference, extra, beta, seed, feasible)


def _batch(X, F, front, n_points, bounds, rng, reference, extra, beta, seed, feasible):
    from ..metrics.pareto import non_dominated

    Z = bounds.to_unit(np.atleast_2d(np.asarray(X, float)))
    gps = fit_objective_models(Z, np.asarray(F, float), seed)
    n = Z.shape[1]
    C = rng.uniform(-1.0, 1.0, (CANDIDATES, n))
    if len(extra):
        C = np.vstack([C, np.clip(bounds.to_unit(np.atleast_2d(extra)), -1.0, 1.0)])
    P = np.asarray(front, float).reshape(-1, F.shape[1])
    ok = (lambda W: feasible(bounds.from_unit(W))) if feasible is not None else (lambda W: np.ones(len(W), bool))
    believed_Z, believed_F = Z, np.asarray(F, float)
    chosen, means = [], []

    def score(W, taken):
        mu, s = predict(gps, W)
        v = improvement(mu - beta * s, P, reference)
        v[~_clear_of(W, taken).astype(bool)] = -np.inf
        fine = ok(W)
        if fine.any():
            v[~fine] = -np.inf
        return v, mu

    for _ in range(n_points):
        v, mu = score(C, believed_Z)
        j = int(np.argmax(v))
        if not np.isfinite(v[j]):
            break
        z, best, m = C[j], v[j], mu[j]
        for count, width in REFINE:  # sampling around the best candidate
            W = np.clip(z + rng.uniform(-width, width, (count, n)), -1.0, 1.0)
            w, wm = score(W, believed_Z)
            i = int(np.argmax(w))
            if w[i] > best:
                z, best, m = W[i], w[i], wm[i]
        chosen.append(z)
        means.append(m)
        believed_Z = np.vstack([believed_Z, z])
        believed_F = np.vstack([believed_F, m])
        gps = [_refit(gp, believed_Z, believed_F[:, i]) for i, gp in enumerate(gps)]
        Q = np.vstack([P, m])
        P = Q[non_dominated(Q)]
    if not chosen:
        return np.zeros((0, X.shape[1])), np.zeros((0, F.shape[1]))
    return bounds.from_unit(np.array(chosen)), np.array(means)


def lcb_front(gps, bounds, beta, population, generations, seed):
    """NSGA-II (pymoo) on the lower confidence bounds μ − β s of the GPs: candidates where the
    front could be."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    class Optimistic(Problem):
        def __init__(self):
            super().__init__(n_var=len(bounds.lower), n_obj=len(gps), xl=-1.0, xu=1.0)

        def _evaluate(self, W, out, *args, **kwargs):
            mu, s = predict(gps, W)
            out["F"] = mu - beta * s

    res = minimize(Optimistic(), NSGA2(pop_size=population), ("n_gen", generations), seed=seed, verbose=False)
    return np.zeros((0, len(bounds.lower))) if res.X is None else bounds.from_unit(np.atleast_2d(res.X))


__all__ = ["hypervolume_batch", "improvement", "lcb_front", "fit_objective_models", "predict", "MIN_DISTANCE"]
