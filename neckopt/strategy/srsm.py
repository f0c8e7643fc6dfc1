"""``srsm`` — the Successive Response Surface Method with domain reduction (Stander & Craig 2002,
lsopt-methods.md §1): the loop of :mod:`neckopt.strategy.surface`, with the region of interest
panned and zoomed around each iteration's optimum.  Stops when the design change and the
objective change are under their tolerances (``and``/``or``) and the simulated optimum is no
worse than the best run so far (within the objective tolerance), when every range is at its
minimum, or at the iteration limit.

For multimodal problems, a **global phase** (``global_iterations: G``) first runs G iterations
over the whole design space, keeping every point (LS-OPT's sequential strategy), before the
region starts to shrink around the optimum of the last of them; the tolerances cannot end the
study during it.  ``infill: expected_improvement`` chooses the new points of every iteration
after the first by batch expected improvement on a Kriging model of the objective values run so
far (:mod:`neckopt.optimize.infill`; EGO, Jones et al. 1998) inside the iteration's region,
instead of a design: the points go where the objective is likely to be lower than anything
seen, which a design placed for fitting does not aim at."""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..objectives import FEASIBLE_TOL
from ..optimize.infill import expected_improvement_batch
from .base import Outcome
from .domain_reduction import next_region
from .surface import SurfaceOptions, SurfaceStrategy, design_size


class SRSMOptions(SurfaceOptions):
    global_iterations: int = Field(
        0, ge=0, le=1000, description="iterations over the whole design space, keeping every point, before the "
                                      "domain reduction starts (a global phase for multimodal problems)")
    infill: Literal["design", "expected_improvement"] = Field(
        "design", description="how the new points of an iteration after the first are chosen: by the design, or "
                              "by batch expected improvement on a Kriging model of the objective values")


class SRSM(SurfaceStrategy):
    Options = SRSMOptions
    uses = SurfaceStrategy.uses + ("global_iterations", "infill")

    def __init__(self, ctx):
        super().__init__(ctx)
        self.r_prev = np.array([self.spec.parameters[n].range_value for n in self.space.names])
        self.d_prev = np.zeros(self.space.n)
        self.G = self.st.global_iterations
        self.ei = self.st.infill == "expected_improvement"
        if self.G:
            self.r_prev = self.space.upper - self.space.lower

    @classmethod
    def check(cls, spec):
        problems = super().check(spec)
        st = spec.strategy
        if st.global_iterations > st.iterations:
            problems.append((("strategy", "global_iterations"), f"{st.global_iterations} global iterations of "
                                                                f"{st.iterations} in all"))
        if st.infill == "expected_improvement":
            if any(p.type != "continuous" for p in spec.parameters.values()):
                problems.append((("strategy", "infill"), "expected-improvement infill needs continuous parameters"))
            if st.design == "user":
                problems.append((("strategy", "infill"), "expected-improvement infill and design 'user' exclude "
                                                         "each other"))
        return problems

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        st = spec.strategy
        if st.global_iterations or st.infill == "expected_improvement":
            return design_size(st, len(spec.parameters)) + 1     # `points` new ones and the verification
        return super().runs_per_iteration(spec)

    # ------------------------------------------------------------------ hooks
    def _global(self, k) -> bool:
        return k <= self.G

    def first_region(self):
        return self.space.full if self.G else super().first_region()

    def reuse(self, k: int) -> str:
        return "region" if self._global(k) or self.ei else self.st.reuse_points

    def design_kind(self, k: int = 1) -> str:
        if self._global(k) and self.st.design == "d_optimal":     # a design for the whole space
            return "space_filling"
        return super().design_kind(k)

    def n_new(self, fixed, k: int) -> int:
        return self.N if self._global(k) or self.ei else super().n_new(fixed, k)

    def plan(self, k, region, fixed):
        plan = super().plan(k, region, fixed)
        if self.ei and k > 1:
            plan.design = "expected_improvement"
        return plan

    def points(self, plan, rng, exclude=()):
        if plan.design != "expected_improvement":
            return super().points(plan, rng, exclude)
        pending = [p for p in plan.fixed if isinstance(p, np.ndarray)]   # run in this round, no value yet
        runs = [(row, x) for row, x in self.earlier_runs(plan.k, pending)
                if row["objective"] is not None and np.isfinite(row["objective"])]
        rows = [row for row, _ in runs]
        X = np.array([x for _, x in runs])
        y = np.array([row["objective"] for row in rows])
        violation = None
        if self.ctx.composite.constraints:
            violation = np.array([max(r["violation"] or 0.0, 0.0) for r in rows])
        return expected_improvement_batch(X, y, plan.n_new, self.space.full, rng, within=plan.region,
                                          pending=pending, violation=violation, tolerance=FEASIBLE_TOL,
                                          seed=self.spec.seed * 1000 + plan.k)

    def stop_after(self, k, within, behind, design_change, objective_change):
        return None if self._global(k) else super().stop_after(k, within, behind, design_change, objective_change)

    def next_region(self, k, region, x_prev, x_opt, design_change):
        if k < self.G:                      # the global phase keeps the whole space
            return self.space.full, None
        dr, space = self.st.domain_reduction, self.space
        region, mv = next_region(space, x_prev, x_opt, self.r_prev, self.d_prev, gamma_pan=dr.gamma_pan,
                                 gamma_osc=dr.gamma_osc, eta=dr.eta, min_range=dr.min_range, boundary=dr.boundary)
        full = space.upper - space.lower
        if k < self.n_iterations() and np.all(mv.range <= dr.min_range * full * (1 + 1e-9)) \
                and design_change < self.spec.strategy.tolerance.design:
            return region, Outcome("every range is at its minimum and the design no longer moves", k)
        self.r_prev, self.d_prev = mv.range, mv.d
        return region, None
