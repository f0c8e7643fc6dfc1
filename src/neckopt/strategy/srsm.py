"""``srsm`` — the Successive Response Surface Method with domain reduction (Stander & Craig 2002,
docs/reference/lsopt-methods.md §1): the loop of :mod:`neckopt.strategy.surface`, with the region of interest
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
seen, which a design placed for fitting does not aim at.

An **end-game** (``end_game: {iterations: E}``) keeps going where the tolerances would stop a
study that has not finished: when the last iteration still improved the best objective beyond
its threshold, or the surfaces are ill-conditioned (the range-scaled Jacobian of the curve
residuals has a condition number over ``condition_number``, or a parameter's 95 % interval is
wider than ``determined_width`` of its range: :mod:`neckopt.objectives.least_squares`).  The
same holds at the iteration limit, for E more iterations.  In the end-game the region does not
contract along the weakest direction of an ill-conditioned fit, and grows by 1/η in a parameter
whose predicted optimum is on the region's edge (the trust-region rule of Conn, Gould & Toint
2000, §6.1, for a step that reached the bound): a flat valley is followed instead of zoomed
into.  It ends when ``patience`` iterations in a row improve the best objective by no more than
``max(tolerance · |f|, 2 · noise)`` — the computed objective has stopped improving beyond its
noise — or after E iterations."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ..objectives import FEASIBLE_TOL
from ..objectives.least_squares import DETERMINED_WIDTH, surface_identifiability
from ..optimize.infill import expected_improvement_batch, portfolio_batch
from ..registry import Options
from .base import Outcome
from .domain_reduction import end_game_range, next_region
from .surface import SurfaceOptions, SurfaceStrategy, design_size

#: ``global_iterations: auto`` (E, chosen on benchmarks/global_peers.py): the global phase leaves
#: the last AUTO_LOCAL share of the iterations (at least 2) to the domain reduction; after half of
#: its iterations it ends earlier once the largest expected improvement over the whole space is
#: under AUTO_EI_STOP of the range of the objective values (the model expects nothing more).  On
#: permuted Hartmann-6 the expected improvement was 7e-5 of the range one round before a batch
#: found the global basin: a larger threshold, or an earlier exit, would have stopped short of it
AUTO_LOCAL = 0.2
AUTO_EI_STOP = 1e-5
#: a second basin kept alive during the domain reduction gets points in the iteration after this
#: many of its iterations in a row without improving its own best, then no more (it is beaten) (E)
SECOND_PATIENCE = 1


def auto_global_iterations(iterations: int) -> int:
    """The most global iterations ``global_iterations: auto`` runs of ``iterations``."""
    return max(1, iterations - max(2, math.ceil(AUTO_LOCAL * iterations)))


#: a parameter whose loading in the (unit) weakest direction is at least this keeps its range in
#: the end-game (E): 0.3 takes the two or three parameters that trade off along a valley
WEAK_LOADING = 0.3


class EndGame(Options):
    """SRSM's end-game (issue #21).  The defaults are this project's choices (E), not LS-OPT's."""

    iterations: int = Field(
        0,
        ge=0,
        le=1000,
        description="at most this many iterations after the study would have stopped unfinished (0: no end-game)",
    )
    patience: int = Field(
        2,
        ge=1,
        le=100,
        description="end after this many iterations in a row that improve the "
        "best objective by no more than the threshold",
    )
    tolerance: float = Field(
        1e-3,
        gt=0,
        le=1,
        description="improvement of the best objective, relative to it, "
        "under which an iteration counts as no improvement",
    )
    noise: float = Field(
        0.0,
        ge=0,
        description="standard deviation of the computed objective's noise (objective "
        "units; 0: a deterministic solver); improvements under twice it "
        "do not count",
    )
    condition_number: float = Field(
        1e3,
        gt=1,
        description="surfaces whose range-scaled residual Jacobian has a larger condition number are ill-conditioned",
    )
    determined_width: float = Field(
        DETERMINED_WIDTH,
        gt=0,
        le=10,
        description="a parameter whose 95 % interval "
        "is wider than this fraction of its range is not determined by the data",
    )


class SRSMOptions(SurfaceOptions):
    global_iterations: Literal["auto"] | Annotated[int, Field(ge=0, le=1000)] = Field(
        0,
        description="iterations over the whole design space, keeping every point, before the domain "
        "reduction starts (a global phase for multimodal problems); auto: a portfolio of "
        "expected-improvement points, left when the model expects no more improvement "
        "(docs/strategies.md)",
    )
    infill: Literal["design", "expected_improvement"] = Field(
        "design",
        description="how the new points of an iteration after the first are chosen: by the design, or "
        "by batch expected improvement on a Kriging model of the objective values",
    )
    end_game: EndGame = EndGame()


class SRSM(SurfaceStrategy):
    Options = SRSMOptions
    uses = SurfaceStrategy.uses + ("global_iterations", "infill", "end_game")

    def __init__(self, ctx):
        super().__init__(ctx)
        self.auto = self.st.global_iterations == "auto"
        self.G = auto_global_iterations(self.st.iterations) if self.auto else self.st.global_iterations
        self.r_prev = (
            self.space.upper - self.space.lower
            if self.G
            else np.array([self.spec.parameters[n].range_value for n in self.space.names])
        )
        self.d_prev = np.zeros(self.space.n)
        self.ei = self.st.infill == "expected_improvement" or self.auto
        self._second = None  # auto: the best value of the second basin kept alive, its stale count
        self._second_off = False  # ... and whether it was beaten
        self.eg = self.st.end_game
        self._eg_from = None  # the iteration whose conclusion started the end-game
        self._eg_why = ""  # ... and why, for the stop reason
        self._eg_stale = 0  # iterations in a row without an improvement beyond the threshold
        self._eg_best = None  # the best run when the last iteration concluded
        self._ill = ""  # why the last fitted iteration's surfaces are ill-conditioned ("" if not)
        self._weak = None  # ... and the parameters on their weakest direction (a mask)
        self._ending = False  # a stop was decided without an end-game

    @classmethod
    def check(cls, spec):
        problems = super().check(spec)
        st = spec.strategy
        auto = st.global_iterations == "auto"
        if not auto and st.global_iterations > st.iterations:
            problems.append(
                (
                    ("strategy", "global_iterations"),
                    f"{st.global_iterations} global iterations of {st.iterations} in all",
                )
            )
        if auto and st.infill == "design" and "infill" in st.model_fields_set:
            problems.append(
                (
                    ("strategy", "infill"),
                    "global_iterations 'auto' chooses its points by "
                    "expected improvement; 'infill: design' contradicts it",
                )
            )
        if st.infill == "expected_improvement" or auto:
            key = ("strategy", "global_iterations" if auto else "infill")
            what = "global_iterations 'auto'" if auto else "expected-improvement infill"
            if any(p.type != "continuous" for p in spec.parameters.values()):
                problems.append((key, f"{what} needs continuous parameters"))
            if st.design == "user":
                problems.append((key, f"{what} and design 'user' exclude each other"))
        return problems

    @classmethod
    def max_iterations(cls, spec) -> int:
        return spec.strategy.iterations + spec.strategy.end_game.iterations

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        st = spec.strategy
        if st.global_iterations or st.infill == "expected_improvement":
            return design_size(st, len(spec.parameters)) + 1  # `points` new ones and the verification
        return super().runs_per_iteration(spec)

    # ------------------------------------------------------------------ hooks
    def _global(self, k) -> bool:
        return k <= self.G

    def n_iterations(self) -> int:
        return self.max_iterations(self.spec)

    def first_region(self):
        return self.space.full if self.G else super().first_region()

    def reuse(self, k: int) -> str:
        return "region" if self._global(k) or self.ei else self.st.reuse_points

    def design_kind(self, k: int = 1) -> str:
        if self._global(k) and self.st.design == "d_optimal":  # a design for the whole space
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
        pending = [p for p in plan.fixed if isinstance(p, np.ndarray)]  # run in this round, no value yet
        runs = [
            (row, x)
            for row, x in self.earlier_runs(plan.k, pending)
            if row["objective"] is not None and np.isfinite(row["objective"])
        ]
        rows = [row for row, _ in runs]
        X = np.array([x for _, x in runs])
        y = np.array([row["objective"] for row in rows])
        violation = None
        if self.ctx.composite.constraints:
            violation = np.array([max(r["violation"] or 0.0, 0.0) for r in rows])
        if self.auto:
            return self._portfolio(plan, rng, X, y, pending, violation)
        return expected_improvement_batch(
            X,
            y,
            plan.n_new,
            self.space.full,
            rng,
            within=plan.region,
            pending=pending,
            violation=violation,
            tolerance=FEASIBLE_TOL,
            seed=self.spec.seed * 1000 + plan.k,
        )

    def _portfolio(self, plan, rng, X, y, pending, violation):
        """``global_iterations: auto``'s points (:func:`~neckopt.optimize.infill.portfolio_batch`);
        in the global phase, it ends with this iteration once the model expects no more
        improvement; in the domain reduction, the best basin outside the region keeps some points
        until it is beaten (:data:`SECOND_PATIENCE` iterations without improving its own best)."""
        k, glob = plan.k, self._global(plan.k)
        batch = portfolio_batch(
            X,
            y,
            plan.n_new,
            self.space.full,
            rng,
            within=plan.region,
            pending=pending,
            violation=violation,
            tolerance=FEASIBLE_TOL,
            seed=self.spec.seed * 1000 + k,
            second=not glob and not self._second_off,
        )
        if batch.second is not None:  # its best so far, against the best when it was last kept
            f2 = float(y[batch.second])
            stale = 0 if self._second is None or f2 < self._second[0] - 1e-12 else self._second[1] + 1
            self._second = (min(f2, self._second[0]) if self._second else f2, stale)
            self._second_off = stale >= SECOND_PATIENCE  # this iteration is its last
        if glob and 2 * k >= auto_global_iterations(self.st.iterations) and k < self.G and batch.ei_max < AUTO_EI_STOP:
            self.G = k  # the model expects no more: this is the last global iteration
            self.ctx.progress(
                {
                    "event": "global_phase",
                    "iteration": k,
                    "note": f"the global phase ends at iteration {k}: the largest expected "
                    f"improvement is {batch.ei_max:.2g} of the objective's range",
                }
            )
        return batch.points

    def fitted(self, it):
        if not self.eg.iterations or it.model is None:
            return
        space = self.space
        ident = surface_identifiability(
            self.ctx.composite,
            it.model,
            it.x_opt,
            space.names,
            space.lower,
            space.upper,
            determined_width=self.eg.determined_width,
        )
        self._ill = self._ill_conditioned(ident)
        self._weak = np.abs(ident["weakest_direction"].to_numpy(float)) >= WEAK_LOADING if self._ill else None
        if self._ill:
            it.message += f"; {self._ill}"

    def stop_after(self, k, within, behind, design_change, objective_change):
        self._track_best()
        if self._global(k):
            return None
        if self._eg_from is not None:
            if self._eg_stale >= self.eg.patience:
                return Outcome(
                    f"{self._eg_why}; end-game over: {self.eg.patience} iterations in a "
                    f"row improved the best objective by no more than {self._threshold():.3g}",
                    k,
                )
            return None
        stop = super().stop_after(k, within, behind, design_change, objective_change)
        return stop if stop is None or not self._start_end_game(k, stop.stop_reason) else None

    def next_region(self, k, region, x_prev, x_opt, design_change):
        if k < self.G:  # the global phase keeps the whole space
            return self.space.full, None
        dr, space = self.st.domain_reduction, self.space
        if self.auto and self._best is not None and self._best.ok and not region.contains(self._best.x)[0]:
            x_opt = self._best.x  # a basin outside the region beat it: the region moves there
        if self._eg_from is not None:
            region, self.r_prev = self._end_game_region(region, x_opt)
            if k == self.n_iterations():
                return region, Outcome(
                    f"{self._eg_why}; the end-game reached its limit ({self.eg.iterations} iterations)", k
                )
            return region, None
        region, mv = next_region(
            space,
            x_prev,
            x_opt,
            self.r_prev,
            self.d_prev,
            gamma_pan=dr.gamma_pan,
            gamma_osc=dr.gamma_osc,
            eta=dr.eta,
            min_range=dr.min_range,
            boundary=dr.boundary,
        )
        K, reason, full = self.st.iterations, "", space.upper - space.lower
        if k == K < self.n_iterations():  # the iteration limit, with an end-game after it
            reason = f"reached the iteration limit ({K})"
        elif (
            k < K
            and np.all(mv.range <= dr.min_range * full * (1 + 1e-9))
            and design_change < self.spec.strategy.tolerance.design
        ):
            reason = "every range is at its minimum and the design no longer moves"
        if reason and not self._start_end_game(k, reason):
            return region, Outcome(reason, k)
        self.r_prev, self.d_prev = mv.range, mv.d
        return region, None

    # ------------------------------------------------------------------ the end-game
    def _threshold(self) -> float:
        f = self._eg_best.objective if self._eg_best is not None and self._eg_best.ok else 0.0
        return max(self.eg.tolerance * abs(f), 2.0 * self.eg.noise)

    def _track_best(self):
        """Count the iterations in a row that did not improve the best run beyond the threshold."""
        best, before = self._best, self._eg_best
        if best is None or best is before:
            improved = False
        elif before is None or (best.feasible and not before.feasible):
            improved = True
        else:
            improved = before.objective - best.objective > self._threshold()
        self._eg_best = best
        self._eg_stale = 0 if improved else self._eg_stale + 1

    def _ill_conditioned(self, t) -> str:
        """Why the identifiability table ``t`` of an iteration's surfaces says they are
        ill-conditioned, or "" (also without a table: no curve_mse term)."""
        if t is None:
            return ""
        loose = [n for n, d in zip(self.space.names, t["determined"]) if not d]
        cond = float(t["condition_number"].iloc[0])
        out = []
        if cond > self.eg.condition_number:
            out.append(f"condition number {cond:.3g}")
        if loose:
            out.append(f"not determined: {', '.join(loose)}")
        return "ill-conditioned surfaces (" + "; ".join(out) + ")" if out else ""

    def _start_end_game(self, k, reason) -> bool:
        """At a stop for ``reason``: whether the study is unfinished, and so starts its end-game."""
        if not self.eg.iterations or self._eg_from is not None or self._ending:
            return False
        why = self._ill or (
            f"the best objective improved within the last {self.eg.patience} iterations"
            if self._eg_stale < self.eg.patience
            else ""
        )
        if not why:
            self._ending = True  # the study stops here: its last verification starts nothing
            return False
        self._eg_from, self._eg_why = k, f"at iteration {k}: {reason}, but {why}"
        self._eg_stale = 0  # the end-game's own region rule gets its patience
        self.ctx.progress(
            {
                "event": "end_game",
                "iteration": k,
                "note": f"{reason}, but {why}: an end-game of at most {self.eg.iterations} iterations",
            }
        )
        return True

    def _end_game_region(self, region, x_opt):
        """The next region in the end-game (:func:`~.domain_reduction.end_game_range`)."""
        dr, space = self.st.domain_reduction, self.space
        r = end_game_range(space, region, x_opt, self.r_prev, eta=dr.eta, min_range=dr.min_range, keep=self._weak)
        return space.region_around(x_opt, r, dr.boundary), r
