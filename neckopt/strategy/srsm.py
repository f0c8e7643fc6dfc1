"""SRSM — the Successive Response Surface Method with domain reduction (Stander & Craig 2002);
``single_stage`` (one design, one fit, one optimisation, one verification run); and
``sequential`` (LS-OPT's sequential strategy: each iteration adds space-filling points over the
whole design space, the surfaces are fitted to every point so far, no domain reduction); and
``doe`` (one design evaluated and fitted for the analysis, nothing optimised).

Per iteration k (lsopt-methods.md §1): a design in region k that keeps the previous optimum as a
point, surfaces for every scalar response and a history surface for every curve term, the
composite objective and the constraints minimised on the surfaces inside the region, the
predicted optimum simulated, then the Stander–Craig update gives region k+1.  Stops when the
design change and the objective change are under their tolerances (``and``/``or``) and the
simulated optimum is no worse than the best run so far (within the objective tolerance), when
every range is at its minimum, or at the iteration limit.  Every random choice comes from
``default_rng([seed, k, ...])``, so a resumed study replays the same points.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..doe import DesignError, make_design
from ..optimize import minimize
from ..results import FEASIBLE_TOL
from ..surrogate import make_surface
from ..terms import TERM_SETS, n_terms
from .context import best_record
from .domain_reduction import next_region


@dataclass
class Outcome:
    stop_reason: str
    iterations: int
    failed: bool = False


def design_terms(surface: str) -> str:
    """The polynomial term set designs are made for (linear for Kriging, RBF and neural nets)."""
    return surface if surface in TERM_SETS else "linear"


def min_points(surface: str, n: int) -> int:
    """Points a surface needs: its terms for a polynomial, n + 2 otherwise."""
    return n_terms(surface, n) if surface in TERM_SETS else n + 2


def points_per_iteration(points, surface: str, n: int) -> int:
    """``auto`` = ceil(1.5 p) + 1 for p surface terms (50 % over-sampling, Stander & Craig);
    for the other surfaces p is the linear term count."""
    p = n_terms(design_terms(surface), n)
    return math.ceil(1.5 * p) + 1 if points == "auto" else int(points)


def fit_surfaces(ctx, records, region, surface: str, seed=0):
    """``(curves, scalars)``: a history surface per curve term and a surface per scalar response."""
    ok = [r for r in records if r.ok]
    if len(ok) < min_points(surface, ctx.space.n):
        raise ValueError(f"{len(ok)} successful runs are too few for a {surface} surface")
    X = np.array([r.x for r in ok])
    scalars = {name: make_surface(surface, seed).fit(X, np.array([r.scalars[name] for r in ok]), region)
               for name, resp in ctx.spec.responses.items() if resp.kind == "scalar"}
    samples = [ctx.composite.curve_samples(r.histories) for r in ok]
    curves = {t.name: make_surface(surface, seed).fit(X, np.array([s[t.name] for s in samples]), region)
              for t in ctx.composite.curve_terms}
    return curves, scalars


def run(ctx) -> Outcome:
    st = ctx.spec.strategy
    space = ctx.space
    if st.type == "doe":
        return _doe(ctx)
    single = st.type == "single_stage"
    sequential = st.type == "sequential"        # space-filling points over the whole space, no reduction
    p = min_points(st.surface, space.n)
    N = points_per_iteration(st.points, st.surface, space.n)
    dr = st.domain_reduction
    x_prev = np.array([ctx.spec.parameters[n].start_value for n in space.names])
    r_prev = np.array([ctx.spec.parameters[n].range_value for n in space.names])
    region = space.full if sequential else space.region_around(x_prev, r_prev, dr.boundary)
    reuse = "region" if sequential else st.reuse_points
    base_design = "space_filling" if sequential and st.design == "d_optimal" else st.design
    kind = "d_optimal" if base_design == "user" else base_design      # user points: iteration 1 only

    def design(region, n_points, rng, fixed_records, exclude=()):
        return _design(st, kind, region, n_points, rng, fixed_records, exclude)

    d_prev = np.zeros(space.n)
    anchor = None
    f_prev = float("nan")
    if not single:
        anchor = ctx.evaluate(x_prev[None, :], 1, "start")[0]
        f_prev = anchor.objective if anchor.ok else float("nan")
    best = best_record([anchor] if anchor is not None else [])
    iterations_done = 0
    K = 1 if single else st.iterations
    for k in range(1, K + 1):
        ctx.progress({"event": "iteration", "iteration": k, "of": K})
        fixed = _fixed_points(ctx, reuse, anchor, region, k)
        for r in fixed:
            ctx.store.add_member(k, r.id, "reused")
        n_new = N if sequential else max(N - len(fixed), 1)
        try:
            if st.design == "user" and k == 1:
                X = _user_points(ctx)
            else:
                X = design(region, n_new, ctx.rng(k, 0), fixed)
        except DesignError as exc:
            return Outcome(f"iteration {k}: no design: {exc}", iterations_done, failed=True)
        new = ctx.evaluate(X, k, "doe")
        fit_records = fixed + new
        n_extra = 0
        seed = ctx.spec.seed * 1000 + k           # Kriging restarts and network starts
        surfaces = _try_fit(ctx, fit_records, region, st.surface, seed)
        for extra_round in range(1, st.max_extra_rounds + 1):
            if surfaces is not None:
                break
            ok = [r for r in fit_records if r.ok]
            bad = [r.x for r in fit_records if not r.ok]
            want = max(N - len(ok), p - len(ok) + 1, 1)
            try:
                X = design(region, want, ctx.rng(k, extra_round), ok, bad)
            except DesignError:
                break
            more = ctx.evaluate(X, k, "extra")
            n_extra += len(more)
            new += more
            fit_records = fit_records + more
            surfaces = _try_fit(ctx, fit_records, region, st.surface, seed)
        n_failed = sum(not r.ok for r in new) + (k == 1 and anchor is not None and not anchor.ok)
        if surfaces is None:
            n_ok = sum(r.ok for r in fit_records)
            ctx.store.save_iteration(k, _iteration_row(ctx, k, region, None, None, None, float("nan"), float("nan"),
                                                       n_points=len(fit_records), n_failed=n_failed, n_extra=n_extra,
                                                       fit=None, note="gave up"))
            return Outcome(f"iteration {k}: only {n_ok} successful runs for a {st.surface} surface needing {p} "
                           f"after {st.max_extra_rounds} rounds of extra points", iterations_done, failed=True)
        curves, scalars = surfaces
        model = ctx.composite.surrogate(curves, scalars)
        opt = minimize(model.problem(), st.optimizer, x0=np.clip(x_prev, region.lower, region.upper), rng=ctx.rng(k, 1000),
                       asa_options=st.asa.model_dump(), lfopc_options=st.lfopc.model_dump())
        x_opt = np.clip(opt.x, region.lower, region.upper)
        verify = ctx.evaluate(x_opt[None, :], k, "verify")[0]
        n_failed += int(not verify.ok)
        f_cur = verify.objective if verify.ok else float("nan")
        full = space.upper - space.lower
        tol = st.tolerance
        design_change, objective_change = changes(space, x_prev, x_opt, f_prev, f_cur, tol.objective_floor)
        best = best_record(new + [verify], best)
        d_ok = design_change < tol.design
        o_ok = np.isfinite(objective_change) and objective_change < tol.objective
        within = (d_ok and o_ok) if tol.combine == "and" else (d_ok or o_ok)
        behind = _behind(verify, best, tol) if within and not single else ""
        fit_info = {name: _diag(s) for name, s in {**scalars, **curves}.items()}
        ctx.store.save_iteration(k, _iteration_row(
            ctx, k, region, x_opt, opt.fun, verify, design_change, objective_change, n_points=len(fit_records),
            n_failed=n_failed, n_extra=n_extra, fit=fit_info, note=opt.message + (f"; {behind}" if behind else ""),
            predicted_terms=model.term_values(x_opt)))
        iterations_done = k
        ctx.progress({"event": "iteration_done", "iteration": k, "predicted": opt.fun, "computed": f_cur,
                      "design_change": design_change, "objective_change": objective_change, "failed": n_failed,
                      "note": behind})
        if single:
            return Outcome("single stage completed", k)
        if within and not behind:
            return Outcome(f"converged: design change {design_change:.3g} and objective change "
                           f"{objective_change:.3g} under the tolerances ({tol.combine})", k)
        if sequential:
            x_prev, f_prev, anchor = x_opt, f_cur, verify
            continue
        region, mv = next_region(space, x_prev, x_opt, r_prev, d_prev, gamma_pan=dr.gamma_pan,
                                 gamma_osc=dr.gamma_osc, eta=dr.eta, min_range=dr.min_range, boundary=dr.boundary)
        if k < K and np.all(mv.range <= dr.min_range * full * (1 + 1e-9)) and design_change < tol.design:
            return Outcome("every range is at its minimum and the design no longer moves", k)
        x_prev, r_prev, d_prev, f_prev = x_opt, mv.range, mv.d, f_cur
        anchor = verify
    return Outcome(f"reached the iteration limit ({K})", iterations_done)


def _doe(ctx) -> Outcome:
    """``doe``: evaluate one design over the whole space (or the user's points) and fit the
    surfaces for the analysis (correlations, ANOVA, Sobol indices); nothing is optimised
    (LS-OPT's DOE study)."""
    st, space = ctx.spec.strategy, ctx.space
    if st.design == "user":
        X = _user_points(ctx)
    else:
        n = points_per_iteration(st.points, st.surface, space.n)
        try:
            X = _design(st, st.design, space.full, n, ctx.rng(1, 0))
        except DesignError as exc:
            return Outcome(f"no design: {exc}", 0, failed=True)
    ctx.progress({"event": "iteration", "iteration": 1, "of": 1})
    recs = ctx.evaluate(X, 1, "doe")
    surfaces = _try_fit(ctx, recs, space.full, st.surface, ctx.spec.seed * 1000 + 1)
    fit = {name: _diag(s) for name, s in {**surfaces[1], **surfaces[0]}.items()} if surfaces else None
    n_failed = sum(not r.ok for r in recs)
    # predicted objective NaN (not None): the analysis takes this iteration's points and surfaces
    ctx.store.save_iteration(1, _iteration_row(ctx, 1, space.full, None, float("nan"), None, float("nan"), float("nan"),
                                               n_points=len(recs), n_failed=n_failed, n_extra=0, fit=fit,
                                               note="design of experiments"))
    ctx.progress({"event": "iteration_done", "iteration": 1, "predicted": float("nan"), "computed": float("nan"),
                  "design_change": float("nan"), "objective_change": float("nan"), "failed": n_failed})
    ok = len(recs) - n_failed
    return Outcome(f"design of experiments: {ok} of {len(recs)} runs succeeded", 1, failed=ok == 0)


def _design(st, kind, region, n_points, rng, fixed_records=(), exclude=()):
    """A design of ``kind`` for the strategy's surface in ``region``, keeping ``fixed_records``'
    points and avoiding ``exclude``."""
    return make_design(kind, region, n_points, design_terms(st.surface), rng,
                       fixed=np.array([r.x for r in fixed_records]) if len(fixed_records) else None,
                       exclude=np.array(exclude) if len(exclude) else None, levels=st.d_optimal.levels,
                       max_candidates=st.d_optimal.max_candidates, restarts=st.d_optimal.restarts)


def _behind(verify, best, tol) -> str:
    """Why the tolerances may not end the study: the simulated optimum is worse than a run already
    made (infeasible where that run is feasible, or its objective higher by more than the objective
    tolerance).  A surface that keeps predicting the same poor point — a linear fit over a bowl
    extrapolating to a corner twice — has not converged; the region keeps shrinking instead."""
    if not verify.ok or best is None or best is verify or not best.better_than(verify):
        return ""
    if verify.penalty <= FEASIBLE_TOL:       # then so is ``best``: compare the objectives
        if _relative_change(verify.objective, best.objective, tol.objective_floor) <= tol.objective:
            return ""
    return (f"within the tolerances, but the optimum ({verify.objective:.4g}) is worse than run {best.id} "
            f"({best.objective:.4g}): not converged")


def changes(space, x_prev, x, f_prev, f, objective_floor) -> tuple[float, float]:
    """The convergence measures of lsopt-methods.md §1: the design change ‖x − x_prev‖ over the
    diagonal of the design space, and the objective change |f − f_prev| / max(|f_prev|, floor)
    (NaN when either objective is unknown)."""
    d = float(np.linalg.norm(x - x_prev) / np.linalg.norm(space.upper - space.lower))
    o = _relative_change(f, f_prev, objective_floor) if np.isfinite(f) and np.isfinite(f_prev) else float("nan")
    return d, o


def _relative_change(f, f_ref, floor) -> float:
    return abs(f - f_ref) / max(abs(f_ref), floor)


def _fixed_points(ctx, reuse, anchor, region, k):
    if reuse == "none" or anchor is None:
        return []
    if reuse == "optimum":
        return [anchor] if anchor.ok and region.contains(anchor.x)[0] else []
    # every earlier successful point inside the region
    recs = [ctx.record(row) for row in ctx.store.member_runs(before=k) if row["status"] == "ok"]
    return [r for r in recs if r.ok and region.contains(r.x)[0]]


def _user_points(ctx):
    df = pd.read_csv(ctx.study.base_dir / ctx.spec.strategy.points_file)
    missing = [n for n in ctx.space.names if n not in df.columns]
    if missing:
        raise DesignError(f"points file lacks columns {missing}")
    X = df[list(ctx.space.names)].to_numpy(float)
    if np.any(X < ctx.space.lower) or np.any(X > ctx.space.upper):
        raise DesignError("points file has points outside the parameter bounds")
    return X


def _try_fit(ctx, records, region, surface, seed=0):
    try:
        return fit_surfaces(ctx, records, region, surface, seed)
    except ValueError:
        return None


def _diag(s) -> dict:
    d = s.diagnostics

    def agg(a):   # one value for a scalar surface, the mean over the samples of a history surface
        a = np.asarray(a, float)
        a = a[np.isfinite(a)]
        return float(a.mean()) if a.size else float("nan")
    return {"r2": agg(d.r2), "r2_adj": agg(d.r2_adj), "rmse": agg(d.rmse), "press_rmse": agg(d.press_rmse),
            "n_points": d.n_points, "n_terms": d.n_terms}


def _iteration_row(ctx, k, region, x_opt, predicted, verify, design_change, objective_change, *, n_points,
                   n_failed, n_extra, fit, note, predicted_terms=None):
    names = ctx.space.names
    row = {"iteration": k}
    row.update({f"lower_{n}": float(v) for n, v in zip(names, region.lower)})
    row.update({f"upper_{n}": float(v) for n, v in zip(names, region.upper)})
    if x_opt is not None:
        row.update({n: float(v) for n, v in zip(names, x_opt)})
    row["predicted_objective"] = float(predicted) if predicted is not None else None
    row["computed_objective"] = (float(verify.objective) if verify is not None and verify.ok else None)
    row["design_change"] = design_change
    row["objective_change"] = objective_change
    row["verify_run"] = verify.id if verify is not None else None
    row["verify_status"] = verify.status if verify is not None else None
    row["n_points"] = n_points
    row["n_failed"] = n_failed
    row["n_extra"] = n_extra
    row["predicted_terms"] = predicted_terms or {}
    row["computed_terms"] = verify.terms if verify is not None and verify.ok else {}
    row["fit"] = fit or {}
    row["note"] = note
    return row
