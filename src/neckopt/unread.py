"""Variables the solver may not read: runs in which a variable took several values and no
response moved.  Judged on the evaluator's own results (its scalars and histories, before any
response expression), so a template that lacks a parameter or an option the function ignores
shows after the first iteration, whatever the evaluator.

Two exact readings of the runs, no model: when no result moved in any run, every variable that
took several values changed nothing; otherwise a variable changed nothing when the runs that
differ in it alone (all other variables equal, as in designs drawn from a grid) exist and none of
them moved a result."""

from __future__ import annotations

import numpy as np

#: a result moved when it changed by more than this, relative to its magnitude
TOLERANCE = 1e-12
#: the successful runs judged at most (the first ones: a sample of thousands says no more)
MAX_RUNS = 200


def results_of(res) -> dict:
    """A run's results as ``{name: array}`` (a history: its times, then its values)."""
    out = {k: np.atleast_1d(np.asarray(v, float)) for k, v in res.scalars.items()}
    for k, (t, y) in res.histories.items():
        out[k] = np.concatenate([np.asarray(t, float).ravel(), np.asarray(y, float).ravel()])
    return out


def _moved(a: dict, b: dict) -> bool:
    for k in a.keys() & b.keys():
        u, v = a[k], b[k]
        if u.shape != v.shape:
            return True
        if np.any(np.abs(u - v) > TOLERANCE * np.maximum(np.abs(u), np.abs(v))):
            return True
    return False


def unmoved(X, results: list[dict], width) -> list[int]:
    """The indices of the variables that changed no result in the runs at points ``X`` (one row
    per run, ``results`` its :func:`results_of`); ``width``: each variable's range (two values
    closer than ``TOLERANCE`` of it are one)."""
    X = np.atleast_2d(np.asarray(X, float))
    width = np.asarray(width, float)
    if len(X) < 2 or not any(results):
        return []
    varied = [k for k in range(X.shape[1]) if np.ptp(X[:, k]) > TOLERANCE * width[k]]
    if not any(_moved(results[0], r) for r in results[1:]):
        return varied  # nothing moved at all
    out = []
    for k in varied:
        others = [j for j in range(X.shape[1]) if j != k]
        groups: dict = {}
        for i, x in enumerate(X):
            groups.setdefault(tuple(x[others]), []).append(i)
        pairs = [(g[0], i) for g in groups.values() for i in g[1:] if abs(X[i, k] - X[g[0], k]) > TOLERANCE * width[k]]
        if pairs and not any(_moved(results[a], results[b]) for a, b in pairs):
            out.append(k)
    return out


def message(name: str) -> str:
    return f"{name} changed no response: is it read by the solver?"
