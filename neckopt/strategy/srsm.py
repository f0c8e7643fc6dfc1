"""``srsm`` — the Successive Response Surface Method with domain reduction (Stander & Craig 2002,
lsopt-methods.md §1): the loop of :mod:`neckopt.strategy.surface`, with the region of interest
panned and zoomed around each iteration's optimum.  Stops when the design change and the
objective change are under their tolerances (``and``/``or``) and the simulated optimum is no
worse than the best run so far (within the objective tolerance), when every range is at its
minimum, or at the iteration limit."""
from __future__ import annotations

import numpy as np

from .base import Outcome
from .domain_reduction import next_region
from .surface import SurfaceStrategy


class SRSM(SurfaceStrategy):
    def __init__(self, ctx):
        super().__init__(ctx)
        self.r_prev = np.array([self.spec.parameters[n].range_value for n in self.space.names])
        self.d_prev = np.zeros(self.space.n)

    def next_region(self, k, region, x_prev, x_opt, design_change):
        dr, space = self.st.domain_reduction, self.space
        region, mv = next_region(space, x_prev, x_opt, self.r_prev, self.d_prev, gamma_pan=dr.gamma_pan,
                                 gamma_osc=dr.gamma_osc, eta=dr.eta, min_range=dr.min_range, boundary=dr.boundary)
        full = space.upper - space.lower
        if k < self.n_iterations() and np.all(mv.range <= dr.min_range * full * (1 + 1e-9)) \
                and design_change < self.spec.strategy.tolerance.design:
            return region, Outcome("every range is at its minimum and the design no longer moves", k)
        self.r_prev, self.d_prev = mv.range, mv.d
        return region, None
