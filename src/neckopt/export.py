"""An output folder's runs as an optuna study (``neckopt export FOLDER --optuna URL``), so that
optuna-dashboard and ``optuna.visualization`` work on neckopt results.

Each run becomes a trial: its parameters with the study's distributions (continuous → float,
integer → int, discrete and categorical → categorical), its objective (or the objectives of a
multi-objective study) as the value, a failed or timed-out run as a failed trial; the run id,
iteration, role, constraint violation and message are user attributes, and the violation is
optuna's ``constraints`` attribute (feasible when ≤ 0), as its constrained samplers write it.
The runs are read from the store as stored (no CSV round trip).  A value a rounding off its
bound (stores written before points were clipped) is put on the bound; a value further outside
(a noise variable's sample beyond its box) widens the parameter's distribution to hold it.
"""

from __future__ import annotations

import json
import math
import sqlite3
from pathlib import Path

import yaml

from .errors import NeckoptError
from .store import Store

#: a value this far (relative to the parameter's range) outside a bound is a rounding: clipped
BOUND_ROUNDING = 1e-9
_SQLITE_HEADER = b"SQLite format 3\x00"  # https://www.sqlite.org/fileformat.html §1.3


def _distributions(parameters: dict, rows: list[dict]):
    """Optuna's distribution of each parameter: the study's bounds, widened to hold every stored
    value that lies further outside them than a rounding."""
    import optuna.distributions as od

    out = {}
    for name, p in parameters.items():
        kind = p.get("type", "continuous")
        if kind == "discrete":
            out[name] = od.CategoricalDistribution([float(v) for v in p["values"]])
            continue
        if kind == "categorical":
            out[name] = od.CategoricalDistribution(list(p["choices"]))
            continue
        lo, hi = float(p["lower"]), float(p["upper"])
        tol = BOUND_ROUNDING * max(hi - lo, abs(lo), abs(hi), 1e-300)
        seen = [float(r["params"][name]) for r in rows]
        lo, hi = min([lo] + [v for v in seen if v < lo - tol]), max([hi] + [v for v in seen if v > hi + tol])
        if kind == "integer":
            out[name] = od.IntDistribution(math.floor(lo), math.ceil(hi))
        else:
            out[name] = od.FloatDistribution(lo, hi)
    return out


def _value(dist, v, parameter: dict):
    """A run's value of a parameter as its optuna distribution holds it (a rounding outside a
    bound put on the bound)."""
    import optuna.distributions as od

    if isinstance(dist, od.IntDistribution):
        return min(max(int(round(float(v))), dist.low), dist.high)
    if isinstance(dist, od.FloatDistribution):
        return min(max(float(v), dist.low), dist.high)
    if v in dist.choices:
        return v
    if parameter.get("type") == "categorical":  # stored as the index of the choice
        return dist.choices[int(round(float(v)))]
    return min(dist.choices, key=lambda c: abs(float(c) - float(v)))


def _stored_runs(folder: Path, names) -> list[dict]:
    """The runs of the folder's store, with their parameters, terms and objective as stored."""
    store = Store(folder, readonly=True)
    try:
        rows = [dict(r) for r in store.runs()]
    except sqlite3.DatabaseError as exc:
        raise NeckoptError(f"{store.path}: cannot read the runs ({exc})") from None
    finally:
        store.db.close()
    for r in rows:
        r["params"], r["terms"] = json.loads(r["params"]), json.loads(r["terms"])
        missing = [n for n in names if r["params"].get(n) is None]
        if missing:
            raise NeckoptError(
                f"{folder}: run {r['id']} has no value of {', '.join(missing)}: the store "
                "does not hold the runs of this study.yaml"
            )
    return rows


def _check_storage(storage: str, folder: Path):
    """Refuse, before optuna touches it, a storage URL that is no URL, an SQLite file in a
    missing folder, a file that is no SQLite database, and a database of other tables: a neckopt
    store (the study's own, say) or another program's, which optuna would add its tables to."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    try:
        url = make_url(storage)
    except ArgumentError:
        raise NeckoptError(f"--optuna {storage!r} is not a storage URL; give e.g. sqlite:///study.db") from None
    if url.get_backend_name() != "sqlite" or url.database in (None, "", ":memory:"):
        return
    db = Path(url.database)
    if db.is_dir():
        raise NeckoptError(
            f"--optuna {storage}: {db} is a folder; name a database file in it, e.g. sqlite:///{db / 'study.db'}"
        )
    if not db.parent.is_dir():
        raise NeckoptError(f"--optuna {storage}: the folder {db.parent} does not exist")
    own = folder / Store.FILE
    if db.exists() and own.exists() and db.samefile(own):
        raise NeckoptError(
            f"--optuna {storage} is the study's own store; optuna's tables do not belong "
            "in it: give another file, e.g. sqlite:///optuna.db"
        )
    if not db.is_file() or db.stat().st_size == 0:  # new (or empty: SQLite starts it)
        return
    with open(db, "rb") as f:
        if f.read(len(_SQLITE_HEADER)) != _SQLITE_HEADER:
            raise NeckoptError(f"--optuna {storage}: {db} is not an SQLite database; give a new file or an optuna one")
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
        try:
            tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        finally:
            con.close()
    except sqlite3.DatabaseError as exc:
        raise NeckoptError(f"--optuna {storage}: cannot read {db} ({exc})") from None
    if {"runs", "members", "iterations"} <= tables:
        raise NeckoptError(f"--optuna {storage}: {db} is a neckopt store, not an optuna one; give another file")
    if tables and "studies" not in tables:
        raise NeckoptError(
            f"--optuna {storage}: {db} is another program's database (tables "
            f"{', '.join(sorted(tables)[:4])}…), not an optuna one; give another file"
        )


def to_optuna(folder, storage, study_name: str | None = None):
    """Write the runs of ``folder`` into a new optuna study in ``storage`` (an optuna storage URL,
    e.g. ``sqlite:///study.db``, or an opened optuna storage); returns the optuna study.  Refuses
    to add to an existing one."""
    import optuna
    from sqlalchemy.exc import SQLAlchemyError

    folder = Path(folder)
    spec_file = folder / "study.yaml"
    if not spec_file.is_file():
        raise NeckoptError(f"{folder}: not a neckopt output folder (no study.yaml)")
    try:
        spec = yaml.safe_load(spec_file.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise NeckoptError(f"{spec_file}: not the study as run ({exc})") from None
    if not isinstance(spec, dict) or not isinstance(spec.get("parameters"), dict) or "name" not in spec:
        raise NeckoptError(f"{spec_file}: not the study as run (no name or parameters)")
    name = study_name or spec["name"]
    objectives = spec.get("objectives") or []
    columns = [o["name"] for o in objectives]
    directions = [("maximize" if o.get("goal") == "max" else "minimize") for o in objectives] or ["minimize"]
    rows = _stored_runs(folder, list(spec["parameters"]))
    dists = _distributions(spec["parameters"], rows)
    trials = [_trial(row, dists, spec["parameters"], columns) for row in rows]
    if isinstance(storage, str):
        _check_storage(storage, folder)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        opened = optuna.storages.get_storage(storage)  # once: each opening reads optuna's migrations
        if name in optuna.study.get_all_study_names(storage=opened):
            raise NeckoptError(f"{storage} already holds an optuna study named {name!r}; give another --study-name")
        study = optuna.create_study(storage=opened, study_name=name, directions=directions)
    except (ValueError, ImportError, RuntimeError, SQLAlchemyError) as exc:  # a malformed URL, a driver
        # missing, an optuna schema of another version, a database refusing
        raise NeckoptError(f"cannot open the optuna storage {storage!r}: {_first_line(exc)}") from None
    try:
        study.set_user_attr("neckopt_folder", str(folder.resolve()))
        study.add_trials(trials)
    except SQLAlchemyError as exc:
        optuna.delete_study(study_name=name, storage=opened)
        raise NeckoptError(f"cannot write to the optuna storage {storage!r}: {_first_line(exc)}") from None
    return study


def _trial(row: dict, dists: dict, parameters: dict, columns: list[str]):
    import optuna

    ok = row["status"] == "ok"
    values = None
    if ok:
        values = [row["terms"].get(c) for c in columns] if columns else [row["objective"]]
        ok = all(v is not None and math.isfinite(float(v)) for v in values)
    message = str(row.get("message") or "")
    if row["status"] == "ok" and not ok:
        message = "an objective is not finite"
    violation = float(row.get("violation") or 0.0)
    return optuna.trial.create_trial(
        params={n: _value(d, row["params"][n], parameters[n]) for n, d in dists.items()},
        distributions=dists,
        values=[float(v) for v in values] if ok else None,
        state=optuna.trial.TrialState.COMPLETE if ok else optuna.trial.TrialState.FAIL,
        user_attrs={
            "run": int(row["id"]),
            "iteration": int(row["iteration"]),
            "role": str(row["role"]),
            "status": str(row["status"]),
            "violation": violation,
            "message": message,
        },
        system_attrs={"constraints": [violation]} if ok else {},
    )


def _first_line(exc) -> str:
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0]
