"""The ``response`` term: a scalar response, minimised (goal: min) or maximised (goal: max)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from .base import Term, TermOptions


class ResponseOptions(TermOptions):
    """A scalar response, minimised (goal: min) or maximised (goal: max)."""

    type: Literal["response"]
    goal: Literal["min", "max"] = Field("min", description="minimised or maximised")
    statistic: Literal["value", "mean", "std"] = Field(
        "value",
        description="robust design: the response's mean (first order: its value at the means) or its "
        "standard deviation under the variables' distributions, on the metamodel (a run has no spread: its "
        "objective leaves a std term out)",
    )


@dataclass
class ScalarTerm(Term):
    name: str
    weight: float
    response: str
    sign: float  # +1 minimise, -1 maximise
    statistic: str = "value"
    scatter: tuple = ()  # the standard deviation of every variable (std terms)

    @classmethod
    def build(cls, options, study, name):
        statistic = getattr(options, "statistic", "value")
        scatter = tuple(p.scatter for p in study.spec.parameters.values()) if statistic == "std" else ()
        return cls(name, options.weight, options.response, 1.0 if options.goal == "min" else -1.0, statistic, scatter)

    @property
    def scatter_term(self) -> bool:
        """A standard deviation: on the metamodel only, from the response's gradient."""
        return self.statistic == "std"

    @property
    def smooth(self) -> bool:
        return not self.scatter_term  # its gradient needs second derivatives: differenced

    def from_run(self, histories, scalars) -> float:
        if self.scatter_term:
            return float("nan")
        return self.sign * scalars[self.response]

    def from_prediction(self, pred: dict, jac: dict | None = None):
        """The value, or for ``statistic: std`` the first-order standard deviation
        σ_r = (Σ (∂r/∂x_i)² σ_i²)^½ (FOSM; needs ``jac``, gives no gradient)."""
        if self.scatter_term:
            g = np.asarray(jac[self.response][0], float) * np.asarray(self.scatter, float)
            return self.sign * float(np.sqrt(g @ g)), None
        v = self.sign * float(pred[self.response][0])
        return v, None if jac is None else self.sign * jac[self.response][0]


class ResponseTerm(ScalarTerm):
    Options = ResponseOptions
