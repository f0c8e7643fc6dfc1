"""Global sensitivity on the metamodels: first-order and total Sobol indices (Saltelli 2002;
Jansen 1999 estimators as SALib implements them) of every scalar response and objective term,
with bootstrap confidence intervals, computed on the fitted surfaces (cheap: no simulation)."""

from __future__ import annotations

import numpy as np
import pandas as pd


def sobol_indices(
    predict,
    names,
    lower,
    upper,
    *,
    n_base: int = 4096,
    seed: int = 0,
    confidence: float = 0.95,
    resamples: int = 200,
    transform=None,
) -> dict:
    """``predict(X) -> {output: values}`` for an (M x n) array; returns ``{output: DataFrame}`` with
    columns parameter, S1, S1_conf, ST, ST_conf (SALib Sobol sampling and analysis).  The inputs
    are uniform over ``[lower, upper]``; ``transform(U)``: the points of unit-cube samples ``U``
    instead (independent inputs of any law, by their quantile functions)."""
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    if transform is not None:
        lower, upper = np.zeros(len(names)), np.ones(len(names))
    problem = {
        "num_vars": len(names),
        "names": list(names),
        "bounds": [[float(a), float(b)] for a, b in zip(lower, upper)],
    }
    X = sobol_sample.sample(problem, n_base, calc_second_order=False, seed=seed)
    if transform is not None:
        X = transform(np.clip(X, 0.5 / n_base, 1 - 0.5 / n_base))  # a Sobol' point on a face: no infinite input
    out = {}
    for name, Y in predict(X).items():
        Y = np.asarray(Y, float)
        if not np.all(np.isfinite(Y)) or np.ptp(Y) == 0:
            continue
        r = sobol_analyze.analyze(
            problem, Y, calc_second_order=False, conf_level=confidence, num_resamples=resamples, seed=seed
        )
        out[name] = pd.DataFrame(
            {"parameter": list(names), "S1": r["S1"], "S1_conf": r["S1_conf"], "ST": r["ST"], "ST_conf": r["ST_conf"]}
        )
    return out


def sensitivity_table(model, region, names, seed=0, confidence=0.95, n_base=4096) -> pd.DataFrame:
    """Sobol indices of every scalar response and objective term of a fitted
    :class:`~neckopt.objectives.SurrogateObjective`, over ``region``."""

    def predict(X):
        pred = model.predict_outputs(X, model.scalar_names)
        out = {k: pred[k][:, 0] for k in model.scalar_names}
        out.update(model.term_values_many(X))
        return out

    tables = sobol_indices(predict, names, region.lower, region.upper, n_base=n_base, seed=seed, confidence=confidence)
    frames = [df.assign(response=name) for name, df in tables.items()]
    if not frames:
        return pd.DataFrame(columns=["response", "parameter", "S1", "S1_conf", "ST", "ST_conf"])
    df = pd.concat(frames, ignore_index=True)
    return df[["response", "parameter", "S1", "S1_conf", "ST", "ST_conf"]]
