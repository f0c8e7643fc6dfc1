"""Turn an evaluator's RunResult into the study's responses (docs/keywords.md, Responses): history
channels, scalars, scalars derived from a history (``from``/``op``), responses computed by an
expression of other responses (``expression``), and the study's composites."""

from __future__ import annotations

import numpy as np

from .expressions import ExpressionError, History, compiled, expression_order


def extract(
    responses: dict, run, values: dict | None = None, composites: dict | None = None
) -> tuple[dict, dict, str | None]:
    """``(scalars, histories, problem)``: scalar responses ``{name: float}``, history responses
    ``{name: (t, y)}``; ``problem`` says why the run cannot be used (missing or non-finite).
    ``values``: the run's parameters, constants and dependent variables, which expressions may
    read; ``composites``: name -> expression text, computed last (scalars)."""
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
    derived = {n: compiled(r.expression) for n, r in responses.items() if r.expression is not None}
    derived.update({n: compiled(text) for n, text in (composites or {}).items()})
    if derived:
        env = {**(values or {}), **scalars, **{n: History(t, y) for n, (t, y) in histories.items()}}
        for name in expression_order(derived):
            try:
                v = derived[name].evaluate(env)
            except ExpressionError as exc:
                return {}, {}, f"response {name!r}: {exc}"
            if isinstance(v, History):
                if not (np.all(np.isfinite(v.t)) and np.all(np.isfinite(v.y))):
                    return {}, {}, f"response {name!r}: its history has non-finite values"
                histories[name] = (v.t, v.y)
            elif not np.isfinite(v):
                return {}, {}, f"response {name!r} is not finite ({v})"
            else:
                scalars[name] = v
            env[name] = v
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
