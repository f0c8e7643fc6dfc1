"""``moo``: several objectives on metamodels with sequential updating (LS-OPT's MOO with
metamodels).  Each iteration evaluates, in one batch, space-filling points over the whole
space (augmenting those made so far) and the points the last iteration predicted on the Pareto
front; surfaces are fitted to every point so far; NSGA-II (pymoo; Deb et al. 2002) runs on the
surfaces and proposes the front's points for the next batch — spread over the front in objective
space, away from the runs already made.  ``iterations.csv`` holds the hypervolume of the
computed front per iteration (reference: ``reference_point``, or the worst of each objective in the
first iteration's runs plus 10 % of its spread); ``pareto.csv`` the non-dominated runs.
"""
from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ..metrics.pareto import hypervolume, non_dominated, reference_point
from ..objectives.composite import OPTIMIZER_SECONDS
from .base import IterationRecord, Outcome, conclude_iteration
from .surface import IterationPlan, SurfaceOptions, SurfaceStrategy, fit_diagnostics


class MOOOptions(SurfaceOptions):
    """The ``strategy`` keys of ``moo`` (besides those of the surface strategies)."""

    front_points: Literal["auto"] | Annotated[int, Field(ge=1, le=100_000)] = Field(
        "auto", description="moo: points taken from the predicted front per iteration (auto: as many as the design's)")
    population: int = Field(64, ge=8, le=100_000, description="moo: NSGA-II population on the metamodels")
    generations: int = Field(80, ge=1, le=100_000, description="moo: NSGA-II generations on the metamodels")
    reference_point: list[float] | None = Field(
        None, description="moo: the hypervolume's reference point, one value per objective (minimised: a "
                          "maximised objective's is its negative)")


class MOO(SurfaceStrategy):
    reliability_based = False
    Options = MOOOptions
    multi_objective = True
    start_run = False
    uses = ("type", "iterations", "points", "design", "surface", "front_points", "population", "generations",
            "reference_point", "d_optimal", "kriging")

    @classmethod
    def check(cls, spec):
        problems = super().check(spec)
        if not spec.multi_objective:
            problems.append((("strategy", "type"), "strategy 'moo' needs several objectives ('objectives:')"))
        ref = spec.strategy.reference_point
        if ref is not None and spec.multi_objective and len(ref) != len(spec.objectives):
            problems.append((("strategy", "reference_point"),
                             f"{len(ref)} values for {len(spec.objectives)} objectives"))
        return problems

    def design_kind(self, k: int = 1) -> str:
        return "space_filling" if self.st.design == "d_optimal" else self.st.design

    def first_design(self):
        plan = IterationPlan(1, self.space.full, self.design_kind(), self.N, "linear")
        X = self.points(plan, self.ctx.rng(1, 0))
        return [(f"iteration 1: {len(X)} points of a {plan.design} design over the whole space", X)]

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        from .surface import design_size
        n = design_size(spec.strategy, len(spec.parameters))
        front = n if spec.strategy.front_points == "auto" else int(spec.strategy.front_points)
        return n + front

    def run(self) -> Outcome:
        ctx, st, space = self.ctx, self.st, self.space
        groups = ctx.composite.groups
        n_front = self.N if st.front_points == "auto" else int(st.front_points)
        ref = None if st.reference_point is None else np.asarray(st.reference_point, float)
        proposed = np.zeros((0, space.n))
        K, hv = st.iterations, 0.0
        for k in range(1, K + 1):
            ctx.progress({"event": "iteration", "iteration": k, "of": K})
            earlier = [ctx.record(row) for row in ctx.store.member_runs(before=k) if row["status"] == "ok"]
            earlier = [r for r in earlier if r.ok]
            for r in earlier:
                ctx.store.add_member(k, r.id, "reused")
            X = self.points(IterationPlan(k, space.full, self.design_kind(), self.N, "linear", earlier), ctx.rng(k, 0))
            new = ctx.evaluate(np.vstack([X, proposed]) if len(proposed) else X, k, "doe")
            records = earlier + new
            ok = [r for r in records if r.ok]
            F = np.array([ctx.composite.objectives(r.terms) for r in ok]).reshape(len(ok), len(groups))
            feasible = np.array([r.feasible for r in ok], bool)
            if ref is None and feasible.any():
                ref = reference_point(F[feasible])
            front = feasible.copy()
            front[feasible] = non_dominated(F[feasible]) if feasible.any() else []
            hv = hypervolume(F[front], ref) if ref is not None and front.any() else 0.0
            surfaces = self._try_fit(records, space.full, self.spec.seed * 1000 + k)
            fit = ({n: fit_diagnostics(s) for n, s in {**surfaces.scalars, **surfaces.curves}.items()}
                   if surfaces else None)
            note = f"{int(front.sum())} non-dominated runs of {len(ok)}, hypervolume {hv:.6g}"
            proposed = np.zeros((0, space.n))
            if surfaces is not None and k < K:
                model = ctx.composite.surrogate(*surfaces)
                with model.time_limit(OPTIMIZER_SECONDS, f"NSGA-II on the metamodels of iteration {k}"):
                    PX, PF = predicted_front(model, groups, space, st, ctx.rng(k, 1000))
                proposed = spread(PX, PF, F[front] if front.any() else np.zeros((0, len(groups))),
                                  np.array([r.x for r in records]), n_front, space)
                note += f"; {len(proposed)} of {len(PX)} points of the predicted front proposed"
            conclude_iteration(ctx, IterationRecord(
                k, space.full, len(records), sum(not r.ok for r in new), note, fit=fit,
                analysed=surfaces is not None, event={"note": note, "hypervolume": hv},
                columns={"hypervolume": hv, "front_size": int(front.sum()),
                         "reference_point": None if ref is None else [float(v) for v in ref]}))
        if not ok:
            return Outcome(f"no successful run in {K} iterations", K, failed=True)
        return Outcome(f"reached the iteration limit ({K}): {int(front.sum())} non-dominated runs, "
                       f"hypervolume {hv:.6g}", K)


def predicted_front(model, groups, space, st, rng):
    """NSGA-II (pymoo) on the surfaces: the predicted Pareto set and its objectives."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    class OnSurfaces(Problem):
        def __init__(self):
            super().__init__(n_var=space.n, n_obj=len(groups), n_ieq_constr=len(model.cons),
                             xl=space.lower, xu=space.upper)

        def _evaluate(self, X, out, *args, **kwargs):
            out["F"] = model.objectives_many(X, groups)
            if model.cons:
                out["G"] = model.constraints_many(X)

    res = minimize(OnSurfaces(), NSGA2(pop_size=st.population), ("n_gen", st.generations),
                   seed=int(rng.integers(2 ** 31)), verbose=False)
    if res.X is None:
        return np.zeros((0, space.n)), np.zeros((0, len(groups)))
    PX = space.snap(np.atleast_2d(res.X)) if space.discrete else np.atleast_2d(res.X)
    return PX, np.atleast_2d(res.F)


def spread(PX, PF, computed, evaluated, n, space):
    """``n`` points of the predicted front, each in turn the one farthest (objectives scaled by the
    front's spread) from those chosen and from the computed front, and not a point already run."""
    if not len(PX):
        return PX
    lo, hi = PF.min(axis=0), PF.max(axis=0)
    scale = np.where(hi > lo, hi - lo, 1.0)
    Z = (PF - lo) / scale
    anchors = (computed - lo) / scale if len(computed) else np.zeros((0, PF.shape[1]))
    width = space.upper - space.lower
    fresh = np.array([np.min(np.abs((evaluated - x) / width).max(axis=1)) > 1e-6 if len(evaluated) else True
                      for x in PX])
    chosen = []
    dmin = np.min(np.linalg.norm(Z[:, None, :] - anchors[None, :, :], axis=2), axis=1) if len(anchors) \
        else np.full(len(Z), np.inf)
    dmin[~fresh] = -np.inf
    for _ in range(min(n, int(fresh.sum()))):
        j = int(np.argmax(dmin))
        if not np.isfinite(dmin[j]) and chosen:
            break
        chosen.append(j)
        dmin = np.minimum(dmin, np.linalg.norm(Z - Z[j], axis=1))
        dmin[j] = -np.inf
    return PX[chosen]
