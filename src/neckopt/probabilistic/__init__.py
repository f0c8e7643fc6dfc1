"""Probabilistic analysis: distributions of stochastic variables, Monte Carlo statistics,
FORM and importance sampling (OpenTURNS underneath).  Functions take arrays and batch functions
``g(X) -> y`` and return plain results, like :mod:`scipy.optimize`; the study's ``monte_carlo``
strategy and its analysis call them on runs or on metamodels."""

from .distributions import FAMILIES, box, joint, marginal, parameter_form, quantiles, sample
from .form import Reliability, form, form_failure, importance_sampling
from .monte_carlo import describe, exceedance, histogram

__all__ = [
    "FAMILIES",
    "box",
    "joint",
    "marginal",
    "parameter_form",
    "quantiles",
    "sample",
    "Reliability",
    "form",
    "form_failure",
    "importance_sampling",
    "describe",
    "exceedance",
    "histogram",
]
