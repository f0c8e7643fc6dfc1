"""The metamodel optimisation problem and result, in the unit box the optimisers work in."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np


@dataclass
class Problem:
    """Minimise ``fun(x)`` subject to ``constraints(x) <= 0`` and ``lower <= x <= upper``.

    ``grad`` and ``constraints_jac`` are optional (central differences otherwise).  ``smooth``
    False marks an objective with kinks and jumps (curve ratings): gradient-based polishing is
    then skipped by ``hybrid_sa``.
    """

    fun: Callable
    lower: np.ndarray
    upper: np.ndarray
    grad: Callable | None = None
    constraints: Callable | None = None
    constraints_jac: Callable | None = None
    smooth: bool = True

    def __post_init__(self):
        self.lower = np.asarray(self.lower, float)
        self.upper = np.asarray(self.upper, float)
        self.width = self.upper - self.lower

    @property
    def n(self) -> int:
        return len(self.lower)

    def x(self, u):
        return self.lower + np.asarray(u) * self.width

    def f(self, u) -> float:
        return float(self.fun(self.x(u)))

    def df(self, u) -> np.ndarray:
        x = self.x(u)
        if self.grad is not None:
            return np.asarray(self.grad(x), float) * self.width
        return _fd(lambda v: self.f(v), np.asarray(u, float))

    def g(self, u) -> np.ndarray:
        if self.constraints is None:
            return np.zeros(0)
        return np.atleast_1d(np.asarray(self.constraints(self.x(u)), float))

    def dg(self, u) -> np.ndarray:
        if self.constraints is None:
            return np.zeros((0, self.n))
        if self.constraints_jac is not None:
            return np.atleast_2d(np.asarray(self.constraints_jac(self.x(u)), float)) * self.width[None, :]
        return _fd(lambda v: self.g(v), np.asarray(u, float))


def _fd(fun, u, h=1e-6):
    cols = []
    for k in range(len(u)):
        e = np.zeros_like(u)
        e[k] = h
        cols.append((np.asarray(fun(u + e)) - np.asarray(fun(u - e))) / (2 * h))
    return np.array(cols).T


@dataclass
class OptimizeResult:
    x: np.ndarray
    fun: float
    constraints: np.ndarray
    feasible: bool
    nfev: int
    method: str
    message: str = ""
    history: list = field(default_factory=list, repr=False)

    @property
    def max_violation(self) -> float:
        return float(max(0.0, np.max(self.constraints))) if len(self.constraints) else 0.0
