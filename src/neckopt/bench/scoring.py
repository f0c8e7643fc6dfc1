"""Scoring a bench: each method's answer noise-free, best-so-far by evaluation and round, the
per-method summary, and the evaluator time of a method (the reference optimum is run in
:mod:`.methods`, which imports this module and not the other way round)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

#: the scalar response ``--noise`` adds to the objective every method sees
NOISE = "bench_noise"


class EvaluatorTime:
    """A progress handler that adds up the wall time during which at least one run was being
    simulated (concurrent runs count once), from the start and end each run's evaluator call
    stamps on its result — in the driver, in worker processes, on Dask or Slurm alike; the store
    writes and response extraction around it are the method's overhead, like its proposals."""

    def __init__(self):
        self.intervals = []

    def __call__(self, event):
        if event.get("event") == "run" and event.get("interval"):
            self.intervals.append(tuple(event["interval"]))

    @property
    def seconds(self) -> float:
        total, end = 0.0, -np.inf
        for a, b in sorted(self.intervals):
            if b > end:
                total += b - max(a, end)
                end = b
        return total


def penalised_or_inf(r) -> float:
    """What the methods are told (direct.penalised), +inf for a failed run."""
    from ..strategy.direct import penalised

    return penalised(r) if r.ok else math.inf


def rounds_so_far(records, run_rounds: dict) -> list[int]:
    """Per record (in run-id order) the rounds the method had used when it arrived: the highest
    round number so far, from the store's record of which runs went to the executors together
    (``Store.run_rounds``)."""
    out, top = [], 0
    for r in records:
        top = max(top, run_rounds.get(r.id, top + 1))
        out.append(top)
    return out


def score(study, method, k, records, wall, evaluator_s, run_rounds):
    """The run each method saw as best, scored noise-free; best-so-far curves by evaluation and round."""
    names = list(study.spec.parameters)
    records = sorted(records, key=lambda r: r.id)
    seen = [penalised_or_inf(r) for r in records]
    clean = [s - r.terms.get(NOISE, 0.0) if np.isfinite(s) else s for s, r in zip(seen, records)]
    rounds = rounds_so_far(records, run_rounds)
    best_i, curve = None, []
    for i, s in enumerate(seen):
        if np.isfinite(s) and (best_i is None or s < seen[best_i]):
            best_i = i
        curve.append({"evaluation": i + 1, "round": rounds[i], "best": clean[best_i] if best_i is not None else np.nan})
    row = {
        "method": method,
        "seed": k,
        "evaluations": len(records),
        "rounds": rounds[-1] if rounds else 0,
        "failed": sum(not r.ok for r in records),
        "best": clean[best_i] if best_i is not None else np.nan,
        "wall_s": wall,
        "evaluator_s": evaluator_s,
        "overhead_s": wall - evaluator_s,
    }
    truth = study.spec.benchmark.truth if study.spec.benchmark else {}
    if best_i is not None:
        x = records[best_i].x
        row.update({n: float(v) for n, v in zip(names, x)})
        if truth:
            lo = np.array([study.spec.parameters[n].lower for n in truth])
            hi = np.array([study.spec.parameters[n].upper for n in truth])
            xt = np.array([x[names.index(n)] for n in truth])
            err = np.abs(xt - np.array(list(truth.values()))) / (hi - lo)
            row["param_error"] = float(err.max())  # worst parameter, fraction of its range
    return row, pd.DataFrame(curve)


def score_moo(ctx, method, k, records, wall, evaluator_s, reference, run_rounds):
    """A method on a study with several objectives: the hypervolume of its feasible front after
    each evaluation and round, against the study's ``reference`` point (one for every method)."""
    from ..metrics.pareto import hypervolume, non_dominated

    ref = reference
    records = sorted(records, key=lambda r: r.id)
    rounds, curve, F = rounds_so_far(records, run_rounds), [], []
    for i, r in enumerate(records):
        if r.ok and r.feasible:
            F.append(ctx.composite.objectives(r.terms))
        hv = hypervolume(np.array(F)[non_dominated(np.array(F))], ref) if F else 0.0
        curve.append({"evaluation": i + 1, "round": rounds[i], "best": hv})
    front = int(non_dominated(np.array(F)).sum()) if F else 0
    row = {
        "method": method,
        "seed": k,
        "evaluations": len(records),
        "rounds": rounds[-1] if rounds else 0,
        "failed": sum(not r.ok for r in records),
        "best": curve[-1]["best"] if curve else 0.0,
        "front_size": front,
        "wall_s": wall,
        "evaluator_s": evaluator_s,
        "overhead_s": wall - evaluator_s,
    }
    return row, pd.DataFrame(curve)


def summarise(runs, curves, reference):
    rows = []
    for method, g in runs.groupby("method", sort=False):
        q1, med, q3 = np.nanpercentile(g["best"], [25, 50, 75])
        row = {
            "method": method,
            "best_median": med,
            "best_q1": q1,
            "best_q3": q3,
            "evaluations": float(g["evaluations"].median()),
            "rounds": float(g["rounds"].median()),
        }
        if "param_error" in g:
            row["param_error_median"] = float(np.nanmedian(g["param_error"]))
        if reference is not None:
            c = curves[curves["method"] == method]
            for p in (0.01, 0.10):
                hit = []
                for _, cs in c.groupby("seed"):
                    ok = cs[cs["best"] <= reference + p * (abs(reference) if reference != 0 else 1.0)]
                    hit.append(ok["evaluation"].iloc[0] if len(ok) else np.inf)
                row[f"evals_to_{int(p * 100)}pct"] = float(np.median(hit))
        row.update(
            {
                "wall_s": float(g["wall_s"].median()),
                "evaluator_s": float(g["evaluator_s"].median()),
                "overhead_s": float(g["overhead_s"].median()),
            }
        )
        rows.append(row)
    return pd.DataFrame(rows)
