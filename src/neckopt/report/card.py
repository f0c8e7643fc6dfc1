"""The results card: what a study found, in a few lines (the report's first section and
``StudyResult._repr_html_`` in a notebook)."""

from __future__ import annotations

import html
import math

import pandas as pd

_STATE = {
    "finished": "finished",
    "failed": "failed",
    "interrupted": "interrupted (continue with --resume)",
    "running": "running",
}


def significant(value, digits: int = 4, missing: str = "–") -> str:
    """``value`` rounded to ``digits`` significant digits, without a tail of zeros; ``missing``
    for none or a non-finite one."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return missing
    return f"{float(value):.{digits}g}"


def interval_digits(lower, upper, digits: int = 4) -> int:
    """Significant digits that show an interval's width: at least ``digits``, and two more than
    the decades between its size and its width (1499.6 … 1500.4, not 1500 … 1500)."""
    try:
        lo, hi = float(lower), float(upper)
    except (TypeError, ValueError):
        return digits
    size, width = max(abs(lo), abs(hi)), abs(hi - lo)
    if not (math.isfinite(size) and math.isfinite(width)) or size == 0:
        return digits
    if width == 0:
        return 15
    return int(min(15, max(digits, math.ceil(math.log10(size / width)) + 2)))


def interval(lower, upper, digits: int = 4) -> str:
    """``lower … upper`` with the digits of :func:`interval_digits`."""
    d = interval_digits(lower, upper, digits)
    return f"{significant(lower, d)} … {significant(upper, d)}"


def results_card(
    summary: dict,
    units: dict | None = None,
    confidence: pd.DataFrame | None = None,
    truth: dict | None = None,
    runs: pd.DataFrame | None = None,
    statistics: pd.DataFrame | None = None,
) -> str:
    """HTML of the card: the state and stop reason, the study's warnings (a variable that changed
    no response), each identified parameter with its unit, its
    95 % interval (when the study computed one) and the truth (``benchmark.truth``), the objective,
    evaluations, failures, iterations, rounds and the runs' compute time.  ``statistics``: a
    Monte Carlo study's (``monte_carlo_statistics.csv``): each response's mean, standard deviation
    and 5–95 % range instead of a best run (it optimises nothing)."""
    units, truth = units or {}, truth or {}
    best = summary.get("best") or {}
    warnings = "".join(f"<p class='warning'>{html.escape(w)}</p>" for w in summary.get("warnings", []))
    params = best.get("parameters") or {}
    if statistics is not None:
        rows = "".join(
            f"<tr><td>{html.escape(str(r.response))}</td><td>{significant(r.mean)}</td><td>"
            f"{significant(r.std, 3)}</td><td>{significant(r.q05)} … {significant(r.q95)}</td>"
            f"<td>{int(r.samples)}</td></tr>"
            for r in statistics.itertuples()
        )
        state = _STATE.get(summary.get("state"), str(summary.get("state", "unknown")))
        reason = html.escape(str(summary.get("stop_reason", "")))
        return (
            f"<div class='card'><p><b>{html.escape(state)}</b>{': ' + reason if reason else ''}</p>"
            f"{warnings}<table class='card'><tr><th>response</th><th>mean</th><th>standard deviation</th>"
            "<th>5 % … 95 %</th>"
            f"<th>samples</th></tr>{rows}</table><table class='card'><tr><th>evaluations</th><td>"
            f"{summary.get('evaluations', 0)} ({summary.get('failed', 0)} failed)</td></tr></table></div>"
        )
    if (summary.get("pareto") or {}).get("extremes"):
        return _front_card(summary, units)
    ci = {}
    if confidence is not None and not confidence.empty and {"parameter", "lower", "upper"} <= set(confidence):
        ci = {r.parameter: (r.lower, r.upper) for r in confidence.itertuples()}
    rows = []
    for name, value in params.items():
        lo, hi = ci.get(name, (None, None))
        shown = interval(lo, hi) if lo is not None else ""
        d = interval_digits(lo, hi) if lo is not None else 4
        cells = [html.escape(name), significant(value, d), html.escape(units.get(name) or ""), shown]
        if truth:
            cells.append(significant(truth[name]) if name in truth else "")
        rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    head = ["parameter", "value", "unit", "95 % interval"] + (["truth"] if truth else [])
    table = (
        ("<table class='card'><tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr>" + "".join(rows) + "</table>")
        if rows
        else "<p>No successful run yet.</p>"
    )
    state = _STATE.get(summary.get("state"), str(summary.get("state", "unknown")))
    facts = [
        ("objective", significant(best.get("objective"), 6) if best else "–"),
        ("best run", str(best.get("run", "–"))),
        ("evaluations", f"{summary.get('evaluations', 0)} ({summary.get('failed', 0)} failed)"),
        ("iterations", str(summary.get("iterations", 0))),
    ]
    if summary.get("rounds"):
        facts.append(("rounds", str(summary["rounds"])))
    if runs is not None and "wall_time" in runs and len(runs):
        facts.append(("compute time of the runs", f"{runs['wall_time'].sum():.3g} s"))
    if best and best.get("feasible") is False:
        facts.append(("feasible", "no: " + best.get("infeasible", "every run violates a constraint")))
    fact_html = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in facts)
    reason = html.escape(str(summary.get("stop_reason", "")))
    return (
        f"<div class='card'><p><b>{html.escape(state)}</b>{': ' + reason if reason else ''}</p>{warnings}"
        f"{table}<table class='card'>{fact_html}</table></div>"
    )


def _front_card(summary: dict, units: dict) -> str:
    """The card of a study of several objectives: the Pareto front — how many runs, the
    hypervolume they dominate, the run at each objective's best and the knee run — not one best."""
    front = summary["pareto"]
    knee, extremes = front["knee"], front["extremes"]
    objectives = list(knee["objectives"])
    params = list(knee["parameters"])
    head = (
        ["", "run"]
        + [html.escape(o) for o in objectives]
        + [html.escape(p) + (f" ({html.escape(units[p])})" if units.get(p) else "") for p in params]
    )
    rows = [(f"best {o}", extremes[o]) for o in objectives] + [("knee", knee)]

    def cell(v):
        return significant(v) if isinstance(v, (int, float)) else html.escape(str(v))

    body = "".join(
        f"<tr><th>{html.escape(what)}</th><td>{p['run']}</td>"
        + "".join(f"<td>{significant(p['objectives'][o])}</td>" for o in objectives)
        + "".join(f"<td>{cell(p['parameters'][n])}</td>" for n in params)
        + "</tr>"
        for what, p in rows
    )
    table = "<table class='card'><tr>" + "".join(f"<th>{h}</th>" for h in head) + f"</tr>{body}</table>"
    state = _STATE.get(summary.get("state"), str(summary.get("state", "unknown")))
    reason = html.escape(str(summary.get("stop_reason", "")))
    facts = [
        ("Pareto front", f"{front['count']} non-dominated runs"),
        ("hypervolume", significant(front.get("hypervolume"), 6)),
        ("evaluations", f"{summary.get('evaluations', 0)} ({summary.get('failed', 0)} failed)"),
        ("iterations", str(summary.get("iterations", 0))),
    ]
    fact_html = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in facts)
    return (
        f"<div class='card front'><p><b>{html.escape(state)}</b>{': ' + reason if reason else ''}</p>"
        f"<table class='card'>{fact_html}</table><p>The front's extremes (each objective at its best) "
        "and its knee (the run farthest below the line through the extremes, objectives scaled to the front; "
        f"Das 1999): every run of the front is in pareto.csv.</p>{table}</div>"
    )


def study_card(
    study,
    summary: dict,
    confidence: pd.DataFrame | None = None,
    runs: pd.DataFrame | None = None,
    statistics: pd.DataFrame | None = None,
) -> str:
    """:func:`results_card` with the units and the truth of a loaded study."""
    units = {n: p.unit for n, p in study.spec.parameters.items()}
    bench = getattr(study.spec, "benchmark", None)
    truth = dict(bench.truth) if bench is not None and getattr(bench, "truth", None) else None
    return results_card(summary, units, confidence, truth, runs, statistics)
