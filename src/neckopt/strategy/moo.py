"""``moo``: several objectives on metamodels with sequential updating (LS-OPT's MOO with
metamodels).  Each iteration evaluates, in one batch, space-filling points over the whole
space (augmenting those made so far) and the points the last iteration predicted on the Pareto
front; surfaces are fitted to every point so far; NSGA-II (pymoo; Deb et al. 2002) runs on the
surfaces and proposes the front's points for the next batch — spread over the front in objective
space, away from the runs already made (``front_infill: spread``).  ``front_infill: hypervolume``
chooses those points by the hypervolume improvement of Kriging models' lower confidence bounds
instead, a batch by the Kriging believer (:mod:`neckopt.optimize.front_infill`), with
``space_filling`` of the iteration's points space-filling (``auto``: a share that follows the
models' error at the last infill points, :data:`SHARE_MIN` to :data:`SHARE_MAX`).
``iterations.csv`` holds the hypervolume of the computed front per iteration (reference:
``reference_point``, or the worst of each objective in the first iteration's runs plus 10 % of
its spread); ``pareto.csv`` the non-dominated runs.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ..metrics.pareto import hypervolume, non_dominated, reference_point
from ..objectives.composite import OPTIMIZER_SECONDS
from .base import IterationRecord, Outcome, conclude_iteration
from .surface import IterationPlan, SurfaceOptions, SurfaceStrategy, design_size, fit_diagnostics

#: the adaptive space-filling share (``space_filling: auto``): between these fractions of an
#: iteration's points, SHARE_PER_ERROR × the models' median error at the last infill points (a
#: fraction of the front's extent to the reference point)
SHARE_MIN, SHARE_MAX, SHARE_PER_ERROR = 0.1, 0.5, 2.5


class MOOOptions(SurfaceOptions):
    """The ``strategy`` keys of ``moo`` (besides those of the surface strategies)."""

    front_points: Literal["auto"] | Annotated[int, Field(ge=1, le=100_000)] = Field(
        "auto", description="moo: points taken from the predicted front per iteration (auto: as many as the design's)"
    )
    population: int = Field(64, ge=8, le=100_000, description="moo: NSGA-II population on the metamodels")
    generations: int = Field(80, ge=1, le=100_000, description="moo: NSGA-II generations on the metamodels")
    reference_point: list[float] | None = Field(
        None,
        description="moo: the hypervolume's reference point, one value per objective (minimised: a "
        "maximised objective's is its negative)",
    )
    front_infill: Literal["spread", "hypervolume"] = Field(
        "spread",
        description="moo: how an iteration's points besides the space-filling ones are chosen: spread "
        "(over the front NSGA-II predicts on the surfaces) or hypervolume (the "
        "largest hypervolume improvement of the Kriging models' lower confidence bound, "
        "a batch by the Kriging believer)",
    )
    space_filling: Literal["auto"] | Annotated[int, Field(ge=0, le=100_000)] = Field(
        "auto",
        description="moo with front_infill hypervolume: space-filling points of an iteration after the first "
        "(auto: adaptive, from 50 % of the iteration's points while the models mispredict "
        "the last infill points down to 10 % when they predict them within 4 % of the "
        "front's extent); the iteration's other points are infill points",
    )


class MOO(SurfaceStrategy):
    reliability_based = False
    Options = MOOOptions
    multi_objective = True
    start_run = False
    uses = (
        "type",
        "iterations",
        "points",
        "design",
        "surface",
        "front_points",
        "population",
        "generations",
        "reference_point",
        "front_infill",
        "space_filling",
        "d_optimal",
        "kriging",
    )

    @classmethod
    def check(cls, spec):
        problems = super().check(spec)
        if not spec.multi_objective:
            problems.append((("strategy", "type"), "strategy 'moo' needs several objectives ('objectives:')"))
        ref = spec.strategy.reference_point
        total = design_size(spec.strategy, len(spec.parameters)) + cls._front_points(spec)
        sf = spec.strategy.space_filling
        if spec.strategy.front_infill == "spread" and "space_filling" in spec.strategy.model_fields_set:
            problems.append(
                (
                    ("strategy", "space_filling"),
                    "space_filling is read with front_infill: hypervolume "
                    "(spread runs the design's points every iteration)",
                )
            )
        if spec.strategy.front_infill == "hypervolume" and sf != "auto" and int(sf) > total:
            problems.append(
                (("strategy", "space_filling"), f"{sf} space-filling points, more than the {total} of an iteration")
            )
        if ref is not None and spec.multi_objective and len(ref) != len(spec.objectives):
            problems.append(
                (("strategy", "reference_point"), f"{len(ref)} values for {len(spec.objectives)} objectives")
            )
        return problems

    def design_kind(self, k: int = 1) -> str:
        return "space_filling" if self.st.design == "d_optimal" else self.st.design

    def first_design(self):
        plan = IterationPlan(1, self.space.full, self.design_kind(), self.N, "linear")
        X = self.points(plan, self.ctx.rng(1, 0))
        return [(f"iteration 1: {len(X)} points of a {plan.design} design over the whole space", X)]

    @classmethod
    def _front_points(cls, spec) -> int:
        n = design_size(spec.strategy, len(spec.parameters))
        return n if spec.strategy.front_points == "auto" else int(spec.strategy.front_points)

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        return design_size(spec.strategy, len(spec.parameters)) + cls._front_points(spec)

    def run(self) -> Outcome:
        ctx, st, space = self.ctx, self.st, self.space
        groups = ctx.composite.groups
        n_front = self.N if st.front_points == "auto" else int(st.front_points)
        total = self.N + n_front  # the points of an iteration after the first
        ref = None if st.reference_point is None else np.asarray(st.reference_point, float)
        proposed, believed = np.zeros((0, space.n)), np.zeros((0, len(groups)))
        n_sf = self.N
        K, hv = st.iterations, 0.0
        for k in range(1, K + 1):
            ctx.progress({"event": "iteration", "iteration": k, "of": K})
            earlier = [ctx.record(row) for row in ctx.store.member_runs(before=k) if row["status"] == "ok"]
            earlier = [r for r in earlier if r.ok]
            for r in earlier:
                ctx.store.add_member(k, r.id, "reused")
            if k > 1 and st.front_infill == "hypervolume":  # the space-filling points fill what the infill leaves
                n_sf = total - len(proposed)
            X = (
                self.points(IterationPlan(k, space.full, self.design_kind(), n_sf, "linear", earlier), ctx.rng(k, 0))
                if n_sf > 0
                else np.zeros((0, space.n))
            )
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
            fit = (
                {n: fit_diagnostics(s) for n, s in {**surfaces.scalars, **surfaces.curves}.items()}
                if surfaces
                else None
            )
            note = f"{int(front.sum())} non-dominated runs of {len(ok)}, hypervolume {hv:.6g}"
            error = self._infill_error(new[len(X) :], believed, F[front], ref)
            proposed, believed = np.zeros((0, space.n)), np.zeros((0, len(groups)))
            if surfaces is not None and k < K:
                model = ctx.composite.surrogate(*surfaces)
                with model.time_limit(OPTIMIZER_SECONDS, f"NSGA-II on the metamodels of iteration {k}"):
                    PX, PF = predicted_front(model, groups, space, st, ctx.rng(k, 1000))
                if st.front_infill == "hypervolume" and ref is not None:
                    share = self._share(error, k)
                    n_infill = total - (round(share * total) if st.space_filling == "auto" else int(st.space_filling))
                    proposed, believed = self._hypervolume_infill(model, ok, F, F[front], PX, n_infill, ref, k)
                    note += f"; {len(proposed)} infill points of largest hypervolume improvement" + (
                        f" (models' error at the last ones {error:.3g} of the front's extent)"
                        if np.isfinite(error)
                        else ""
                    )
                else:
                    proposed = spread(
                        PX,
                        PF,
                        F[front] if front.any() else np.zeros((0, len(groups))),
                        np.array([r.x for r in records]),
                        n_front,
                        space,
                    )
                    note += f"; {len(proposed)} of {len(PX)} points of the predicted front proposed"
            conclude_iteration(
                ctx,
                IterationRecord(
                    k,
                    space.full,
                    len(records),
                    sum(not r.ok for r in new),
                    note,
                    fit=fit,
                    analysed=surfaces is not None,
                    event={"note": note, "hypervolume": hv},
                    columns={
                        "hypervolume": hv,
                        "front_size": int(front.sum()),
                        "reference_point": None if ref is None else [float(v) for v in ref],
                    },
                ),
            )
        if not ok:
            return Outcome(f"no successful run in {K} iterations", K, failed=True)
        return Outcome(
            f"reached the iteration limit ({K}): {int(front.sum())} non-dominated runs, hypervolume {hv:.6g}", K
        )

    def _hypervolume_infill(self, model, ok, F, front, PX, n, ref, k):
        """``n`` points by :func:`~neckopt.optimize.front_infill.hypervolume_batch` on Kriging models
        of the objectives of the runs ``ok``; candidates also the predicted front ``PX`` and NSGA-II's
        front of the models' lower confidence bounds."""
        from ..optimize.front_infill import BETA, fit_objective_models, hypervolume_batch, lcb_front
        from ..surrogate import one_blas_thread

        st, space = self.st, self.space
        if n <= 0 or not len(ok):
            return np.zeros((0, space.n)), np.zeros((0, F.shape[1]))
        X = np.array([r.x for r in ok])
        seed = self.spec.seed * 1000 + k
        with one_blas_thread():
            gps = fit_objective_models(space.full.to_unit(X), F, seed)
            optimistic = lcb_front(
                gps, space.full, BETA, st.population, st.generations, int(self.ctx.rng(k, 1001).integers(2**31))
            )
        feasible = (lambda W: np.all(model.constraints_many(W) <= 0, axis=1)) if model.cons else None
        P, mu = hypervolume_batch(
            X,
            F,
            front,
            n,
            space.full,
            self.ctx.rng(k, 1002),
            ref,
            extra=np.vstack([PX, optimistic]),
            seed=seed,
            feasible=feasible,
        )
        if space.discrete:
            P = space.snap(P)
        return P, mu

    def _infill_error(self, new, believed, front, ref) -> float:
        """The models' median error at the last infill points ``new`` (their predicted means
        ``believed``), as a fraction of the front's extent to the reference point; NaN if none."""
        pairs = [(self.ctx.composite.objectives(r.terms), m) for r, m in zip(new, believed) if r.ok]
        if not pairs or ref is None or not len(front):
            return float("nan")
        extent = np.maximum(ref - front.min(axis=0), 1e-12)
        return float(np.median([np.abs((np.asarray(y) - m) / extent) for y, m in pairs]))

    @staticmethod
    def _share(error, k) -> float:
        """The space-filling share of iteration k + 1 (``space_filling: auto``)."""
        return SHARE_MAX if not np.isfinite(error) else float(np.clip(SHARE_PER_ERROR * error, SHARE_MIN, SHARE_MAX))


def predicted_front(model, groups, space, st, rng):
    """NSGA-II (pymoo) on the surfaces: the predicted Pareto set and its objectives."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    class OnSurfaces(Problem):
        def __init__(self):
            super().__init__(
                n_var=space.n, n_obj=len(groups), n_ieq_constr=len(model.cons), xl=space.lower, xu=space.upper
            )

        def _evaluate(self, X, out, *args, **kwargs):
            out["F"] = model.objectives_many(X, groups)
            if model.cons:
                out["G"] = model.constraints_many(X)

    res = minimize(
        OnSurfaces(),
        NSGA2(pop_size=st.population),
        ("n_gen", st.generations),
        seed=int(rng.integers(2**31)),
        verbose=False,
    )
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
    fresh = np.array(
        [np.min(np.abs((evaluated - x) / width).max(axis=1)) > 1e-6 if len(evaluated) else True for x in PX]
    )
    chosen = []
    dmin = (
        np.min(np.linalg.norm(Z[:, None, :] - anchors[None, :, :], axis=2), axis=1)
        if len(anchors)
        else np.full(len(Z), np.inf)
    )
    dmin[~fresh] = -np.inf
    for _ in range(min(n, int(fresh.sum()))):
        j = int(np.argmax(dmin))
        if not np.isfinite(dmin[j]) and chosen:
            break
        chosen.append(j)
        dmin = np.minimum(dmin, np.linalg.norm(Z - Z[j], axis=1))
        dmin[j] = -np.inf
    return PX[chosen]
