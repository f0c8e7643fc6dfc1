"""Distributions of stochastic variables (OpenTURNS): a study's ``distribution:`` mapping as an
``openturns.Distribution``, independent joint distributions, and samples drawn through the
marginals' quantile functions from the study's random generator (so a seed gives the same
samples, whatever OpenTURNS' own generator holds).

Families and their parameters (OpenTURNS' names in brackets, Baudin et al. 2017, *OpenTURNS:
an industrial software for uncertainty quantification in simulation*, Handbook of UQ):

- ``normal``: mean, std
- ``lognormal``: mean, std, or mu_log, sigma_log (of log(X - location)); location (default 0)
- ``uniform``: lower, upper, or mean, std
- ``truncated_normal``: mu, sigma of the parent normal and lower, upper (the truncation)
- ``weibull`` (WeibullMin): scale (beta), shape (alpha), location (gamma, default 0), or mean, std
- ``gumbel`` (maximum): scale (beta), location (gamma, the mode), or mean, std
"""

from __future__ import annotations

import numpy as np

FAMILIES = ("normal", "lognormal", "uniform", "truncated_normal", "weibull", "gumbel")

#: per family: the parameter sets it may be given by (each a tuple of keys; optional keys apart)
FORMS = {
    "normal": [("mean", "std")],
    "lognormal": [("mean", "std"), ("mu_log", "sigma_log")],
    "uniform": [("lower", "upper"), ("mean", "std")],
    "truncated_normal": [("mu", "sigma", "lower", "upper")],
    "weibull": [("scale", "shape"), ("mean", "std")],
    "gumbel": [("scale", "location"), ("mean", "std")],
}
OPTIONAL = {"lognormal": ("location",), "weibull": ("location",)}
KEYS = ("mean", "std", "mu_log", "sigma_log", "location", "lower", "upper", "mu", "sigma", "scale", "shape")


def _ot():
    import openturns as ot

    return ot


def parameter_form(spec: dict, mean_given: bool = False) -> tuple:
    """The keys of ``spec`` (a ``distribution:`` mapping without ``type``) that define it, checked
    against its family's forms; ``mean_given``: the mean comes from elsewhere (a design variable's
    value), so ``mean`` must be absent and may complete a (mean, std) form.  Raises ``ValueError``
    naming what is wrong."""
    family = spec["type"]
    given = {k for k, v in spec.items() if k != "type" and v is not None}
    if mean_given and "mean" in given:
        raise ValueError(
            "a design variable's distribution takes no 'mean': its mean is the variable's value "
            "(the start point, or the design the optimiser chooses)"
        )
    for form in FORMS[family]:
        have = given | ({"mean"} if mean_given and "mean" in form else set())
        extra = have - set(form) - set(OPTIONAL.get(family, ()))
        if set(form) <= have and not extra:
            return form
    forms = " or ".join("(" + ", ".join(k for k in f if not (mean_given and k == "mean")) + ")" for f in FORMS[family])
    raise ValueError(
        f"a {family} distribution is given by {forms}"
        + (f" and optionally {', '.join(OPTIONAL[family])}" if family in OPTIONAL else "")
        + f"; got {', '.join(sorted(given)) or 'nothing'}"
    )


def marginal(spec: dict, mean: float | None = None):
    """The ``openturns.Distribution`` of a ``distribution:`` mapping.  ``mean``: a design
    variable's value — its distribution has that mean and the given spread (a (mean, std) form
    completed with it; a native form translated so that its mean is ``mean``)."""
    ot = _ot()
    spec = {k: v for k, v in spec.items() if v is not None}
    form = parameter_form(spec, mean_given=mean is not None)
    family = spec["type"]
    p = dict(spec)
    if mean is not None and "mean" in form:
        p["mean"] = float(mean)
    loc = float(p.get("location", 0.0))
    if family == "normal":
        d = ot.Normal(p["mean"], p["std"])
    elif family == "lognormal":
        d = (
            ot.LogNormalMuSigma(p["mean"], p["std"], loc).getDistribution()
            if "std" in form
            else ot.LogNormal(p["mu_log"], p["sigma_log"], loc)
        )
    elif family == "uniform":
        d = (
            ot.UniformMuSigma(p["mean"], p["std"]).getDistribution()
            if "std" in form
            else ot.Uniform(p["lower"], p["upper"])
        )
    elif family == "truncated_normal":
        d = ot.TruncatedNormal(p["mu"], p["sigma"], p["lower"], p["upper"])
    elif family == "weibull":
        d = (
            ot.WeibullMinMuSigma(p["mean"], p["std"], loc).getDistribution()
            if "std" in form
            else ot.WeibullMin(p["scale"], p["shape"], loc)
        )
    else:
        d = (
            ot.GumbelMuSigma(p["mean"], p["std"]).getDistribution()
            if "std" in form
            else ot.Gumbel(p["scale"], p["location"])
        )
    if mean is not None and "mean" not in form:
        d = _translated(d, float(mean) - float(d.getMean()[0]))
    return d


def _translated(d, delta: float):
    """``d`` moved by ``delta`` (every family here has a location parameter)."""
    ot = _ot()
    name = d.getClassName()
    if name == "TruncatedNormal":
        return ot.TruncatedNormal(d.getMu() + delta, d.getSigma(), d.getA() + delta, d.getB() + delta)
    if name == "WeibullMin":
        return ot.WeibullMin(d.getBeta(), d.getAlpha(), d.getGamma() + delta)
    if name == "LogNormal":
        return ot.LogNormal(d.getMuLog(), d.getSigmaLog(), d.getGamma() + delta)
    if name == "Uniform":
        return ot.Uniform(d.getA() + delta, d.getB() + delta)
    if name == "Gumbel":
        return ot.Gumbel(d.getBeta(), d.getGamma() + delta)
    return ot.Normal(d.getMean()[0] + delta, d.getStandardDeviation()[0])


def joint(marginals):
    """The independent joint distribution of ``marginals`` (OpenTURNS' JointDistribution with
    the independent copula)."""
    return _ot().JointDistribution(list(marginals))


def quantiles(marginals, U) -> np.ndarray:
    """The points whose column ``j`` is marginal ``j``'s quantile function at ``U[:, j]`` (kept
    off 0 and 1, where an unbounded marginal's quantile is infinite)."""
    U = np.clip(np.atleast_2d(np.asarray(U, float)), 1e-300, 1.0 - 1e-16)
    return np.column_stack(
        [np.asarray(m.computeQuantile(U[:, j].tolist()), float).ravel() for j, m in enumerate(marginals)]
    )


def sample(marginals, n: int, rng, method: str = "random") -> np.ndarray:
    """``n`` points of the independent joint distribution, from ``rng`` (numpy): plain Monte Carlo
    or a Latin hypercube (McKay, Beckman & Conover 1979; scipy.stats.qmc) in probability space."""
    d = len(marginals)
    if method == "lhs":
        from scipy.stats import qmc

        U = qmc.LatinHypercube(d, seed=rng).random(n)
    else:
        U = rng.random((n, d))
    return quantiles(marginals, U)


def box(marginals, outside: float) -> tuple[np.ndarray, np.ndarray]:
    """Per marginal, the interval that holds all but ``outside`` of its probability (half in each
    tail; a bounded marginal's support where that is narrower): where a metamodel is fitted."""
    lo = quantiles(marginals, np.full((1, len(marginals)), outside / 2))[0]
    hi = quantiles(marginals, np.full((1, len(marginals)), 1 - outside / 2))[0]
    return lo, hi
