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

import dataclasses
import math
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


def expected_improvement_batch(
    X, y, n_points, bounds, rng, *, within=None, pending=(), violation=None, tolerance=0.0, seed=0
):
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
            z = _maximise(
                lambda C, g=gp, best=best, Zb=believed_Z: _acquisition(g, gv, C, best, tolerance) * _clear_of(C, Zb),
                lo,
                hi,
                rng,
            )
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


def _clear_of(C, Z, distance=MIN_DISTANCE):
    """1 for the candidates at least ``distance`` from every point of ``Z``, else 0."""
    d2 = np.min(((C[:, None, :] - Z[None, :, :]) ** 2).sum(axis=2), axis=1)
    return (d2 >= distance**2).astype(float)


def _outside(C, boxes):
    """1 for the candidates outside every box ``(lower, upper)``, else 0."""
    inside = np.zeros(len(C), bool)
    for a, b in boxes:
        inside |= np.all((C >= a) & (C <= b), axis=1)
    return (~inside).astype(float)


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


# --------------------------------------------------------------------------- global_iterations: auto
#: the most basins a portfolio batch refines, and the share of a global phase's batch they get
#: (the best basin half of it, the others the rest in turn) (E)
BASINS = 3
BASIN_SHARE = 0.4
#: the share of a global phase's batch (at least one point) of largest predictive SD (E)
EXPLORE_SHARE = 0.1
#: half-width of a basin's box in the global phase, normalised [-1, 1] units (so 20 % of a range),
#: scaled per axis by the GP's length scales over their geometric mean (TuRBO's box: Eriksson et
#: al. 2019, "Scalable global optimization via local Bayesian optimization", §3) (E)
BASIN_HALF_WIDTH = 0.2
#: points of the batch kept on a second basin outside the region during domain reduction (E)
SECOND_POINTS = 2
#: points along a segment for the hill-valley test, and the barrier that separates two basins: a
#: mean over the segment higher than both ends by this fraction of the values' range (E)
HILL_VALLEY_POINTS = 9
HILL_VALLEY_BARRIER = 0.005
#: the clearance of a point at a basin's predicted minimum, normalised units (0.1 % of a range):
#: a narrow minimum needs points closer than :data:`MIN_DISTANCE` to be resolved (E)
MEAN_DISTANCE = 0.002
#: the points a basin's own GP is fitted to: the nearest in the global GP's length scales (E)
LOCAL_POINTS = 30


def _local_gp(Z, y, centre, ell, seed):
    """A GP of the :data:`LOCAL_POINTS` points nearest ``centre`` (distances in the length scales
    ``ell``), which sees the basin's own curvature; None with too few points."""
    if len(Z) < LOCAL_POINTS + 5:
        return None
    near = np.argsort((((Z - centre) / ell) ** 2).sum(axis=1))[:LOCAL_POINTS]
    return _portfolio_gp(Z[near], y[near], seed)


def _portfolio_gp(Z, y, seed):
    """The objective's GP with the amplitude and length scales bounded to what up to a few
    hundred points in [-1, 1]^n can tell (E): unbounded, the likelihood's optimum on a
    multimodal function can have an amplitude of 10^3 variances, and an expected improvement
    far from the data larger than the whole range of the values seen."""
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    from ..surrogate.kriging import KrigingSurface, _fit_gp

    n = Z.shape[1]
    kernel = ConstantKernel(1.0, (1e-2, 1e1)) * RBF(np.ones(n), (5e-2, 2e1)) + WhiteKernel(1e-6, (1e-10, 1e-2))
    return _fit_gp(kernel, Z, y, KrigingSurface.RESTARTS["single"], int(np.random.default_rng(seed).integers(2**31)))


@dataclasses.dataclass
class PortfolioBatch:
    """A batch of :func:`portfolio_batch`: the points, the largest expected improvement over the
    whole space when it was chosen (a fraction of the range of ``y``: how much the model still
    expects to gain), and the index in ``X`` of the best point of the basin outside the region
    that got points (None: none)."""

    points: np.ndarray
    ei_max: float
    second: int | None = None


def basins(gp, Z, y, most=BASINS, top=None) -> list[int]:
    """Indices of the best observed point of up to ``most`` distinct basins of the GP mean: the
    best point, then, among the ``top`` best (default ``max(10, 3 n)``), each one separated from
    every basin found by a hill on the straight segment between them (the hill-valley test:
    Ursem 1999, "Multinational evolutionary algorithms"; Maree et al. 2018, "Real-valued
    evolutionary multi-modal optimization driven by hill-valley clustering")."""
    order = np.argsort(y)[: (top or max(10, 3 * Z.shape[1]))]
    barrier = HILL_VALLEY_BARRIER * float(np.ptp(y) or 1.0)
    t = np.linspace(0.0, 1.0, HILL_VALLEY_POINTS)[1:-1, None]
    mu_at = gp.predict(Z[order])
    found = [0]
    for j in range(1, len(order)):
        a = Z[order[j]]
        segs = np.vstack([a + t * (Z[order[i]] - a) for i in found])
        hill = gp.predict(segs).reshape(len(found), -1).max(axis=1)
        ends = np.maximum(mu_at[j], mu_at[found])
        if np.all(hill > ends + barrier):
            found.append(j)
            if len(found) == most:
                break
    return [int(order[i]) for i in found]


def portfolio_batch(
    X, y, n_points, bounds, rng, *, within=None, pending=(), violation=None, tolerance=0.0, seed=0, second=False
) -> PortfolioBatch:
    """``global_iterations: auto``'s batch (E, chosen on benchmarks/global_peers.py).  Over the
    whole space (``within`` the space) a portfolio: :data:`BASIN_SHARE` of the points refine the
    :func:`basins`, each in a box around its best point — one at the minimum of a GP of the
    basin's nearest points (:func:`_local_gp`), the others by EI over the basin's own best, so a
    second basin is refined while it cannot beat the first; :data:`EXPLORE_SHARE` (at least one)
    at the largest predictive SD; the rest by EI over the whole space outside the boxes.  Inside
    a smaller region: EI there, and, with ``second``, :data:`SECOND_POINTS` in a box of the
    region's size around the best basin outside it, as a basin above.  One constant-liar batch
    (:func:`expected_improvement_batch`'s CL-max; a basin's points believed at their prediction):
    every point chosen pushes the later ones away.  The arguments are
    :func:`expected_improvement_batch`'s."""
    from ..surrogate import one_blas_thread

    with one_blas_thread():
        return _portfolio(X, y, n_points, bounds, rng, within, pending, violation, tolerance, seed, second)


def _portfolio(X, y, n_points, bounds, rng, within, pending, violation, tolerance, seed, second):
    from ..surrogate.kriging import fit_objective_gp

    # the slots: (box lower, box upper, kind) with kind None (EI over the best predicted value),
    # "sd", ("mean", basin GP) or (basin's best, basin GP) (EI over it)
    X = np.atleast_2d(np.asarray(X, float))
    y = np.asarray(y, float)
    within = bounds if within is None else within
    lo, hi = bounds.to_unit(within.lower), bounds.to_unit(within.upper)
    full = bool(np.all(lo <= -1 + 1e-9) and np.all(hi >= 1 - 1e-9))
    Z = bounds.to_unit(X)
    gp = _portfolio_gp(Z, y, seed)
    gv = fit_objective_gp(Z, np.asarray(violation, float), seed) if violation is not None else None
    found = basins(gp, Z, y)
    ell = np.atleast_1d(gp.kernel_.k1.k2.length_scale) * np.ones(Z.shape[1])
    shape = ell / np.exp(np.mean(np.log(ell)))
    slots, boxes = [], []
    if full:
        n_basin = round(BASIN_SHARE * n_points)
        first = math.ceil(n_basin / 2) if len(found) > 1 else n_basin
        counts = [first] + [
            (n_basin - first) // (len(found) - 1) + (j < (n_basin - first) % (len(found) - 1))
            for j in range(len(found) - 1)
        ]
        for i, m in zip(found, counts):
            if m == 0:
                continue
            half = np.clip(BASIN_HALF_WIDTH * shape, 0.02, 1.0)
            boxes.append((np.maximum(Z[i] - half, -1.0), np.minimum(Z[i] + half, 1.0)))
            g = _local_gp(Z, y, Z[i], ell, seed) or gp
            best_i = float(g.predict(Z[i][None, :])[0])
            slots += [(*boxes[-1], ("mean", g))] + [(*boxes[-1], (best_i, g))] * (m - 1)
        slots += [(lo, hi, "sd")] * max(1, round(EXPLORE_SHARE * n_points))
    elif second and (outside := [i for i in found if np.any(Z[i] < lo - 1e-9) or np.any(Z[i] > hi + 1e-9)]):
        second = outside[0]
        z2 = Z[second]
        half = 0.5 * (hi - lo)
        g = _local_gp(Z, y, z2, ell, seed) or gp
        box = (np.maximum(z2 - half, -1.0), np.minimum(z2 + half, 1.0))
        slots += [(*box, ("mean", g))] + [(*box, (float(g.predict(z2[None, :])[0]), g))] * (SECOND_POINTS - 1)
    slots = slots[: max(n_points - 1, 0)] if n_points > 1 else []
    slots += [(lo, hi, None)] * (n_points - len(slots))
    chosen, ei_max = [], float("nan")
    believed_Z, believed_y = Z, y
    lie = float(np.max(y))
    span = float(np.ptp(y)) or 1.0
    scale = float(np.mean(hi - lo)) / 2.0  # the clearances are fractions of the region's ranges
    clear = MIN_DISTANCE * scale
    queue = [(bounds.to_unit(np.asarray(p, float)), None) for p in pending] + [(None, s) for s in slots]
    for z, slot in queue:
        if z is None:
            a, b, inc = slot
            best = float(np.min(gp.predict(believed_Z))) if inc is None or isinstance(inc, str) else inc
            # (the functions are called at once, in this pass: the loop's values bound as defaults)
            if isinstance(inc, tuple) and inc[0] == "mean":

                def fn(C, g=inc[1], Zb=believed_Z):
                    return -g.predict(C) - 1e9 * (1.0 - _clear_of(C, Zb, MEAN_DISTANCE * scale))
            elif isinstance(inc, tuple):

                def fn(C, g=inc[1], best=inc[0], Zb=believed_Z):
                    return _acquisition(g, gv, C, best, tolerance) * _clear_of(C, Zb, clear)
            elif inc == "sd":

                def fn(C, g=gp, Zb=believed_Z):
                    return g.predict(C, return_std=True)[1] * _clear_of(C, Zb, clear)
            elif inc is None and boxes:  # the basins have their own points

                def fn(C, g=gp, best=best, Zb=believed_Z):
                    return _acquisition(g, gv, C, best, tolerance) * _clear_of(C, Zb, clear) * _outside(C, boxes)
            else:

                def fn(C, g=gp, best=best, Zb=believed_Z):
                    return _acquisition(g, gv, C, best, tolerance) * _clear_of(C, Zb, clear)

            z = _maximise(fn, a, b, rng)
            if inc is None and not np.isfinite(ei_max):
                ei_max = float(fn(z[None, :])[0]) / span
            chosen.append(z)
        # a point in a basin is believed at its prediction (the "Kriging believer": Ginsbourger et
        # al. 2010, §4.1): the largest value next to a good point it nearly repeats in the
        # directions that matter makes the model's mean swing far below anything seen
        local = slot is not None and isinstance(slot[2], (tuple, float))
        believed_Z = np.vstack([believed_Z, z])
        believed_y = np.r_[believed_y, float(gp.predict(z[None, :])[0]) if local else lie]
        gp = _refit(gp, believed_Z, believed_y)
    P = np.clip(bounds.from_unit(np.array(chosen)), within.lower, within.upper) if chosen else np.zeros((0, X.shape[1]))
    kept = second if isinstance(second, int) and not isinstance(second, bool) else None
    return PortfolioBatch(P, ei_max, kept)
