"""Design of experiments in a region of interest.

``make_design(kind, region, n_points, term_set, rng, fixed=...)`` returns the new points in
physical units; all designs are built in the region's normalised coordinates.
"""
from __future__ import annotations

import numpy as np

from ..terms import exponents
from . import classic
from .d_optimal import DesignError, candidate_grid, d_efficiency, select

DESIGNS = ("d_optimal", "lhs", "space_filling", "full_factorial", "koshal")


def make_design(kind: str, region, n_points: int, term_set: str, rng, *, fixed=None, exclude=None,
                levels: int = 3, max_candidates: int = 5000, restarts: int = 5) -> np.ndarray:
    """New design points (physical units) for the region; ``fixed`` (physical) are points that
    are already part of the design (for ``d_optimal`` the new points complement them) and
    ``exclude`` points that must not be proposed again (d_optimal only)."""
    n = len(region.lower)
    rng = np.random.default_rng(rng)
    fixed_z = None if fixed is None or len(fixed) == 0 else region.to_unit(np.atleast_2d(fixed))
    exclude_z = None if exclude is None or len(exclude) == 0 else region.to_unit(np.atleast_2d(exclude))
    if kind == "d_optimal":
        E = exponents(term_set, n)
        n_fixed = 0 if fixed_z is None else len(fixed_z)
        # a grid with room to choose: at least twice as many candidates as points
        while levels < 11 and levels ** n < 2 * (n_points + n_fixed) and (levels + 2) ** n <= max_candidates:
            levels += 2
        cand = candidate_grid(n, levels, max_candidates, rng)
        res = select(cand, n_points, E, fixed=fixed_z, exclude=exclude_z, restarts=restarts, rng=rng)
        z = cand[res.indices]
    elif kind == "lhs":
        z = classic.lhs(n, n_points, rng)
    elif kind == "space_filling":
        z = classic.space_filling(n, n_points, rng) if fixed_z is None else \
            classic.maximin_augment(n, n_points, fixed_z, rng)
    elif kind == "full_factorial":
        z = classic.full_factorial(n, levels)
    elif kind == "koshal":
        z = classic.koshal(n, term_set)
    else:
        raise ValueError(f"unknown design {kind!r}; choose from {DESIGNS}")
    return region.from_unit(z)


__all__ = ["make_design", "select", "candidate_grid", "d_efficiency", "DesignError", "DESIGNS"]
