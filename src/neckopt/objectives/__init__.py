"""The study's objective: terms (a registry, :mod:`neckopt.objectives.base`), the composite of
terms and constraints on runs and on surfaces, the feasibility tolerance and the best-run rule."""

from .base import (
    FEASIBLE_TOL,
    TERMS,
    Term,
    TermOptions,
    best_record,
    better,
    feasible,
    penalty,
    rank,
    rating_columns,
    rating_pairs,
    term_name,
)
from .composite import Composite, ConstraintBound, SurrogateObjective
from .curve import CurveTerm, rate_curve
from .scalar import ScalarTerm

__all__ = [
    "Composite",
    "SurrogateObjective",
    "ConstraintBound",
    "Term",
    "TermOptions",
    "TERMS",
    "CurveTerm",
    "ScalarTerm",
    "FEASIBLE_TOL",
    "feasible",
    "penalty",
    "rank",
    "rating_pairs",
    "rating_columns",
    "term_name",
    "rate_curve",
    "better",
    "best_record",
]
