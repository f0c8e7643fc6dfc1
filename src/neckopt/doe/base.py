"""The design seam: :class:`Design` and the registry :data:`DESIGNS`; :func:`make_design` places a
design of a registered kind in a region of interest and returns it in physical units.

A design plug-in works in the region's normalised coordinates ``[-1, 1]ⁿ``.  Its options (if
any) are a block of the study's ``strategy`` named by ``options_key`` (``d_optimal: {levels:
3}``); ``fixed_count`` says how many points it makes when the count is not the caller's to choose
(a full factorial, a Koshal design), so that a study asking for another count is told.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..registry import Options, Registry


class DesignError(ValueError):
    """No non-singular design exists for the requested model (too few candidates or points)."""


class Design(ABC):
    """A design of experiments in normalised coordinates."""

    Options: type[Options] | None = None  # its block in the study's strategy, if any
    options_key: str | None = None  # the name of that block
    discrete_aware = False  # ``make`` takes ``axes`` (allowed values per variable)

    @classmethod
    def fixed_count(cls, n: int, term_set: str, options) -> int | None:
        """The number of points the design makes whatever is asked, or ``None`` (it makes
        ``n_points``)."""
        return None

    @classmethod
    @abstractmethod
    def make(cls, n: int, n_points: int, term_set: str, rng, *, fixed=None, exclude=None, options=None) -> np.ndarray:
        """``n_points`` new points (n_points x n) in ``[-1, 1]ⁿ`` for a surface with polynomial
        ``term_set``; ``fixed`` are points already in the design, ``exclude`` points not to
        propose (normalised, or None)."""


#: ``strategy.design`` -> the Design class
DESIGNS = Registry(
    "design",
    {
        "d_optimal": "neckopt.doe.d_optimal:DOptimal",
        "lhs": "neckopt.doe.classic:LatinHypercube",
        "space_filling": "neckopt.doe.classic:SpaceFilling",
        "full_factorial": "neckopt.doe.classic:FullFactorial",
        "koshal": "neckopt.doe.classic:Koshal",
    },
)


def make_design(
    kind: str, region, n_points: int, term_set: str, rng, *, fixed=None, exclude=None, options=None, levels=None
) -> np.ndarray:
    """New design points (physical units) for the region; ``fixed`` (physical) are points that
    are already part of the design (a ``d_optimal`` design complements them) and ``exclude``
    points that must not be proposed again.  ``options``: the design's options block (default:
    its defaults).  ``levels``: per variable ``None`` or its allowed values (discrete variables):
    a design with ``axes`` in its signature chooses from them (D-optimal picks from the discrete
    candidates), any other has its points moved to the nearest allowed value."""
    design = DESIGNS.get(kind)
    if options is None and design.Options is not None:
        options = design.Options()
    n = len(region.lower)
    rng = np.random.default_rng(rng)
    fixed_z = None if fixed is None or len(fixed) == 0 else region.to_unit(np.atleast_2d(fixed))
    exclude_z = None if exclude is None or len(exclude) == 0 else region.to_unit(np.atleast_2d(exclude))
    axes = None
    if levels is not None and any(lv is not None for lv in levels):
        axes = [None if lv is None else region.to_unit_axis(k, lv) for k, lv in enumerate(levels)]
    kw = {"axes": axes} if axes is not None and design.discrete_aware else {}
    z = design.make(n, n_points, term_set, rng, fixed=fixed_z, exclude=exclude_z, options=options, **kw)
    if axes is not None:
        z = snap_to_axes(z, axes)
    return np.clip(region.from_unit(z), region.lower, region.upper)  # z = ±1 may round 1 ulp outside


def snap_to_axes(Z, axes) -> np.ndarray:
    """Each coordinate with allowed values (sorted) moved to the nearest of them (the lower one on
    a tie), by bisection: an integer variable may have a million values."""
    Z = np.array(Z, float)
    for k, ax in enumerate(axes):
        if ax is not None:
            ax = np.asarray(ax, float)
            j = np.clip(np.searchsorted(ax, Z[:, k]), 1, max(len(ax) - 1, 1))
            lower = ax[j - 1] if len(ax) > 1 else ax[np.zeros(len(j), int)]
            upper = ax[np.minimum(j, len(ax) - 1)]
            Z[:, k] = np.where(Z[:, k] - lower <= upper - Z[:, k], lower, upper)
    return Z
