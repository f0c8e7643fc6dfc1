"""An output folder's runs as an optuna study (``neckopt export FOLDER --optuna URL``), so that
optuna-dashboard and ``optuna.visualization`` work on neckopt results.

Each run becomes a trial: its parameters with the study's distributions (continuous → float,
integer → int, discrete and categorical → categorical), its objective (or the objectives of a
multi-objective study) as the value, a failed or timed-out run as a failed trial; the run id,
iteration, role, constraint violation and message are user attributes, and the violation is
optuna's ``constraints`` attribute (feasible when ≤ 0), as its constrained samplers write it.
"""
from __future__ import annotations

from pathlib import Path

import yaml

from .errors import NeckoptError


def _distributions(parameters: dict):
    import optuna.distributions as od
    out = {}
    for name, p in parameters.items():
        kind = p.get("type", "continuous")
        if kind == "integer":
            out[name] = od.IntDistribution(int(p["lower"]), int(p["upper"]))
        elif kind == "discrete":
            out[name] = od.CategoricalDistribution([float(v) for v in p["values"]])
        elif kind == "categorical":
            out[name] = od.CategoricalDistribution(list(p["choices"]))
        else:
            out[name] = od.FloatDistribution(float(p["lower"]), float(p["upper"]))
    return out


def _value(dist, v, parameter: dict):
    """A run's value of a parameter as its optuna distribution holds it."""
    import optuna.distributions as od
    if isinstance(dist, od.IntDistribution):
        return int(round(float(v)))
    if isinstance(dist, od.FloatDistribution):
        return float(v)
    if v in dist.choices:
        return v
    if parameter.get("type") == "categorical":            # stored as the index of the choice
        return dist.choices[int(round(float(v)))]
    return min(dist.choices, key=lambda c: abs(float(c) - float(v)))


def to_optuna(folder, storage: str, study_name: str | None = None):
    """Write the runs of ``folder`` into a new optuna study in ``storage`` (an optuna storage URL,
    e.g. ``sqlite:///study.db``); returns the optuna study.  Refuses to add to an existing one."""
    import optuna
    from .results import open_results
    folder = Path(folder)
    spec_file = folder / "study.yaml"
    if not spec_file.exists():
        raise NeckoptError(f"{folder}: not a neckopt output folder (no study.yaml)")
    spec = yaml.safe_load(spec_file.read_text())
    name = study_name or spec["name"]
    objectives = spec.get("objectives") or []
    columns = [o["name"] for o in objectives] or ["objective"]
    directions = [("maximize" if o.get("goal") == "max" else "minimize") for o in objectives] or ["minimize"]
    try:
        if name in optuna.study.get_all_study_names(storage=storage):
            raise NeckoptError(f"{storage} already holds an optuna study named {name!r}; give another --study-name")
    except (ValueError, ImportError) as exc:       # a malformed URL or a database driver missing
        raise NeckoptError(f"cannot open the optuna storage {storage!r}: {exc}") from None
    dists = _distributions(spec["parameters"])
    res = open_results(folder)
    try:
        runs = res.runs
    finally:
        res.close()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(storage=storage, study_name=name, directions=directions)
    study.set_user_attr("neckopt_folder", str(folder.resolve()))
    trials = []
    for row in runs.to_dict("records"):
        ok = row["status"] == "ok"
        params = {n: _value(d, row[n], spec["parameters"][n]) for n, d in dists.items()}
        values = [float(row[c]) for c in columns] if ok else None
        violation = float(row.get("violation") or 0.0)
        trials.append(optuna.trial.create_trial(
            params=params, distributions=dists, values=values,
            state=optuna.trial.TrialState.COMPLETE if ok else optuna.trial.TrialState.FAIL,
            user_attrs={"run": int(row["run"]), "iteration": int(row["iteration"]), "role": str(row["role"]),
                        "status": str(row["status"]), "violation": violation, "message": str(row.get("message") or "")},
            system_attrs={"constraints": [violation]} if ok else {}))
    study.add_trials(trials)
    return study
