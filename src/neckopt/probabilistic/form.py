"""The probability that a response passes a bound: FORM and importance sampling around its
design point (OpenTURNS), for a limit-state function given as a batch function ``g(X) -> y``
(a metamodel's prediction, or runs of the evaluator).

FORM (Hasofer & Lind 1974; Rackwitz & Fiessler 1978): in the standard normal space of the inputs
(the Nataf / Rosenblatt transform; independent marginals here), the design point u* is the point
of the failure domain nearest the origin, β = ‖u*‖ (the sign: the origin inside the failure
domain gives β < 0), and P_f ≈ Φ(−β); found with the Abdo–Rackwitz algorithm.  Importance
sampling (Melchers 1989) draws from a standard normal centred on u* and weights each sample by
the ratio of the densities; its estimate has no FORM approximation error and a confidence
interval of its own."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .distributions import _ot, joint


@dataclass
class Reliability:
    """The result for one event ``response > threshold`` (``side`` upper) or ``< threshold``."""

    beta: float  # Hasofer–Lind reliability index
    probability: float  # FORM's Φ(−β)
    design_point: np.ndarray  # the most probable failure point, physical units
    importance: np.ndarray  # FORM importance factors α_i² (sum 1)
    evaluations: int  # of g, including the finite differences
    converged: bool
    standard_point: np.ndarray = field(default=None, repr=False)  # u*, the design point in the standard space
    event: object = field(default=None, repr=False)  # the OpenTURNS event (for importance sampling)


def _limit_state(g, n: int, step: np.ndarray, counter: list):
    """``g`` as an OpenTURNS function whose gradient is a batch of forward differences (one call of
    ``g`` for the point and its ``n`` neighbours: one round of runs when ``g`` runs the evaluator)."""
    ot = _ot()

    def values(X):
        X = np.atleast_2d(np.asarray(X, float))
        counter[0] += len(X)
        y = np.asarray(g(X), float).reshape(-1)
        if not np.all(np.isfinite(y)):
            raise FloatingPointError(f"the limit state is not finite at {X[~np.isfinite(y)][0].tolist()}")
        return y

    def gradient(x):
        x = np.asarray(x, float)
        X = np.vstack([x, x + np.diag(step)])
        y = values(X)
        return ((y[1:] - y[0]) / step).reshape(n, 1).tolist()

    return ot.PythonFunction(
        n, 1, func_sample=lambda S: values(np.asarray(S)).reshape(-1, 1).tolist(), gradient=gradient
    )


def _event(g, marginals, threshold, side, step=1e-4, counter=None):
    """The OpenTURNS event ``g(X) > threshold`` (side upper) or ``< threshold``."""
    ot = _ot()
    sd = np.array([m.getStandardDeviation()[0] for m in marginals], float)
    fun = _limit_state(g, len(marginals), step * sd, [0] if counter is None else counter)
    return ot.ThresholdEvent(
        ot.CompositeRandomVector(fun, ot.RandomVector(joint(marginals))),
        ot.Greater() if side == "upper" else ot.Less(),
        float(threshold),
    )


def form(
    g,
    marginals,
    threshold: float,
    side: str = "upper",
    *,
    seed: int = 0,
    start=None,
    max_iterations: int = 100,
    step: float = 1e-4,
) -> Reliability:
    """FORM for the event ``g(X) > threshold`` (``side="upper"``) or ``g(X) < threshold`` (``"lower"``),
    ``X`` independent with ``marginals``.  ``start``: where the search starts (default: the mean);
    ``step``: the finite-difference step as a fraction of each input's standard deviation."""
    ot = _ot()
    ot.RandomGenerator.SetSeed(int(seed) % (2**31))
    counter = [0]
    event = _event(g, marginals, threshold, side, step, counter)
    solver = ot.AbdoRackwitz()
    solver.setMaximumIterationNumber(max_iterations)
    solver.setMaximumAbsoluteError(1e-8)
    solver.setMaximumConstraintError(1e-8)
    mean = [m.getMean()[0] for m in marginals]
    solver.setStartingPoint(ot.Point(list(map(float, mean if start is None else start))))  # physical space
    algo = ot.FORM(solver, event)
    algo.run()
    res = algo.getResult()
    opt = res.getOptimizationResult()
    u = np.asarray(res.getStandardSpaceDesignPoint(), float)
    beta = float(res.getHasoferReliabilityIndex()) * (-1.0 if res.getIsStandardPointOriginInFailureSpace() else 1.0)
    converged = opt.getIterationNumber() < max_iterations
    return Reliability(
        beta=beta,
        probability=float(res.getEventProbability()),
        design_point=np.asarray(res.getPhysicalSpaceDesignPoint(), float),
        importance=np.asarray(res.getImportanceFactors(), float),
        evaluations=counter[0],
        converged=bool(converged and np.all(np.isfinite(u))),
        standard_point=u,
        event=event,
    )


def importance_sampling(
    result: Reliability,
    samples: int,
    *,
    block: int = 1000,
    seed: int = 0,
    level: float = 0.95,
    g=None,
    marginals=None,
    threshold=None,
    side=None,
) -> dict:
    """Importance sampling of the event of a :func:`form` result, centred on its standard-space
    design point: ``{"probability", "ci": (lo, hi), "cov", "samples"}`` (``samples`` evaluations
    of the limit state in blocks of ``block``: one round of runs each when it runs the evaluator).
    ``g`` (with ``marginals``, ``threshold``, ``side``): sample that limit state instead around the
    same point (FORM on a metamodel, the sampling through the evaluator)."""
    ot = _ot()
    event = result.event if g is None else _event(g, marginals, threshold, side)
    u = result.standard_point
    ot.RandomGenerator.SetSeed(int(seed) % (2**31))
    density = ot.Normal(ot.Point(list(map(float, u))), ot.Point(len(u), 1.0))
    algo = ot.ProbabilitySimulationAlgorithm(ot.StandardEvent(event), ot.ImportanceSamplingExperiment(density))
    block = max(1, min(int(block), int(samples)))
    algo.setBlockSize(block)
    algo.setMaximumOuterSampling(max(1, int(samples) // block))
    algo.setMaximumCoefficientOfVariation(-1.0)  # run every block: the budget is the samples
    algo.run()
    r = algo.getResult()
    p = float(r.getProbabilityEstimate())
    from scipy.stats import norm

    half = float(norm.ppf(0.5 + level / 2)) * float(r.getStandardDeviation())  # the estimate's asymptotic normal law
    return {
        "probability": p,
        "ci": (max(p - half, 0.0), min(p + half, 1.0)),
        "cov": float(r.getCoefficientOfVariation()),
        "samples": int(r.getOuterSampling() * r.getBlockSize()),
    }


def form_failure(exc: Exception) -> str:
    """A sentence for a FORM search that ended without a design point (OpenTURNS' message, cut to
    its cause)."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    cause = text.rsplit("raised an exception:", 1)[-1].strip()
    return (
        f"FORM found no design point ({cause}): the bound may lie beyond every value the limit state "
        "reaches; the sampled probability stands"
    )
