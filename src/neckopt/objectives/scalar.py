"""The ``response`` term: a scalar response, minimised (goal: min) or maximised (goal: max)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pydantic import Field

from .base import Term, TermOptions


class ResponseOptions(TermOptions):
    """A scalar response, minimised (goal: min) or maximised (goal: max)."""

    type: Literal["response"]
    goal: Literal["min", "max"] = Field("min", description="minimised or maximised")


@dataclass
class ScalarTerm(Term):
    name: str
    weight: float
    response: str
    sign: float   # +1 minimise, -1 maximise

    @classmethod
    def build(cls, options, study, name):
        return cls(name, options.weight, options.response, 1.0 if options.goal == "min" else -1.0)

    def from_run(self, histories, scalars) -> float:
        return self.sign * scalars[self.response]

    def from_prediction(self, pred: dict, jac: dict | None = None):
        v = self.sign * float(pred[self.response][0])
        return v, None if jac is None else self.sign * jac[self.response][0]


class ResponseTerm(ScalarTerm):
    Options = ResponseOptions
