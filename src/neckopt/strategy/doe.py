"""``doe``: one design over the whole space (or the user's points) evaluated and fitted for the
analysis (correlations, ANOVA, Sobol indices); nothing is optimised (LS-OPT's DOE study)."""

from __future__ import annotations

from ..doe import DesignError
from ..surrogate import design_terms
from .base import IterationRecord, Outcome, conclude_iteration
from .surface import IterationPlan, SurfaceStrategy, design_size, fit_diagnostics


class DOE(SurfaceStrategy):
    reliability_based = False
    start_run = False
    categorical = True  # a choice's index is a number to its surfaces (the analysis says no more)
    multi_objective = True  # nothing is optimised
    uses = tuple(
        k
        for k in SurfaceStrategy.uses
        if k
        not in (
            "iterations",
            "optimizer",
            "reuse_points",
            "max_extra_rounds",
            "verify",
            "domain_reduction",
            "tolerance",
            "asa",
            "lfopc",
            "reliability_samples",
        )
    )

    def plan(self, k, region, fixed):
        st = self.st
        return IterationPlan(
            1, self.space.full, st.design, self.N, design_terms(st.surface), [], user=st.design == "user"
        )

    def first_design(self):
        plan = self.plan(1, None, [])
        X = self.points(plan, self.ctx.rng(1, 0))
        return [(f"{len(X)} points of a {'user' if plan.user else plan.design} design", X)]

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        return design_size(spec.strategy, len(spec.parameters))

    def run(self) -> Outcome:
        ctx, full = self.ctx, self.space.full
        try:
            X = self.points(self.plan(1, full, []), ctx.rng(1, 0))
        except DesignError as exc:
            return Outcome(f"no design: {exc}", 0, failed=True)
        ctx.progress({"event": "iteration", "iteration": 1, "of": 1})
        recs = ctx.evaluate(X, 1, "doe")
        surfaces = self._try_fit(recs, full, self.spec.seed * 1000 + 1)
        fit = (
            {name: fit_diagnostics(s) for name, s in {**surfaces.scalars, **surfaces.curves}.items()}
            if surfaces
            else None
        )
        n_failed = sum(not r.ok for r in recs)
        conclude_iteration(
            ctx, IterationRecord(1, full, len(recs), n_failed, "design of experiments", fit=fit, analysed=True)
        )
        ok = len(recs) - n_failed
        return Outcome(f"design of experiments: {ok} of {len(recs)} runs succeeded", 1, failed=ok == 0)
