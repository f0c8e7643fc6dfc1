"""The loop the surface strategies share (``srsm``, ``single_stage``, ``sequential``, ``doe``):
per iteration k (docs/reference/lsopt-methods.md §1) a design in region k that keeps earlier points, a surface
for every scalar response and a history surface for every curve term, the composite objective
and the constraints minimised on the surfaces inside the region, the predicted optimum
simulated (by default in the same round as the next iteration's design: ``verify: batched``),
then the stop rules and the next region.  What differs between the strategies is a
handful of hooks: whether the start point is run first, how many iterations, which points are
kept, whether the region moves (:meth:`SurfaceStrategy.next_region`).  Every random choice comes
from ``ctx.rng(k, ...)``, so a resumed study replays the same points.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ..doe import DESIGNS, DesignError, make_design
from ..objectives import best_record, better
from ..objectives.composite import OPTIMIZER_SECONDS
from ..optimize import OPTIMIZERS, minimize
from ..optimize.discrete import discrete_optimum
from ..registry import NamesOf, Options
from ..space import Region
from ..surrogate import SURFACES, design_terms, fit_surfaces, min_points, one_blas_thread, surface_options
from ..terms import n_terms
from .base import IterationRecord, Outcome, Strategy, conclude_iteration
from .context import response_values


class DomainReduction(Options):
    """Stander & Craig (2002) pan/zoom/oscillation parameters (LS-OPT defaults as recalled, [R])."""

    gamma_pan: float = Field(1.0, gt=0, le=1, description="range factor while the optimum moves on (panning)")
    gamma_osc: float = Field(0.6, gt=0, le=1, description="range factor while it oscillates")
    eta: float = Field(0.6, gt=0, le=1, description="zoom factor when the optimum stays put")
    min_range: float = Field(0.01, ge=1e-6, le=1, description="fraction of each parameter's full width")
    boundary: Literal["shift", "trim"] = Field(
        "shift", description="a region over a bound is shifted inside (shift) or cut at it (trim)"
    )


#: the most points one iteration's design may have
MAX_POINTS = 100_000


class SurfaceOptions(Options):
    """The ``strategy`` keys of the surface strategies."""

    points: Literal["auto"] | Annotated[int, Field(ge=2, le=MAX_POINTS)] = Field(
        "auto", description="new points per iteration (auto: 1.5 × the surface's coefficients + 1)"
    )
    design: Annotated[str, NamesOf(DESIGNS, "user")] = Field(
        "d_optimal", description="how each iteration's points are chosen"
    )
    points_file: str | None = Field(None, description="CSV of parameter columns, for design: user")
    surface: Annotated[str, NamesOf(SURFACES)] = Field("linear", description="the metamodel fitted to each response")
    optimizer: Annotated[str, NamesOf(OPTIMIZERS)] = Field(
        "hybrid_sa", description="how the metamodel optimum is found"
    )
    reuse_points: Literal["optimum", "region", "none"] = Field(
        "optimum",
        description="earlier points kept in an iteration's design: the last optimum, all inside the region, or none",
    )
    max_extra_rounds: int = Field(3, ge=0, le=100, description="rounds of extra points drawn when too many runs fail")
    verify: Literal["batched", "alone"] = Field(
        "batched",
        description="batched: each iteration's predicted optimum runs in the same round as the next "
        "iteration's design (one round per iteration, the last verification alone; LS-OPT's way); alone: in a "
        "round of its own after its design (two rounds per iteration)",
    )
    domain_reduction: DomainReduction = Field(
        DomainReduction(), description="how the region of interest moves and shrinks"
    )
    reliability_samples: int = Field(
        200,
        ge=0,
        le=1_000_000,
        description="reliability-based design: runs at the final design through the "
        "evaluator (importance sampling around the final metamodel's FORM point) checking each probabilistic "
        "constraint (0: none)",
    )


@dataclass
class IterationPlan:
    """What an iteration evaluates: ``n_new`` points of ``design`` (for polynomial ``term_set``)
    in ``region``, besides the ``fixed`` runs it keeps; ``user``: the points file instead."""

    k: int
    region: object
    design: str
    n_new: int
    term_set: str
    fixed: list = field(default_factory=list)
    user: bool = False


def points_per_iteration(points, surface: str, n: int) -> int:
    """``auto`` = ceil(1.5 p) + 1 for p surface terms (50 % over-sampling, Stander & Craig);
    for the other surfaces p is the linear term count."""
    p = n_terms(design_terms(surface), n)
    return math.ceil(1.5 * p) + 1 if points == "auto" else int(points)


def design_size(st, n: int) -> int:
    """The points of one iteration's design: what ``points`` asks, or what a design of fixed size
    (full factorial, Koshal) makes."""
    kind = "d_optimal" if st.design == "user" else st.design
    fixed = DESIGNS.get(kind).fixed_count(n, design_terms(st.surface), design_options(st, kind))
    return fixed if fixed is not None else points_per_iteration(st.points, st.surface, n)


def design_options(st, kind: str):
    key = DESIGNS.get(kind).options_key
    return getattr(st, key) if key else None


def optimizer_options(st) -> dict:
    """Every optimiser options block of the strategy, by name (``{"asa": ..., "lfopc": ...}``)."""
    return {p.options_key: getattr(st, p.options_key) for _, p in OPTIMIZERS.items() if p.options_key}


class SurfaceStrategy(Strategy):
    Options = SurfaceOptions
    uses = (
        "type",
        "iterations",
        "points",
        "design",
        "points_file",
        "surface",
        "optimizer",
        "reuse_points",
        "max_extra_rounds",
        "verify",
        "domain_reduction",
        "tolerance",
        "d_optimal",
        "full_factorial",
        "asa",
        "lfopc",
        "reliability_samples",
        "kriging",
    )

    #: run the start point before the first design (role ``start``)
    start_run = True
    reliability_based = True
    fits_metamodels = True

    def __init__(self, ctx):
        super().__init__(ctx)
        self.N = design_size(self.st, self.space.n)
        self._last_model = None  # the last iteration's composite on its surfaces

    @classmethod
    def validate(cls, st):
        if st.design == "user" and st.points_file is None:
            raise ValueError("design 'user' needs 'points_file'")
        for name, surface in SURFACES.items():  # a surface's options, set for another surface
            key = surface.options_key
            if key and name != st.surface and key in st.model_fields_set and getattr(st, key) != surface.Options():
                raise ValueError(
                    f"'{key}' sets the options of surface {name!r}; this strategy fits surface {st.surface!r}"
                )

    #: the surfaces of this strategy need numbers; a categorical parameter is refused
    categorical = False

    @classmethod
    def check(cls, spec):
        """A design that makes a fixed number of points cannot meet another ``points``; a
        categorical parameter has no order a surface could be fitted over."""
        st, n = spec.strategy, len(spec.parameters)
        named = [p for p, v in spec.parameters.items() if v.type == "categorical"]
        if named and not cls.categorical:
            return [
                (
                    ("parameters", p),
                    f"a categorical parameter cannot be used by strategy {st.type!r}: its "
                    "surfaces need numbers; use strategy direct or doe, or discrete values",
                )
                for p in named
            ]
        if spec.multi_objective and not cls.multi_objective:
            return [
                (
                    ("objectives",),
                    f"several objectives need strategy moo or direct (a Pareto front); {st.type!r} minimises one",
                )
            ]
        kind = "d_optimal" if st.design == "user" else st.design
        fixed = DESIGNS.get(kind).fixed_count(n, design_terms(st.surface), design_options(st, kind))
        if fixed is not None and fixed > MAX_POINTS:
            return [
                (
                    ("strategy", "design"),
                    f"a {kind} design of {n} parameters makes {fixed:,} points, "
                    f"more than the {MAX_POINTS:,} a design may have; choose "
                    "another design (or fewer levels)",
                )
            ]
        if fixed is not None and st.points != "auto" and int(st.points) != fixed:
            return [
                (
                    ("strategy", "points"),
                    f"a {kind} design of {n} parameters for a {st.surface} surface makes "
                    f"{fixed} points; 'points: {st.points}' cannot be met (leave points "
                    "out, or choose another design)",
                )
            ]
        return []

    # ------------------------------------------------------------------ hooks
    def n_iterations(self) -> int:
        return self.st.iterations

    def reuse(self, k: int) -> str:
        """Which earlier points iteration k keeps (``strategy.reuse_points``)."""
        return self.st.reuse_points

    def design_kind(self, k: int = 1) -> str:
        return "d_optimal" if self.st.design == "user" else self.st.design  # user points: iteration 1 only

    def first_region(self):
        r0 = np.array([self.spec.parameters[n].range_value for n in self.space.names])
        return self.space.region_around(self.start_point(), r0, self.st.domain_reduction.boundary)

    def n_new(self, fixed, k: int) -> int:
        return max(self.N - len(fixed), 1)

    def fitted(self, it: "_Iteration") -> None:
        """Iteration ``it`` has its surfaces (``it.model``) and predicted optimum; its
        verification has not run yet.  A strategy may look at the surfaces here."""

    def next_region(self, k, region, x_prev, x_opt, design_change):
        """``(region of k+1, None)``, or ``(.., Outcome)`` to stop; the region stays put here."""
        return region, None

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        """The design's new points plus the verification run: the design size when the optimum
        is kept as a point, one more otherwise."""
        n = design_size(spec.strategy, len(spec.parameters))
        return n if cls.start_run and spec.strategy.reuse_points == "optimum" else n + 1

    # ------------------------------------------------------------------ planning
    def plan(self, k: int, region, fixed) -> IterationPlan:
        return IterationPlan(
            k,
            region,
            self.design_kind(k),
            self.n_new(fixed, k),
            design_terms(self.st.surface),
            list(fixed),
            user=self.st.design == "user" and k == 1,
        )

    def points(self, plan: IterationPlan, rng, exclude=()) -> np.ndarray:
        """The new points of ``plan`` (physical units)."""
        if plan.user:
            return self._user_points()
        st = self.st
        fixed = np.array([_x(r) for r in plan.fixed]) if len(plan.fixed) else None
        return make_design(
            plan.design,
            plan.region,
            plan.n_new,
            plan.term_set,
            rng,
            fixed=fixed,
            exclude=np.array(exclude) if len(exclude) else None,
            options=design_options(st, plan.design),
            levels=self.space.levels if self.space.discrete else None,
        )

    def first_design(self):
        """The first design as the first iteration makes it, the start run assumed successful."""
        x0 = self.start_point()
        region = self.first_region()
        fixed = [x0] if self.start_run and self.reuse(1) != "none" and region.contains(x0)[0] else []
        plan = self.plan(1, region, fixed)
        X = self.points(plan, self.ctx.rng(1, 0))
        what = f"iteration 1: {len(X)} points of a {plan.design if not plan.user else 'user'} design"
        if fixed:
            what += " (the start point kept as one more)"
        if self.start_run and self.st.verify == "batched":  # one round: the start point and the design
            return [(f"round 1: the start point, then {what}", np.vstack([x0[None, :], X]))]
        return ([("the start point", x0[None, :])] if self.start_run else []) + [(what, X)]

    # ------------------------------------------------------------------ the loop
    def run(self) -> Outcome:
        """The iterations, then, for a reliability-based design, Monte Carlo runs at its design."""
        out = self.iterate()
        n = getattr(self.st, "reliability_samples", 0)
        if out.failed or not n or not any(c.probability is not None for c in self.spec.constraints):
            return out
        return self._reliability_check(out, n)

    def _reliability_check(self, out: Outcome, n: int) -> Outcome:
        """The design (the last verified optimum) checked through the evaluator, as one more
        iteration: per probabilistic constraint, FORM on the final surfaces at the design, then
        ``n`` importance-sampling runs around its design point (plain Monte Carlo runs, role
        ``sample``, where FORM finds none): the probability with its interval, against the target."""
        from scipy.stats import norm

        from ..probabilistic import exceedance, form, importance_sampling
        from ..probabilistic.problem import marginals, sample_at

        ctx, level = self.ctx, self.spec.analysis.confidence
        rows = [it for it in ctx.store.iterations() if it.get("design_run") is not None]
        design = ctx.record(ctx.store.find_id(int(rows[-1]["design_run"]))) if rows else None
        if design is None or not design.ok:
            return out
        k = out.iterations + 1
        ctx.progress({"event": "iteration", "iteration": k, "of": k})
        ms = marginals(self.spec, design.x)
        S = [i for i, m in enumerate(ms) if m is not None]

        def points(XS):
            X = np.tile(design.x, (len(XS), 1))
            X[:, S] = XS
            return X

        checks, words, n_runs, n_failed = [], [], 0, 0
        for j, c in enumerate(ctx.composite.constraints):
            if c.probability is None:
                continue
            row = {
                "constraint": c.name,
                "response": c.response,
                "side": c.side,
                "bound": c.bound,
                "target": c.probability,
                "target_beta": float(norm.isf(c.probability)),
            }

            def runs(XS, c=c):
                nonlocal n_runs, n_failed
                recs = ctx.evaluate(points(np.atleast_2d(XS)), k, "sample")
                n_runs, n_failed = n_runs + len(recs), n_failed + sum(not r.ok for r in recs)
                return response_values(recs, c.response)

            seed = int(ctx.rng(k, 1, j).integers(2**31))
            try:
                model = self._last_model
                if model is None:
                    raise ValueError("no surfaces")
                r = form(
                    lambda XS, c=c: model.predict_outputs(points(XS), [c.response])[c.response][:, 0],
                    [ms[i] for i in S],
                    c.bound,
                    c.side,
                    seed=seed,
                )
                s = importance_sampling(
                    r,
                    n,
                    block=n,
                    seed=seed,
                    level=level,
                    g=runs,
                    marginals=[ms[i] for i in S],
                    threshold=c.bound,
                    side=c.side,
                )
                row.update(
                    {
                        "method": "importance sampling around the metamodel's FORM point",
                        "metamodel_beta": r.beta,
                        "probability": s["probability"],
                        "ci_low": s["ci"][0],
                        "ci_high": s["ci"][1],
                        "samples": s["samples"],
                    }
                )
            except Exception:  # no FORM point on the surfaces (or a failed run): plain samples
                X = sample_at(self.spec, design.x, n, ctx.rng(k, 0))
                e = exceedance(runs(X[:, S]), c.bound, c.side, level)
                row.update(
                    {
                        "method": "Monte Carlo",
                        "probability": e["probability"],
                        "ci_low": e["ci"][0],
                        "ci_high": e["ci"][1],
                        "samples": e["samples"],
                    }
                )
            row["verdict"] = (
                "met"
                if row["ci_high"] <= c.probability
                else "violated"
                if row["ci_low"] > c.probability
                else "at the target (within the sampling interval)"
            )
            checks.append(row)
            words.append(
                f"P({c.name}) {row['probability']:.3g} [{row['ci_low']:.3g}, {row['ci_high']:.3g}] against "
                f"{c.probability:.3g}: {row['verdict']}"
            )
        note = f"reliability of the design (run {design.id}) through the evaluator: " + "; ".join(words)
        conclude_iteration(
            ctx,
            IterationRecord(
                k,
                Region(self.space.lower, self.space.upper),
                n_runs,
                n_failed,
                note,
                analysed=False,
                columns={"reliability_check": checks},
                event={"samples_note": note},
            ),
        )
        return Outcome(f"{out.stop_reason}; {note}", k)

    def iterate(self) -> Outcome:
        """Iterations 1..K.  ``verify: batched`` (the default): the point whose value the next
        design does not need — the start point, then iteration k's predicted optimum — runs in
        the same round as iteration k+1's design, and iteration k is concluded (objective
        change, stop rules, its row) when that round returns; the last verification runs alone.
        A stop decided on arrival still completes the iteration whose design already ran with
        it.  ``verify: alone``: every verification is a round of its own (two per iteration)."""
        ctx, st = self.ctx, self.st
        batched = st.verify == "batched"
        self._best, self._f_prev, self._start_failed = None, float("nan"), False
        x_prev, region = self.start_point(), self.first_region()
        lead = (x_prev, 1, "start") if self.start_run else None  # (point, iteration, role) to run next
        opened = anchor = stop = None  # the iteration ``lead`` verifies; the last verification
        iterations_done, K = 0, self.n_iterations()
        for k in range(1, K + 1):
            ctx.progress({"event": "iteration", "iteration": k, "of": K})
            if lead is not None and not batched:  # the start point, a round of its own
                anchor, _ = self._run_alone(lead, None)
                lead = None
            known, pending = self._fixed_points(anchor, region, k, lead[0] if lead is not None else None)
            for r in known:
                ctx.store.add_member(k, r.id, "reused")
            plan = self.plan(k, region, known + pending)
            try:
                X = self.points(plan, ctx.rng(k, 0))
            except DesignError as exc:
                if opened is not None:  # the last iteration still gets its verification
                    self._run_alone(lead, opened)
                    iterations_done = opened.k
                return Outcome(f"iteration {k}: no design: {exc}", iterations_done, failed=True)
            groups = ([(lead[0][None, :], lead[1], lead[2])] if lead is not None else []) + [(X, k, "doe")]
            *led, new = ctx.evaluate_together(groups)
            self._best = best_record(new, self._best)
            fit_records = list(known)
            if led:
                anchor = self._arrived(led[0][0], opened)
                if pending and anchor.ok:
                    ctx.store.add_member(k, anchor.id, "reused")
                    fit_records.append(anchor)
                if opened is not None:
                    iterations_done, stop = opened.k, self._conclude(opened, anchor)
            lead = opened = None
            it = self._fit_and_optimise(k, region, plan, fit_records, new, x_prev, first=k == 1)
            if isinstance(it, Outcome):
                if stop is not None:
                    return Outcome(
                        f"{stop.stop_reason} (at iteration {stop.iterations}; iteration {k}'s design, "
                        f"run in the same round, could not be fitted: {it.stop_reason})",
                        stop.iterations,
                    )
                it.iterations = iterations_done
                return it
            self.fitted(it)
            region_next, stop_region = self.next_region(k, region, x_prev, it.x_opt, it.design_change)
            if not batched or stop is not None or stop_region is not None or k == K:
                verify, stop_k = self._run_alone((it.x_opt, k, "verify"), it)
                iterations_done = k
                if stop is not None:  # decided on the last round's arrival; this iteration's design ran with it
                    return Outcome(
                        f"{stop.stop_reason} (at iteration {stop.iterations}; iteration {k}, whose "
                        "design ran in the same round, completed)",
                        k,
                    )
                if stop_k is not None or stop_region is not None:
                    return stop_k or stop_region
                anchor = verify
            else:
                lead, opened = (it.x_opt, k, "verify"), it
            region, x_prev = region_next, it.x_opt
        return Outcome(f"reached the iteration limit ({K})", iterations_done)

    def _run_alone(self, lead, opened):
        """Run ``lead`` (point, iteration, role) in a round of its own and conclude the iteration
        ``opened`` it verifies (``None`` for the start point): ``(record, Outcome or None)``."""
        rec = self._arrived(self.ctx.evaluate(lead[0][None, :], lead[1], lead[2])[0], opened)
        return rec, (self._conclude(opened, rec) if opened is not None else None)

    def _arrived(self, rec, opened):
        """A start or verification run has its value: it counts for the best run; a failed
        verification counts as a failure of the iteration it verifies."""
        self._best = best_record([rec], self._best)
        if opened is None:  # the start run
            self._f_prev = rec.objective if rec.ok else float("nan")
            self._start_failed = not rec.ok
        return rec

    def _fit_and_optimise(self, k, region, plan, fit_records, new, x_prev, first):
        """Fit the surfaces of iteration k (with extra points while a fit is impossible) and
        minimise the composite on them: an :class:`_Iteration`, or an ``Outcome`` to stop."""
        ctx, st, space = self.ctx, self.st, self.space
        p = min_points(st.surface, space.n)
        fit_records = fit_records + new
        n_extra = 0
        seed = self.spec.seed * 1000 + k  # Kriging restarts and network starts
        surfaces = self._try_fit(fit_records, region, seed)
        for extra_round in range(1, st.max_extra_rounds + 1):
            if surfaces is not None:
                break
            ok = [r for r in fit_records if r.ok]
            bad = [r.x for r in fit_records if not r.ok]
            want = max(self.N - len(ok), p - len(ok) + 1, 1)
            extra = IterationPlan(k, region, self.design_kind(k), want, plan.term_set, ok)  # a design, also after EI
            try:
                X = self.points(extra, ctx.rng(k, extra_round), exclude=bad)
            except DesignError:
                break
            more = ctx.evaluate(X, k, "extra")
            self._best = best_record(more, self._best)
            n_extra += len(more)
            new = new + more
            fit_records = fit_records + more
            surfaces = self._try_fit(fit_records, region, seed)
        n_failed = sum(not r.ok for r in new) + (first and self._start_failed)
        if surfaces is None:
            n_ok = sum(r.ok for r in fit_records)
            conclude_iteration(
                ctx, IterationRecord(k, region, len(fit_records), n_failed, "gave up", n_extra=n_extra), announce=False
            )
            return Outcome(
                f"iteration {k}: only {n_ok} successful runs for a {st.surface} surface needing {p} "
                f"after {st.max_extra_rounds} rounds of extra points",
                0,
                failed=True,
            )
        scalars, curves = surfaces
        fit_info = {name: fit_diagnostics(s) for name, s in {**scalars, **curves}.items()}
        model = self._last_model = ctx.composite.surrogate(scalars, curves)
        limit = model.time_limit(OPTIMIZER_SECONDS, f"the metamodel optimiser of iteration {k}")
        with one_blas_thread(), limit:
            if ctx.composite.needs_scatter:  # reliability-based or robust design: the noise stays put
                from .rbdo import sora

                x_opt, fun, message = sora(
                    model, self.spec, space, x_prev, region, st.optimizer, ctx.rng(k, 1000), optimizer_options(st)
                )
                return _Iteration(
                    k,
                    region,
                    x_opt,
                    fun,
                    message,
                    model.term_values(x_opt),
                    design_change(space, x_prev, x_opt),
                    len(fit_records),
                    n_failed,
                    n_extra,
                    fit_info,
                    model,
                )
            opt = minimize(
                model.problem(),
                st.optimizer,
                x0=np.clip(x_prev, region.lower, region.upper),
                rng=ctx.rng(k, 1000),
                options=optimizer_options(st),
            )
            x_opt = np.clip(opt.x, region.lower, region.upper)
            if space.discrete:  # the continuous optimum, then a discrete search
                x_opt, how = discrete_optimum(model.problem(), x_opt, space.levels, st.lfopc.model_dump())
                opt.message += f"; {how}"
                opt.fun = model.fun(x_opt)
        return _Iteration(
            k,
            region,
            x_opt,
            float(opt.fun),
            opt.message,
            model.term_values(x_opt),
            design_change(space, x_prev, x_opt),
            len(fit_records),
            n_failed,
            n_extra,
            fit_info,
            model,
        )

    def _conclude(self, it: "_Iteration", verify) -> Outcome | None:
        """Iteration ``it`` with its verification run: the objective change, the stop rules, its row."""
        ctx, tol = self.ctx, self.spec.strategy.tolerance
        n_failed = it.n_failed + int(not verify.ok)
        f_cur = verify.objective if verify.ok else float("nan")
        o_change = objective_change(self._f_prev, f_cur, tol.objective_floor)
        d_ok = it.design_change < tol.design
        o_ok = np.isfinite(o_change) and o_change < tol.objective
        within = (d_ok and o_ok) if tol.combine == "and" else (d_ok or o_ok)
        # reliability-based or robust: a run's computed constraints cannot tell whether it is reliable
        # (nor its objective its spread), so no run made so far can show that the optimum is behind
        # (the designs are the verified optima)
        reliability = ctx.composite.needs_scatter
        behind = _behind(verify, self._best, tol) if within and self.start_run and not reliability else ""
        conclude_iteration(
            ctx,
            IterationRecord(
                it.k,
                it.region,
                it.n_points,
                n_failed,
                it.message + (f"; {behind}" if behind else ""),
                x_opt=it.x_opt,
                predicted=it.predicted,
                verify=verify,
                design_change=it.design_change,
                objective_change=o_change,
                n_extra=it.n_extra,
                fit=it.fit,
                predicted_terms=it.predicted_terms,
                columns={"design_run": verify.id} if reliability else {},
                event={"note": behind, "reliability": reliability},
            ),
        )
        self._f_prev = f_cur
        return self.stop_after(it.k, within, behind, it.design_change, o_change)

    def stop_after(self, k, within, behind, design_change, objective_change) -> Outcome | None:
        if within and not behind:
            tol = self.spec.strategy.tolerance
            return Outcome(
                f"converged: design change {design_change:.3g} and objective change "
                f"{objective_change:.3g} under the tolerances ({tol.combine})",
                k,
            )
        return None

    # ------------------------------------------------------------------ pieces
    def _fixed_points(self, anchor, region, k, pending=None):
        """The earlier points iteration k's design keeps: ``(records, points)`` — runs with a
        value, and ``pending`` (a point run in the same round as the design) when it is kept."""
        reuse = self.reuse(k)
        if reuse == "none" or (anchor is None and pending is None):
            return [], []
        points = [pending] if pending is not None and region.contains(pending)[0] else []
        if reuse == "optimum":
            return ([anchor] if pending is None and anchor.ok and region.contains(anchor.x)[0] else []), points
        # every earlier successful point inside the region
        rows = [
            (row, x) for row, x in self.earlier_runs(k, [] if pending is None else [pending]) if region.contains(x)[0]
        ]
        return [r for r in (self.ctx.record(row) for row, _ in rows) if r.ok], points

    def earlier_runs(self, k, pending=()) -> list:
        """``(store row, point)`` of the successful runs of the iterations before k, in the order
        the strategy met them; not the ``pending`` points (run in iteration k's round, no value
        yet), which a resumed study's store may hold already (their round ran before the kill):
        counted, the replay would draw another design than the uninterrupted study."""
        out = []
        for row in self.ctx.store.member_runs(before=k):
            if row["status"] != "ok":
                continue
            x = self.space.from_dict(json.loads(row["params"]))
            if not any(np.array_equal(x, p) for p in pending):
                out.append((row, x))
        return out

    def _user_points(self):
        import pandas as pd

        df = pd.read_csv(self.ctx.study.base_dir / self.st.points_file)
        missing = [n for n in self.space.names if n not in df.columns]
        if missing:
            raise DesignError(f"points file lacks columns {missing}")
        X = df[list(self.space.names)].to_numpy(float)
        if np.any(X < self.space.lower) or np.any(X > self.space.upper):
            raise DesignError("points file has points outside the parameter bounds")
        return X

    def _try_fit(self, records, region, seed):
        try:
            X, scalars, curves = self.ctx.composite.surface_data(records, self.space.n)
            return fit_surfaces(self.st.surface, X, scalars, curves, region, seed, surface_options(self.st))
        except ValueError:
            return None


@dataclass
class _Iteration:
    """An iteration fitted and optimised, waiting for (or with) its verification run."""

    k: int
    region: object
    x_opt: np.ndarray
    predicted: float
    message: str
    predicted_terms: dict
    design_change: float
    n_points: int
    n_failed: int
    n_extra: int
    fit: dict
    model: object = None  # the composite on the surfaces (a SurrogateObjective)


def _x(point):
    """A fixed point's coordinates: a record's ``x`` or the point itself."""
    return getattr(point, "x", point)


def _behind(verify, best, tol) -> str:
    """Why the tolerances may not end the study: the simulated optimum is worse than a run already
    made (infeasible where that run is feasible, or its objective higher by more than the objective
    tolerance).  A surface that keeps predicting the same poor point — a linear fit over a bowl
    extrapolating to a corner twice — has not converged; the region keeps shrinking instead."""
    if not verify.ok or best is None or best is verify or not better(best, verify):
        return ""
    if verify.feasible:  # then so is ``best``: compare the objectives
        if _relative_change(verify.objective, best.objective, tol.objective_floor) <= tol.objective:
            return ""
    return (
        f"within the tolerances, but the optimum ({verify.objective:.4g}) is worse than run {best.id} "
        f"({best.objective:.4g}): not converged"
    )


def changes(space, x_prev, x, f_prev, f, objective_floor) -> tuple[float, float]:
    """The convergence measures of docs/reference/lsopt-methods.md §1: :func:`design_change` and
    :func:`objective_change`."""
    return design_change(space, x_prev, x), objective_change(f_prev, f, objective_floor)


def design_change(space, x_prev, x) -> float:
    """‖x − x_prev‖ over the diagonal of the design space (docs/reference/lsopt-methods.md §1)."""
    return float(np.linalg.norm(x - x_prev) / np.linalg.norm(space.upper - space.lower))


def objective_change(f_prev, f, objective_floor) -> float:
    """|f − f_prev| / max(|f_prev|, floor), NaN when either objective is unknown
    (docs/reference/lsopt-methods.md §1)."""
    return _relative_change(f, f_prev, objective_floor) if np.isfinite(f) and np.isfinite(f_prev) else float("nan")


def _relative_change(f, f_ref, floor) -> float:
    return abs(f - f_ref) / max(abs(f_ref), floor)


def fit_diagnostics(s) -> dict:
    d = s.diagnostics

    def agg(a):  # one value for a scalar surface, the mean over the samples of a history surface
        a = np.asarray(a, float)
        a = a[np.isfinite(a)]
        return float(a.mean()) if a.size else float("nan")

    return {
        "r2": agg(d.r2),
        "r2_adj": agg(d.r2_adj),
        "rmse": agg(d.rmse),
        "press_rmse": agg(d.press_rmse),
        "n_points": d.n_points,
        "n_terms": d.n_terms,
    }
