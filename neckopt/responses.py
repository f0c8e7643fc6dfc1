"""Turn an evaluator's RunResult into the study's responses (DESIGN.md §3 ``responses``)."""
from __future__ import annotations

import numpy as np


def extract(responses: dict, run) -> tuple[dict, dict, str | None]:
    """``(scalars, histories, problem)``: scalar responses ``{name: float}``, history responses
    ``{name: (t, y)}``; ``problem`` says why the run cannot be used (missing or non-finite)."""
    scalars, histories = {}, {}
    for name, r in responses.items():
        if r.history is not None:
            if r.history not in run.histories:
                return {}, {}, _missing("history", r.history, run.histories, name)
            t, y = run.histories[r.history]
            if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
                return {}, {}, f"response {name!r}: history {r.history!r} has non-finite values"
            histories[name] = (t, y)
    for name, r in responses.items():
        if r.scalar is not None:
            if r.scalar not in run.scalars:
                return {}, {}, _missing("scalar", r.scalar, run.scalars, name)
            v = float(run.scalars[r.scalar])
        elif r.from_ is not None:
            t, y = histories[r.from_]
            v = derive(t, y, r.op, r.at, r.t_min, r.t_max)
        else:
            continue
        if not np.isfinite(v):
            return {}, {}, f"response {name!r} is not finite ({v})"
        scalars[name] = v
    return scalars, histories, None


def derive(t, y, op: str, at: float | None = None, t_min: float | None = None, t_max: float | None = None) -> float:
    """A scalar from a history: max, min, value at a time (linear interpolation), integral
    (trapezoidal), final value; max, min, integral and final over ``[t_min, t_max]`` when given
    (NaN when the window holds no sample)."""
    if op != "at" and (t_min is not None or t_max is not None):
        keep = (t >= (t[0] if t_min is None else t_min)) & (t <= (t[-1] if t_max is None else t_max))
        if not keep.any():
            return float("nan")
        t, y = t[keep], y[keep]
    if op == "max":
        return float(np.max(y))
    if op == "min":
        return float(np.min(y))
    if op == "at":
        if not t[0] <= at <= t[-1]:
            return float("nan")
        return float(np.interp(at, t, y))
    if op == "integral":
        return float(np.trapezoid(y, t))
    if op == "final":
        return float(y[-1])
    raise ValueError(f"unknown op {op!r}")


def _missing(kind, key, got, name):
    have = ", ".join(sorted(got)) or "none"
    return f"response {name!r}: the evaluator returned no {kind} {key!r} (it returned: {have})"
