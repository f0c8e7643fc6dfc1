"""The output folder (docs/architecture.md): CSV views, ``summary.json``, and reading a folder back."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__
from .evaluators.base import STATUSES, UNSUCCESSFUL
from .fileio import write_atomic
from .objectives import feasible, rank, rating_columns
from .store import Store


def runs_frame(store: Store, parameter_names, response_names, term_names, rating_names=()) -> pd.DataFrame:
    rows = []
    rounds = store.run_rounds()
    for r in store.runs():
        params = json.loads(r["params"])
        resp = json.loads(r["responses"])
        terms = json.loads(r["terms"])
        ratings = json.loads(r["ratings"])
        row = {
            "run": r["id"],
            "iteration": r["iteration"],
            "role": r["role"],
            "round": rounds.get(r["id"]),
            "status": r["status"],
        }
        row.update({n: params.get(n) for n in parameter_names})
        row.update({n: resp.get(n) for n in response_names})
        row.update({n: terms.get(n) for n in term_names})
        row.update({n: ratings.get(n) for n in rating_names})
        row.update(
            {
                "objective": r["objective"],
                "violation": r["violation"],
                "wall_time": r["wall_time"],
                "attempts": r["attempts"],
                "message": r["message"],
            }
        )
        rows.append(row)
    cols = (
        ["run", "iteration", "role", "round", "status"]
        + list(parameter_names)
        + list(response_names)
        + list(term_names)
        + list(rating_names)
        + ["objective", "violation", "wall_time", "attempts", "message"]
    )
    return pd.DataFrame(rows, columns=cols)


def study_runs(store: Store, study) -> pd.DataFrame:
    """The runs table of a study (``runs.csv``, docs/architecture.md)."""
    spec = study.spec
    return runs_frame(store, list(spec.parameters), scalar_responses(study), study.term_names(), rating_columns(spec))


def iterations_frame(store: Store) -> pd.DataFrame:
    rows = []
    for it in store.iterations():
        flat = {k: v for k, v in it.items() if not isinstance(v, dict)}
        flat.update({f"predicted_{k}": v for k, v in it.get("predicted_terms", {}).items()})
        flat.update({f"computed_{k}": v for k, v in it.get("computed_terms", {}).items()})
        rows.append(flat)
    return pd.DataFrame(rows)


def best_run(runs: pd.DataFrame):
    """The best successful run by :func:`neckopt.objectives.rank` (the lowest objective among the
    feasible ones, else the least infeasible; ties: the first run); ``None`` when none succeeded."""
    ok = runs[runs["status"] == "ok"]
    if ok.empty:
        return None
    keys = [(rank(v, o), r) for v, o, r in zip(ok["violation"], ok["objective"], ok["run"])]
    return ok.iloc[min(range(len(keys)), key=keys.__getitem__)]


def pareto_runs(runs: pd.DataFrame, spec) -> pd.DataFrame:
    """The successful, feasible runs no other such run dominates in the study's objectives."""
    from .metrics.pareto import non_dominated

    ok = runs[(runs["status"] == "ok") & runs["violation"].map(feasible)]
    if ok.empty:
        return ok
    F = np.column_stack([ok[o.name].to_numpy(float) * (1.0 if o.goal == "min" else -1.0) for o in spec.objectives])
    return ok[non_dominated(F)].sort_values(spec.objectives[0].name)


def without_copies_of_objectives(frame: pd.DataFrame, spec, columns) -> list:
    """``columns`` but those that repeat an objective of a study of several (a response or term
    an objective is made of alone, the ``objective`` column): one column per objective."""
    if not spec.multi_objective:
        return list(columns)
    names = [o.name for o in spec.objectives]
    objectives = [frame[n].to_numpy(float) for n in names if n in frame]

    def copy(c):
        try:
            v = frame[c].to_numpy(float)
        except (TypeError, ValueError):
            return False
        return any(np.array_equal(v, o, equal_nan=True) for o in objectives)

    return [c for c in columns if c in names or c not in frame or not copy(c)]


def pareto_table(front: pd.DataFrame, study) -> pd.DataFrame:
    """``pareto.csv``: the front's runs, their parameters, one column per objective, the other
    responses and terms, the run's bookkeeping."""
    spec = study.spec
    head = ["run", "iteration", "role", "round", "status", *spec.parameters, *[o.name for o in spec.objectives]]
    rest = [c for c in front.columns if c not in head]
    return front[[c for c in head if c in front] + without_copies_of_objectives(front, spec, rest)]


def front_summary(runs: pd.DataFrame, spec, hypervolume: float | None = None) -> dict:
    """The Pareto front in a few facts: its runs, their count, the hypervolume, the run at each
    objective's extreme (its best value) and the knee run (:func:`metrics.pareto.knee_point`),
    each with its objectives and parameters."""
    from .metrics.pareto import knee_point

    front = pareto_runs(runs, spec)
    names = [o.name for o in spec.objectives]
    out = {"runs": [int(r) for r in front["run"]], "count": int(len(front)), "hypervolume": hypervolume}
    if front.empty:
        return out

    def point(row):
        return {
            "run": int(row["run"]),
            "objectives": {n: float(row[n]) for n in names},
            "parameters": {n: _value(row[n]) for n in spec.parameters},
        }

    signs = np.array([1.0 if o.goal == "min" else -1.0 for o in spec.objectives])
    F = front[names].to_numpy(float) * signs
    out["extremes"] = {n: point(front.iloc[int(np.argmin(F[:, j]))]) for j, n in enumerate(names)}
    out["knee"] = point(front.iloc[knee_point(F)])
    return out


def design_run(runs: pd.DataFrame, iterations: pd.DataFrame):
    """The run of a reliability-based study's design: the last iteration's verified optimum (its
    computed constraints cannot tell a reliable run from one that only meets the bounds, so the
    best run by objective is not the answer); ``None`` for other studies."""
    if iterations.empty or "design_run" not in iterations:
        return None
    ids = iterations["design_run"].dropna()
    row = runs[(runs["run"] == int(ids.iloc[-1])) & (runs["status"] == "ok")] if len(ids) else runs.iloc[:0]
    return row.iloc[0] if len(row) else None


def infeasible(best, iterations: pd.DataFrame, designed: bool) -> str:
    """Why the best run is not a feasible design ("" when it is): it violates a constraint, or a
    reliability-based design's check through the evaluator (the last ``reliability_check``)
    found a probability above its target.  ``designed``: ``best`` is that study's design run."""
    if not feasible(best["violation"]):
        return "the design violates a constraint" if designed else "every run violates a constraint"
    checked = designed and "reliability_check" in iterations
    checks = iterations["reliability_check"].dropna() if checked else []
    violated = [c for c in (checks.iloc[-1] if len(checks) else []) if c.get("verdict") == "violated"]
    return "; ".join(
        f"P({c['constraint']}) {c['probability']:.3g} [{c['ci_low']:.3g}, {c['ci_high']:.3g}] "
        f"is above its target {c['target']:.3g} (the reliability check through the evaluator)"
        for c in violated
    )


def summary(store: Store, runs: pd.DataFrame, iterations: pd.DataFrame, parameter_names, seed) -> dict:
    best = design_run(runs, iterations)
    designed = best is not None
    best = best_run(runs) if best is None else best
    why = "" if best is None else infeasible(best, iterations, designed)
    failed = runs[runs["status"].isin(UNSUCCESSFUL)]
    per_it = {str(int(k)): int(v) for k, v in failed.groupby("iteration").size().items()}
    out = {
        "best": None
        if best is None
        else {
            "parameters": {n: _value(best[n]) for n in parameter_names},
            "objective": float(best["objective"]),
            "run": int(best["run"]),
            "feasible": not why,
            **({"infeasible": why} if why else {}),
        },
        "evaluations": int(runs["status"].isin(STATUSES).sum()),
        "failed": int(len(failed)),
        "failed_per_iteration": per_it,
        "iterations": int(len(iterations)),
        "rounds": int(store.get_meta("rounds", 0)),
        "stop_reason": store.get_meta("stop_reason", "running"),
        "state": store.get_meta("state", "running"),
        "seed": int(seed),
        "name": store.get_meta("name"),
        "neckopt_version": __version__,
    }
    if store.get_meta("warnings"):
        out["warnings"] = store.get_meta("warnings")
    if not iterations.empty:
        last = iterations.iloc[-1]
        out["final_optimum"] = {n: _value(last[n]) for n in parameter_names if n in last and pd.notna(last[n])}
    return out


def _value(v):
    """A parameter value as JSON gives it back: a choice's name, an integer, or a float."""
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return int(v)
    return float(v)


@dataclass
class Views:
    """What ``write_views`` wrote: the summary and the runs and iterations tables (for the report)."""

    summary: dict
    runs: pd.DataFrame
    iterations: pd.DataFrame


def write_views(folder, store: Store, study) -> Views:
    """Rewrite ``runs.csv``, ``iterations.csv`` and ``summary.json`` atomically."""
    folder = Path(folder)
    spec = study.spec
    names = list(spec.parameters)
    runs = study_runs(store, study)
    its = iterations_frame(store)
    write_atomic(folder / "runs.csv", runs.to_csv(index=False))
    write_atomic(folder / "iterations.csv", its.to_csv(index=False))
    summ = summary(store, runs, its, names, spec.seed)
    if spec.multi_objective:
        front = pareto_runs(runs, spec)
        write_atomic(folder / "pareto.csv", pareto_table(front, study).to_csv(index=False))
        hv = float(its["hypervolume"].iloc[-1]) if "hypervolume" in its and len(its) else None
        summ["pareto"] = front_summary(runs, spec, hv)
    write_atomic(folder / "summary.json", json.dumps(summ, indent=2) + "\n")
    return Views(summ, runs, its)


def scalar_responses(study) -> list[str]:
    """The scalar columns of a run: its scalar responses (of every case), then the composites."""
    return [n for n, k in study.response_kinds.items() if k == "scalar"] + list(study.spec.composites)


@dataclass
class Best:
    parameters: dict
    objective: float
    run: int
    feasible: bool = True
    infeasible: str = ""  # why it is not feasible


class Results:
    """A finished or partial output folder: ``runs``, ``iterations``, ``summary``, ``history()``."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self._store = Store(self.folder, readonly=True)
        self.runs = _read_csv(self.folder / "runs.csv")
        self.iterations = _read_csv(self.folder / "iterations.csv")
        p = self.folder / "summary.json"
        self.summary = json.loads(p.read_text()) if p.exists() else {}

    @property
    def best(self) -> Best | None:
        b = self.summary.get("best")
        return Best(**b) if b else None

    def history(self, run: int, name: str):
        h = self._store.histories(int(run))
        if name not in h:
            raise KeyError(f"run {run} has no history {name!r}; it has: {', '.join(sorted(h)) or 'none'}")
        return h[name]

    def close(self):
        self._store.db.close()


def _read_csv(path):
    if not path.exists() or path.stat().st_size == 0:
        return pd.DataFrame()
    text = path.read_text()
    df = pd.read_csv(io.StringIO(text)) if text.strip() else pd.DataFrame()
    if "message" in df:
        df["message"] = [m if isinstance(m, str) else "" for m in df["message"]]
    return df


def open_results(folder) -> Results:
    return Results(folder)


__all__ = [
    "write_views",
    "Views",
    "open_results",
    "Results",
    "Best",
    "best_run",
    "runs_frame",
    "study_runs",
    "iterations_frame",
]
