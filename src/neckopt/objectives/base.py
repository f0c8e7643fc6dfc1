"""The objective-term seam and the decisions that belong to the objective: what an objective term
is (:class:`Term`, registry :data:`TERMS`), when a run is feasible (:data:`FEASIBLE_TOL`), which
run is best (:func:`rank`), and which histories are rated for every run (:func:`rating_pairs`).

A term plug-in is a :class:`Term` subclass with an ``Options`` model (its block in
``objective.terms``, with ``type: Literal["<name>"]``), ``needs`` (the kind of response it
reads: ``"history"`` or ``"scalar"``) and ``build(options, study, name)``, which returns the
term a :class:`~neckopt.objectives.Composite` evaluates on runs and on surfaces.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

from pydantic import Field

from ..registry import Options, Registry

#: a run whose scaled constraint violation is at most this is feasible
FEASIBLE_TOL = 1e-6

NAME = r"^[A-Za-z_][A-Za-z0-9_]*$"


class TermOptions(Options):
    """What every objective term has: the response it reads, a weight and an optional name."""

    response: str = Field(description="the response the term reads")
    weight: float = Field(1.0, ge=0, le=1e12, description="its weight in the sum")
    name: str | None = Field(
        None, pattern=NAME, description="its name in runs.csv and the report (default from its type and response)"
    )


class Term(ABC):
    """One term of the composite objective, evaluated from a run or from predicted outputs."""

    Options: type[TermOptions]
    needs: str = "scalar"  # the kind of response the term reads: "history" or "scalar"
    smooth: bool = True  # analytic gradient from the surfaces' gradients
    scatter_term: bool = False  # a standard deviation: on the metamodel only (a run has no spread)
    follows_loops: bool = False  # compares curves along their path: its target may go back (monotonic: false)

    name: str
    weight: float
    response: str

    @classmethod
    @abstractmethod
    def build(cls, options, study, name: str) -> "Term":
        """The term of ``options`` (its ``objective.terms`` entry) for ``study``."""

    @abstractmethod
    def from_run(self, histories: dict, scalars: dict) -> float:
        """The term's value for a simulated run's responses."""

    @abstractmethod
    def from_prediction(self, pred: dict, jac: dict | None = None):
        """``(value, gradient or None)`` from predicted outputs ``pred[output]`` and, with
        ``jac``, their Jacobians; an output is a scalar response or a curve term's samples."""

    @property
    def output(self) -> str:
        """The surface output this term reads: its response (curve terms: their own samples)."""
        return self.response


#: ``objective.terms[].type`` -> the Term class
TERMS = Registry(
    "objective term",
    {
        "curve_mse": "neckopt.objectives.curve:CurveMSETerm",
        "response": "neckopt.objectives.scalar:ResponseTerm",
        "cora": "neckopt.objectives.curve:CORATerm",
        "iso18571": "neckopt.objectives.curve:ISO18571Term",
        "curve_mapping": "neckopt.objectives.curve:CurveDistanceTerm",
        "frechet": "neckopt.objectives.curve:CurveDistanceTerm",
        "dtw": "neckopt.objectives.curve:CurveDistanceTerm",
    },
)


def term_name(term, index: int = 0) -> str:
    """The name of an ``objective.terms`` entry: its ``name``, else ``<type>_<response>`` (and
    ``_<statistic>`` for a robust term's mean or standard deviation)."""
    statistic = getattr(term, "statistic", "value")
    return term.name or f"{term.type}_{term.response}" + ("" if statistic == "value" else f"_{statistic}")


def penalty(violation) -> float:
    """The constraint violation counted against a run: 0 when feasible, unconstrained or unknown."""
    v = float(violation) if violation is not None else math.nan
    return max(v, 0.0) if math.isfinite(v) else 0.0


def feasible(violation) -> bool:
    return penalty(violation) <= FEASIBLE_TOL


def rank(violation, objective) -> tuple:
    """Sort key of successful runs, best first: feasible before infeasible, feasible ones by
    objective, infeasible ones by violation then objective (the one rule for the best run)."""
    p = penalty(violation)
    return (0, float(objective)) if p <= FEASIBLE_TOL else (1, p, float(objective))


def better(a, b) -> bool:
    """Run ``a`` is better than run ``b`` (both successful) by :func:`rank`."""
    return rank(a.violation, a.objective) < rank(b.violation, b.objective)


def best_record(records, best=None):
    """The best successful run of ``records`` and ``best`` (objects with ``ok``, ``violation``,
    ``objective``)."""
    for r in records:
        if r.ok and (best is None or better(r, best)):
            best = r
    return best


def rating_pairs(spec) -> list:
    """The (response, target) pairs rated with CORA and ISO/TS 18571 for every run: the study's
    ``ratings``, else the curve terms of its objective (none when its strategy rates no run by
    default: ``bayes`` through the evaluator); the first of each pair kept."""
    if spec.ratings is None:
        from ..strategy.base import STRATEGIES

        if not STRATEGIES.get(spec.strategy.type).rates_runs(spec):
            return []
    pairs = spec.ratings if spec.ratings is not None else [t for t in spec.terms if hasattr(t, "target")]
    out, seen = [], set()
    for p in pairs:
        if (p.response, p.target) not in seen:
            seen.add((p.response, p.target))
            out.append(p)
    return out


def rating_columns(spec) -> list[str]:
    """Columns of the per-run ratings: ``cora:<response>``, ``iso18571:<response>`` of each rated
    history, and ``cora:mean``, ``iso18571:mean`` (the colon keeps them apart from term names)."""
    resp = list(dict.fromkeys(p.response for p in rating_pairs(spec)))
    if not resp:
        return []
    return [f"{k}:{r}" for k in ("cora", "iso18571") for r in resp] + ["cora:mean", "iso18571:mean"]
