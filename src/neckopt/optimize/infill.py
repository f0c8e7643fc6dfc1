"""Batch expected improvement: the infill points of a global phase (``strategy.infill:
expected_improvement``), chosen on a Kriging model of the objective values the runs gave.

Expected improvement of a Gaussian prediction ``N(mu, s²)`` over the best value ``f*``
(Jones, Schonlau & Welch 1998, "Efficient global optimization of expensive black-box
functions", eq. 15):

    EI = (f* - mu) Φ(u) + s φ(u),    u = (f* - mu) / s

with ``f*`` the smallest *predicted* value at the points already run (the "plug-in" criterion,
which a noisy objective needs: Picheny, Wagner & Ginsbourger 2013, "A benchmark of
kriging-based infill criteria for noisy optimization"), times the probability that the
constraint violation is within tolerance when a study has constraints (Schonlau, Welch & Jones
1998).  A batch of q points is built by the "constant liar" heuristic with the lie the largest
value seen, CL-max (Ginsbourger, Le Riche & Carraro 2010, "Kriging is well-suited to
parallelize optimization", §4.2): take the point of largest EI, pretend its value is the lie,
update the model with the hyper-parameters kept, repeat — the lie pushes the next points away
from the chosen ones, so a batch explores more than with the "Kriging believer" (the
prediction as the lie), which on Hartmann-6 in rounds of 12 settled in the −3.20 basin more
often (E: chosen on trial runs; the shipped figures are in BENCHMARKS.md).  EI is maximised
over seeded random candidates and refined by two rounds of sampling around the best one
(vectorised; a gradient search of EI per point costs hundreds of model calls for the same
point)."""
from __future__ import annotations

import warnings

import numpy as np

#: random candidates per point, and the refinement: (candidates, box half-width in the region's
#: normalised [-1, 1] coordinates) per round (E: measured on Hartmann-6, benchmarks/peers.py)
CANDIDATES = 2000
REFINE = ((400, 0.1), (400, 0.02))
#: no new point closer than this to a point run or chosen (normalised units, 1 % of a range): a
#: near-duplicate teaches the model nothing and makes its covariance matrix ill-conditioned (E)
MIN_DISTANCE = 0.02


def expected_improvement(mu, s, best):
    """EI of predictions ``mu`` with standard deviations ``s`` over ``best`` (Jones et al. 1998)."""
    from scipy.stats import norm
    s = np.maximum(np.asarray(s, float), 1e-300)
    imp = best - np.asarray(mu, float)
    u = imp / s
    return np.maximum(imp * norm.cdf(u) + s * norm.pdf(u), 0.0)


def expected_improvement_batch(X, y, n_points, bounds, rng, *, within=None, pending=(), violation=None,
                               tolerance=0.0, seed=0):
    """``n_points`` new points (physical units, inside the region ``within``, default ``bounds``,
    the whole design space) of largest expected improvement of the objective ``y`` (N,) observed at ``X``
    (N x n), a batch by the constant liar (CL-max).  The model is fitted in ``bounds``' normalised
    coordinates (every run informs it, wherever the candidates are drawn).  ``pending``: points
    already chosen for the same round, whose values are not known (given the lie too);
    ``violation``: the runs' constraint violations (N,), modelled by a second GP whose
    probability of ``<= tolerance`` multiplies EI."""
    from ..surrogate import one_blas_thread
    with one_blas_thread():
        return _batch(X, y, n_points, bounds, rng, within, pending, violation, tolerance, seed)


def _batch(X, y, n_points, bounds, rng, within, pending, violation, tolerance, seed):
    from ..surrogate.kriging import fit_objective_gp
    X = np.atleast_2d(np.asarray(X, float))
    y = np.asarray(y, float)
    within = bounds if within is None else within
    lo, hi = bounds.to_unit(within.lower), bounds.to_unit(within.upper)
    Z = bounds.to_unit(X)
    gp = fit_objective_gp(Z, y, seed)
    gv = fit_objective_gp(Z, np.asarray(violation, float), seed) if violation is not None else None
    chosen = []
    believed_Z, believed_y = Z, y
    lie = float(np.max(y))
    for z in [bounds.to_unit(np.asarray(p, float)) for p in pending] + [None] * n_points:
        if z is None:
            best = float(np.min(gp.predict(believed_Z)))
            z = _maximise(lambda C: _acquisition(gp, gv, C, best, tolerance) * _clear_of(C, believed_Z), lo, hi, rng)
            chosen.append(z)
        believed_Z = np.vstack([believed_Z, z])
        believed_y = np.r_[believed_y, lie]
        gp = _refit(gp, believed_Z, believed_y)
    if not chosen:
        return np.zeros((0, X.shape[1]))
    return np.clip(bounds.from_unit(np.array(chosen)), within.lower, within.upper)


def _acquisition(gp, gv, C, best, tolerance):
    mu, s = gp.predict(C, return_std=True)
    ei = expected_improvement(mu, s, best)
    if gv is not None:
        from scipy.stats import norm
        mv, sv = gv.predict(C, return_std=True)
        ei = ei * norm.cdf((tolerance - mv) / np.maximum(sv, 1e-300))
    return ei


def _clear_of(C, Z):
    """1 for the candidates at least :data:`MIN_DISTANCE` from every point of ``Z``, else 0."""
    d2 = np.min(((C[:, None, :] - Z[None, :, :]) ** 2).sum(axis=2), axis=1)
    return (d2 >= MIN_DISTANCE ** 2).astype(float)


def _maximise(fn, lo, hi, rng):
    """The best of seeded random candidates in the box ``[lo, hi]`` (normalised coordinates),
    refined by sampling around it."""
    n = len(lo)
    C = rng.uniform(lo, hi, (CANDIDATES, n))
    v = fn(C)
    z, best = C[int(np.argmax(v))], float(np.max(v))
    for m, width in REFINE:
        C = np.clip(z + rng.uniform(-width, width, (m, n)) * (hi - lo) / 2.0, lo, hi)
        v = fn(C)
        if float(np.max(v)) > best:
            z, best = C[int(np.argmax(v))], float(np.max(v))
    return z


def _refit(gp, Z, y):
    """The GP with its hyper-parameters kept, conditioned on ``(Z, y)`` (no likelihood search)."""
    from sklearn.base import clone
    new = clone(gp)
    new.set_params(kernel=gp.kernel_, optimizer=None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return new.fit(Z, y)

