"""Design of experiments in a region of interest.

``make_design(kind, region, n_points, term_set, rng, fixed=...)`` returns the new points in
physical units; all designs are built in the region's normalised coordinates.  The seam is
:mod:`neckopt.doe.base` (the :class:`Design` base and the :data:`DESIGNS` registry).
"""

from .base import DESIGNS, Design, DesignError, make_design
from .d_optimal import candidate_grid, d_efficiency, select

__all__ = ["make_design", "select", "candidate_grid", "d_efficiency", "DesignError", "DESIGNS", "Design"]
