"""Analysis of a study's runs: correlation matrices, ANOVA of the final linear surfaces,
confidence intervals and identifiability of identified parameters, the objective's profile
along each parameter, and Sobol indices on the final metamodels.  ``analyze(ctx, folder)``
writes ``correlation*.csv``, ``anova.csv``, ``confidence.csv``, ``identifiability.csv``,
``profiles.csv`` and ``sensitivity.csv`` and returns the tables."""

from __future__ import annotations

import numpy as np

from ..fileio import write_atomic
from ..objectives.least_squares import confidence_intervals, curve_residuals, identifiability_table, mse_terms
from ..results import best_run, scalar_responses, study_runs
from ..space import Region
from .anova import anova_table
from .correlation import correlation
from .identifiability import objective_profiles


def final_fit(ctx):
    """Records and region of the last completed iteration's fit (``None`` if there is none)."""
    its = [it for it in ctx.store.iterations() if it.get("analysed", it.get("predicted_objective") is not None)]
    if not its:
        return None, None
    last = its[-1]
    names = ctx.space.names
    region = Region(np.array([last[f"lower_{n}"] for n in names]), np.array([last[f"upper_{n}"] for n in names]))
    ids = {m["run"] for m in ctx.store.members(last["iteration"]) if m["role"] != "verify"}
    recs = [ctx.record(row) for row in ctx.store.runs() if row["id"] in ids]
    return [r for r in recs if r.ok], region


def analyze(ctx, folder, runs=None) -> dict:
    """``runs``: the study's runs table when the caller has it already."""
    study, store = ctx.study, ctx.store
    spec = study.spec
    names = list(spec.parameters)
    terms = study.term_names()
    runs = study_runs(store, study) if runs is None else runs
    ok = runs[runs["status"] == "ok"].copy()
    for n, p in spec.parameters.items():  # a choice counts by its index (its order in 'choices')
        if p.type == "categorical":
            ok[n] = [p.choices.index(v) for v in ok[n]]
    cols = names + scalar_responses(study) + terms + ["objective"]
    out = {}
    checks = [r for it in store.iterations() for r in it.get("reliability_check", [])]
    if checks:  # a reliability-based design, checked through the evaluator
        import pandas as pd

        out["reliability_check"] = pd.DataFrame(checks)
        write_atomic(folder / "reliability_check.csv", out["reliability_check"].to_csv(index=False))
    if spec.strategy.type == "bayes":  # the posterior the strategy wrote: shown by the report
        import pandas as pd

        for name in ("posterior", "posterior_summary", "posterior_bands"):
            if (folder / f"{name}.csv").exists():
                out[name] = pd.read_csv(folder / f"{name}.csv")
    for method in spec.analysis.correlation:
        R, P = correlation(ok, names, cols, method)
        suffix = "" if method == "pearson" else f"_{method}"
        write_atomic(folder / f"correlation{suffix}.csv", R.to_csv(index_label="parameter"))
        write_atomic(folder / f"correlation{suffix}_pvalues.csv", P.to_csv(index_label="parameter"))
        out[method] = (R, P)
    if spec.strategy.type == "bayes":  # the linearised intervals beside the posterior's
        out.update(_bayes_intervals(ctx, folder, runs, spec.analysis.confidence))
    space = ctx.space
    prof = objective_profiles(ok, names, space.lower, space.upper)
    write_atomic(folder / "profiles.csv", prof.to_csv(index=False))
    out["profiles"] = prof
    recs, region = final_fit(ctx)
    level = spec.analysis.confidence
    if recs:
        X = np.array([r.x for r in recs])
        ys = {n: [r.scalars[n] for r in recs] for n in scalar_responses(study)}
        ys.update({t: [r.terms[t] for r in recs] for t in terms})
        ys["objective"] = [r.objective for r in recs]
        an = anova_table(X, ys, region, names, level)
        write_atomic(folder / "anova.csv", an.to_csv(index=False))
        out["anova"] = an
        surfaces = _final_surfaces(ctx, recs, region)  # fitted once for the uses below
        if surfaces is not None:
            out["accuracy"] = accuracy_table(ctx, surfaces, recs)
        ci, J = _confidence(ctx, surfaces, runs, level)
        if ci is not None:
            write_atomic(folder / "confidence.csv", ci.to_csv(index=False))
            out["confidence"] = ci
            if len(ci):
                ident = identifiability_table(ci, J, space.lower, space.upper)
                write_atomic(folder / "identifiability.csv", ident.to_csv(index=False))
                out["identifiability"] = ident
        if surfaces is not None and not spec.multi_objective and len(names) >= 2:
            best = best_run(ok)  # a choice as its index, as the surfaces see it
            if best is not None:
                out["surface_map"] = surface_map(ctx, surfaces, region, np.array([best[n] for n in names], float))
        if spec.strategy.type == "monte_carlo":  # the declared distributions, not a uniform region
            out.update(_probabilistic(ctx, folder, runs, surfaces, region))
            return out
        sens = sobol_sensitivity(ctx, recs, region, surfaces)
        if sens is not None:
            write_atomic(folder / "sensitivity.csv", sens.to_csv(index=False))
            out["sensitivity"] = sens
    return out


def _probabilistic(ctx, folder, runs, surfaces, region) -> dict:
    """The tables of a monte_carlo study, written as ``monte_carlo_<table>.csv``."""
    from .monte_carlo import probabilistic_tables

    tables = probabilistic_tables(ctx, runs, surfaces, region)
    for key, df in tables.items():
        write_atomic(folder / f"monte_carlo_{key}.csv", df.to_csv(index=key == "correlation"))
    return {f"monte_carlo_{k}": v for k, v in tables.items()}


def accuracy_table(ctx, surfaces, recs):
    """Predicted (final surfaces) against computed values of every scalar response and objective
    term at the final iteration's points, with the leave-one-out prediction where the surface has
    one (the points a surface was fitted to flatter it; LOO does not)."""
    import pandas as pd

    scalars, curves = surfaces
    model = ctx.composite.surrogate(scalars, curves)
    X = np.array([r.x for r in recs])
    pred = model.predict_outputs(X, list(scalars))
    terms = model.term_values_many(X)
    rows = []
    for name, srf in scalars.items():
        loo = np.ravel(srf.loo_residuals)  # every surface has its leave-one-out residuals
        for i, r in enumerate(recs):
            y = r.scalars[name]
            rows.append(
                {
                    "output": name,
                    "kind": "response",
                    "run": r.id,
                    "computed": y,
                    "predicted": pred[name][i, 0],
                    "loo_predicted": y - float(loo[i]),
                }
            )
    for name, v in terms.items():
        for i, r in enumerate(recs):
            rows.append(
                {
                    "output": name,
                    "kind": "term",
                    "run": r.id,
                    "computed": r.terms[name],
                    "predicted": v[i],
                    "loo_predicted": np.nan,
                }
            )
    return pd.DataFrame(rows)


def curve_bundles(ctx, runs, best_only: bool = False):
    """Per curve term: the target, every successful run's history at the target times (``runs``,
    one row per id of ``run_ids``), the best run's, and CORA's inner and outer corridor half-widths
    (a_0, b_0 times max |target|).  ``best_only``: the best run's histories alone are read (the
    live view: one run's, however many the study has)."""
    from ..metrics.cora import DEFAULTS

    best = best_run(runs)
    bundles = {}
    if best_only:
        rows = [] if best is None else [ctx.store.find_id(int(best["run"]))]
    else:
        rows = ctx.store.runs()
    rows = [row for row in rows if row is not None and row["status"] == "ok"]
    if not rows:
        return bundles
    samples = {}
    for row in rows:
        rec = ctx.record(row)
        if rec.ok:
            samples[rec.id] = ctx.composite.curve_samples(rec.histories)
    for t in ctx.composite.curve_terms:
        opts = {**DEFAULTS, **{k: v for k, v in t.options.items() if k in DEFAULTS}}
        ynorm = float(np.max(np.abs(t.y))) or 1.0
        Y = np.array([s[t.name] for s in samples.values()])
        bundles[t.name] = {
            "response": t.response,
            "t": t.t,
            "target": t.y,
            "runs": Y,
            "run_ids": list(samples),
            "best": samples.get(int(best["run"]), {}).get(t.name) if best is not None else None,
            "inner": opts["a_0"] * ynorm,
            "outer": opts["b_0"] * ynorm,
        }
    return bundles


def _final_surfaces(ctx, recs, region):
    """The study's surfaces fitted to the final iteration's runs, ``None`` if they cannot be."""
    from ..surrogate import fit_surfaces, surface_options

    try:
        X, scalars, curves = ctx.composite.surface_data(recs, ctx.space.n)
        st = ctx.spec.strategy
        return fit_surfaces(st.surface, X, scalars, curves, region, ctx.spec.seed, surface_options(st))
    except ValueError:
        return None


def surface_map(ctx, surfaces, region, x_best, n: int = 41) -> dict:
    """The objective of the final metamodel over the two parameters it varies most along (one at
    a time through the best run, over the final region), the others at the best run's values:
    ``{"names": (a, b), "x", "y", "z"}`` on an ``n`` × ``n`` grid (LS-OPT Viewer's surface plot)."""
    model = ctx.composite.surrogate(*surfaces)
    groups = [("objective", 1.0, [t.name for t in ctx.composite.terms])]
    lo, hi = np.asarray(region.lower, float), np.asarray(region.upper, float)
    centre = np.clip(x_best, lo, hi)
    swings = []
    for i in range(len(lo)):
        X = np.tile(centre, (n, 1))
        X[:, i] = np.linspace(lo[i], hi[i], n)
        f = model.objectives_many(X, groups)[:, 0]
        swings.append(float(np.ptp(f)))
    a, b = np.argsort(swings)[::-1][:2]
    xa, xb = np.linspace(lo[a], hi[a], n), np.linspace(lo[b], hi[b], n)
    A, B = np.meshgrid(xa, xb)
    X = np.tile(centre, (A.size, 1))
    X[:, a], X[:, b] = A.ravel(), B.ravel()
    z = model.objectives_many(X, groups)[:, 0].reshape(A.shape)
    names = ctx.space.names
    return {
        "names": (names[a], names[b]),
        "x": xa,
        "y": xb,
        "z": z,
        "fixed": {names[i]: float(centre[i]) for i in range(len(names)) if i not in (a, b)},
    }


def sobol_sensitivity(ctx, recs=None, region=None, surfaces=None, n_base: int = 2048):
    """Sobol indices of the responses and objective terms on the final iteration's surfaces
    (over that iteration's region: the whole space for single-stage and sequential studies)."""
    from .sensitivity import sensitivity_table

    if recs is None:
        recs, region = final_fit(ctx)
    if not recs:
        return None
    if surfaces is None:
        surfaces = _final_surfaces(ctx, recs, region)
    if surfaces is None:
        return None
    model = ctx.composite.surrogate(*surfaces)
    return sensitivity_table(
        model, region, list(ctx.space.names), seed=ctx.spec.seed, confidence=ctx.spec.analysis.confidence, n_base=n_base
    )


#: runs nearest the best one that the linearised intervals of a direct ``bayes`` study are taken from
LOCAL_RUNS = 40


def _bayes_intervals(ctx, folder, runs, level) -> dict:
    """A ``bayes`` study's least-squares (linearised) intervals and identifiability, as SRSM's
    analysis gives them, for the report to set beside the credible intervals: at the calibration
    run of the smallest weighted MSE of the likelihood's ``curve_mse`` terms, with the Jacobian of
    Kriging history surfaces of the calibration runs (the emulator's design; in ``direct`` mode the
    :data:`LOCAL_RUNS` nearest the best in range-scaled distance).  ``{}`` when there are none."""
    from ..probabilistic.posterior import likelihood_terms
    from ..surrogate import fit_surfaces

    comp, space = ctx.composite, ctx.space
    terms = [t for t in likelihood_terms(comp, ctx.spec.strategy.predict) if t.kind == "curve_mse"]
    cal = runs[(runs["status"] == "ok") & (runs["role"] != "predictive")]
    if not terms or len(cal) <= space.n:
        return {}
    fit = sum(t.weight * cal[t.name].to_numpy(float) for t in terms)
    if not np.isfinite(fit).any():
        return {}
    best = cal.iloc[int(np.nanargmin(fit))]
    names = list(space.names)
    if ctx.spec.strategy.mode == "direct":
        X, width = cal[names].to_numpy(float), space.upper - space.lower
        near = np.argsort(np.max(np.abs(X - best[names].to_numpy(float)) / width, axis=1))
        cal = cal.iloc[np.sort(near[:LOCAL_RUNS])]
    recs = [ctx.record(ctx.store.find_id(int(i))) for i in cal["run"]]
    rec = ctx.record(ctx.store.find_id(int(best["run"])))
    try:
        Xs, _, curves = comp.surface_data(recs, space.n)
        surfaces = fit_surfaces(
            "kriging", Xs, {}, {t.name: curves[t.name] for t in terms}, space.full, ctx.spec.seed
        ).curves
    except ValueError:
        return {}
    r, J = curve_residuals(
        terms, comp.curve_samples(rec.histories), {t.name: surfaces[t.name].gradient(rec.x) for t in terms}
    )
    ci = confidence_intervals(rec.x, r, J, list(space.names), level)
    if not len(ci):
        return {}
    ident = identifiability_table(ci, J, space.lower, space.upper)
    write_atomic(folder / "confidence.csv", ci.to_csv(index=False))
    write_atomic(folder / "identifiability.csv", ident.to_csv(index=False))
    return {"confidence": ci, "identifiability": ident}


def _confidence(ctx, surfaces, runs, level):
    """CIs at the best run from the final iteration's history surfaces (curve terms only), and
    the Jacobian of the residuals they come from: ``(table, J)`` or ``(None, None)``."""
    comp = ctx.composite
    terms = mse_terms(comp)
    if not terms or surfaces is None:
        return None, None
    best = best_run(runs)
    if best is None:
        return None, None
    rec = ctx.record(ctx.store.find_id(int(best["run"])))
    if not rec.ok:
        return None, None
    curves = surfaces.curves
    r, J = curve_residuals(
        terms, comp.curve_samples(rec.histories), {t.name: curves[t.name].gradient(rec.x) for t in terms}
    )
    return confidence_intervals(rec.x, r, J, list(ctx.space.names), level), J


__all__ = [
    "analyze",
    "correlation",
    "anova_table",
    "confidence_intervals",
    "identifiability_table",
    "objective_profiles",
    "final_fit",
    "sobol_sensitivity",
    "accuracy_table",
    "curve_bundles",
]
