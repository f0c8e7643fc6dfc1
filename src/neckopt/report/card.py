"""The results card: what a study found, in a few lines (the report's first section and
``StudyResult._repr_html_`` in a notebook)."""
from __future__ import annotations

import html
import math

import pandas as pd

_STATE = {"finished": "finished", "failed": "failed", "interrupted": "interrupted (continue with --resume)",
          "running": "running"}


def significant(value, digits: int = 4, missing: str = "–") -> str:
    """``value`` rounded to ``digits`` significant digits, without a tail of zeros; ``missing``
    for none or a non-finite one."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return missing
    return f"{float(value):.{digits}g}"


def results_card(summary: dict, units: dict | None = None, confidence: pd.DataFrame | None = None,
                 truth: dict | None = None, runs: pd.DataFrame | None = None,
                 statistics: pd.DataFrame | None = None) -> str:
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
        rows = "".join(f"<tr><td>{html.escape(str(r.response))}</td><td>{significant(r.mean)}</td><td>"
                       f"{significant(r.std, 3)}</td><td>{significant(r.q05)} … {significant(r.q95)}</td>"
                       f"<td>{int(r.samples)}</td></tr>" for r in statistics.itertuples())
        state = _STATE.get(summary.get("state"), str(summary.get("state", "unknown")))
        reason = html.escape(str(summary.get("stop_reason", "")))
        return (f"<div class='card'><p><b>{html.escape(state)}</b>{': ' + reason if reason else ''}</p>"
                f"{warnings}<table class='card'><tr><th>response</th><th>mean</th><th>standard deviation</th>"
                "<th>5 % … 95 %</th>"
                f"<th>samples</th></tr>{rows}</table><table class='card'><tr><th>evaluations</th><td>"
                f"{summary.get('evaluations', 0)} ({summary.get('failed', 0)} failed)</td></tr></table></div>")
    ci = {}
    if confidence is not None and not confidence.empty and {"parameter", "lower", "upper"} <= set(confidence):
        ci = {r.parameter: (r.lower, r.upper) for r in confidence.itertuples()}
    rows = []
    for name, value in params.items():
        lo, hi = ci.get(name, (None, None))
        interval = f"{significant(lo)} … {significant(hi)}" if lo is not None else ""
        cells = [html.escape(name), significant(value), html.escape(units.get(name) or ""), interval]
        if truth:
            cells.append(significant(truth[name]) if name in truth else "")
        rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    head = ["parameter", "value", "unit", "95 % interval"] + (["truth"] if truth else [])
    table = ("<table class='card'><tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr>" + "".join(rows)
             + "</table>") if rows else "<p>No successful run yet.</p>"
    state = _STATE.get(summary.get("state"), str(summary.get("state", "unknown")))
    facts = [("objective", significant(best.get("objective"), 6) if best else "–"),
             ("best run", str(best.get("run", "–"))),
             ("evaluations", f"{summary.get('evaluations', 0)} ({summary.get('failed', 0)} failed)"),
             ("iterations", str(summary.get("iterations", 0)))]
    if summary.get("rounds"):
        facts.append(("rounds", str(summary["rounds"])))
    if runs is not None and "wall_time" in runs and len(runs):
        facts.append(("compute time of the runs", f"{runs['wall_time'].sum():.3g} s"))
    if best and best.get("feasible") is False:
        facts.append(("feasible", "no: " + best.get("infeasible", "every run violates a constraint")))
    fact_html = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in facts)
    reason = html.escape(str(summary.get("stop_reason", "")))
    return (f"<div class='card'><p><b>{html.escape(state)}</b>{': ' + reason if reason else ''}</p>{warnings}"
            f"{table}<table class='card'>{fact_html}</table></div>")


def study_card(study, summary: dict, confidence: pd.DataFrame | None = None, runs: pd.DataFrame | None = None,
               statistics: pd.DataFrame | None = None) -> str:
    """:func:`results_card` with the units and the truth of a loaded study."""
    units = {n: p.unit for n, p in study.spec.parameters.items()}
    bench = getattr(study.spec, "benchmark", None)
    truth = dict(bench.truth) if bench is not None and getattr(bench, "truth", None) else None
    return results_card(summary, units, confidence, truth, runs, statistics)
