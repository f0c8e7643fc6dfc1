"""The tables of a ``monte_carlo`` study: statistics and histograms of every scalar response, the
probability of passing each constraint bound (Monte Carlo with its exact interval, FORM's β and
design point, importance sampling), and the stochastic contribution of each variable (first-order
and total Sobol indices under the declared distributions, LS-OPT's "stochastic contribution";
on a linear model with independent inputs the first-order index of x_i is a_i² σ_i² / Σ a_j² σ_j²).

On the metamodel the samples are drawn here from the final surfaces; direct, they are the runs,
and FORM and importance sampling were run by the strategy (its iteration 2)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..probabilistic import describe, exceedance, form, form_failure, histogram, importance_sampling, quantiles, sample
from ..probabilistic.problem import (
    DEFAULT_IMPORTANCE_SAMPLES,
    DEFAULT_SAMPLES,
    limit_bounds,
    marginals,
    reliability_row,
)
from ..results import scalar_responses
from .sensitivity import sobol_indices

#: Sobol base samples for the stochastic contribution (N (n + 2) metamodel evaluations)
CONTRIBUTION_BASE = 2048


def probabilistic_tables(ctx, runs: pd.DataFrame, surfaces=None, region=None) -> dict:
    """``{"statistics", "histograms", "probabilities", "contribution", "correlation"}`` (DataFrames)
    of a ``monte_carlo`` study; ``surfaces``: the final ones, fitted over ``region`` (needed on the
    metamodel, used for the contribution when direct); ``runs``: the study's runs table."""
    spec, st = ctx.spec, ctx.spec.strategy
    names = list(ctx.space.names)
    outputs = scalar_responses(ctx.study)
    ms = marginals(spec)
    level = spec.analysis.confidence
    model = ctx.composite.surrogate(*surfaces) if surfaces is not None else None
    if st.mode == "direct":
        samples = _sample_runs(ctx)
        ok = runs[(runs["status"] == "ok") & runs["run"].isin(samples)]
        X, Y = ok[names].to_numpy(float), {k: ok[k].to_numpy(float) for k in outputs}
        failed = int(len(samples) - len(ok))
        outside = 0
    else:
        if model is None:
            return {}
        X = sample(ms, st.samples or DEFAULT_SAMPLES["metamodel"], ctx.rng(0, 77), st.sampling)
        Y = _predict(model, X, outputs)
        outside = int(np.sum(~region.contains(X)))
        failed = 0
    stats = pd.DataFrame(
        [{"response": k, **describe(v), "failed": failed, "outside_fitted_box": outside} for k, v in Y.items()]
    )
    hist = pd.concat([_histogram_rows(k, v) for k, v in Y.items()], ignore_index=True) if Y else pd.DataFrame()
    ran = _direct_reliability(ctx) if st.mode == "direct" else []
    prob = pd.DataFrame(
        [_bound_row(ctx, model, ms, names, j, b, Y, level, ran) for j, b in enumerate(limit_bounds(spec))]
    )
    out = {
        "statistics": stats,
        "histograms": hist,
        "probabilities": prob,
        "correlation": _sample_correlation(X, Y, names),
    }
    if model is not None:
        out["contribution"] = stochastic_contribution(
            lambda Z: _predict(model, Z, outputs), ms, names, seed=spec.seed, confidence=level
        )
    return out


def stochastic_contribution(predict, ms, names, *, seed=0, confidence=0.95, n_base=CONTRIBUTION_BASE) -> pd.DataFrame:
    """The share of each variable in each output's variance under the independent ``ms``:
    first-order (S1) and total (ST) Sobol indices with their intervals (SALib, inputs through
    the marginals' quantile functions)."""
    tables = sobol_indices(
        predict,
        names,
        None,
        None,
        n_base=n_base,
        seed=seed,
        confidence=confidence,
        transform=lambda U: quantiles(ms, U),
    )
    frames = [df.assign(response=k) for k, df in tables.items()]
    if not frames:
        return pd.DataFrame(columns=["response", "parameter", "S1", "S1_conf", "ST", "ST_conf"])
    return pd.concat(frames, ignore_index=True)[["response", "parameter", "S1", "S1_conf", "ST", "ST_conf"]]


def _sample_runs(ctx) -> set:
    return {m["run"] for m in ctx.store.members(1) if m["role"] == "sample"}


def _predict(model, X, outputs) -> dict:
    pred = model.predict_outputs(X, outputs)
    return {k: np.asarray(pred[k], float)[:, 0] for k in outputs}


def _histogram_rows(name, y) -> pd.DataFrame:
    counts, edges = histogram(y)
    return pd.DataFrame({"response": name, "lower": edges[:-1], "upper": edges[1:], "count": counts})


def _sample_correlation(X, Y, names) -> pd.DataFrame:
    cols = {**{n: X[:, i] for i, n in enumerate(names)}, **Y}
    df = pd.DataFrame(cols).replace([np.inf, -np.inf], np.nan).dropna()
    return df.corr() if len(df) > 2 else pd.DataFrame()


def _direct_reliability(ctx) -> list:
    """The FORM and importance-sampling records the direct strategy stored with its iteration 2."""
    done = [it for it in ctx.store.iterations() if it["iteration"] == 2]
    return done[0].get("reliability", []) if done else []


def _bound_row(ctx, model, ms, names, j, bound, Y, level, ran) -> dict:
    """One constraint bound: Monte Carlo from the samples; FORM and importance sampling on the
    metamodel, or as the strategy ran them through the evaluator (``ran``)."""
    name, response, threshold, side, target = bound
    mc = exceedance(Y.get(response, []), threshold, side, level)
    row = {
        "constraint": name,
        "response": response,
        "side": side,
        "threshold": threshold,
        "mc_probability": mc["probability"],
        "mc_ci_low": mc["ci"][0],
        "mc_ci_high": mc["ci"][1],
        "mc_failures": mc["failures"],
        "mc_samples": mc["samples"],
        "target": target,
    }
    st = ctx.spec.strategy
    if not st.reliability:
        return row
    if st.mode == "direct":
        found = [r for r in ran if r["constraint"] == name and r["side"] == side]
        rel = found[0] if found else {}
    else:
        seed = int(ctx.rng(0, 78, j).integers(2**31))
        try:
            r = form(lambda X: _predict(model, X, [response])[response], ms, threshold, side, seed=seed)
            s = importance_sampling(
                r, st.importance_samples or DEFAULT_IMPORTANCE_SAMPLES["metamodel"], block=1000, seed=seed, level=level
            )
            rel = reliability_row(r, s, names)
        except Exception as exc:  # OpenTURNS gives up: no point of the surface reaches the bound
            rel = {"error": form_failure(exc)}
    for k, v in rel.items():
        if k in ("design_point", "importance"):
            row.update({f"{k}_{n}": v.get(n) for n in names})
        elif k not in ("constraint", "response", "threshold", "side"):
            row[k] = v
    return row
