"""The HTML report: a single self-contained ``report.html`` (images embedded) and ``plots/``."""
from __future__ import annotations

import base64
import html
from pathlib import Path

import numpy as np
import pandas as pd

from .. import __version__
from ..objectives import feasible
from ..objectives.least_squares import DETERMINED_WIDTH
from ..fileio import write_atomic
from . import plots
from .card import significant, study_card
from ..results import scalar_responses


def write_report(folder, study, tables: dict, summary: dict, iterations: pd.DataFrame, runs: pd.DataFrame,
                 light: bool = False) -> Path:
    """``report.html`` and ``plots/``; ``light``: the per-iteration version written while the
    study runs (summary, history, iterations, failures; PNG only; the rest comes at the end).
    Beside each PNG, the vector files of ``analysis.plot_files``."""
    folder = Path(folder)
    (folder / "plots").mkdir(exist_ok=True)
    vector = () if light else tuple(study.spec.analysis.plot_files)

    def plot_file(name):
        return plots.PlotFile(folder / "plots" / name, vector)
    return _write(folder, plot_file, study, tables, summary, iterations, runs, light)


def _write(folder, plot_file, study, tables, summary, iterations, runs, light=False):
    path = folder / "report.html"
    write_atomic(path, render(plot_file, study, tables, summary, iterations, runs, light))
    return path


def render(plot_file, study, tables, summary, iterations, runs, light=False, live: dict | None = None) -> str:
    """The report page as HTML text.  ``live``: the live view's page (``neckopt serve``):
    ``{"refresh_s": s, "source": text}`` adds the latest runs and, while the study is not
    finished, reloads itself every ``refresh_s`` seconds (no script, no request but the page)."""
    names = list(study.spec.parameters)
    labels = _run_labels(runs, names) if not runs.empty else {}      # hover text, once for every plot
    sections = [("Summary", study_card(study, summary, tables.get("confidence"), runs,
                                       tables.get("monte_carlo_statistics")))]
    if live is not None and not runs.empty:
        cols = [c for c in ["run", "iteration", "role", "status", *names, "objective", "wall_time", "message"] if c in runs]
        sections.append(("Latest runs", _table(runs[cols].tail(25).iloc[::-1], scroll=True)))
    if not iterations.empty and "predicted_objective" in iterations:
        done = iterations.dropna(subset=["predicted_objective"]).copy()
        if not done.empty:
            done["best_objective"] = [_best_until(runs, k) for k in done["iteration"]]
            sections.append(("Optimisation history", embed_png(plots.optimisation_history(done, plot_file("history")))))
            if not light:                  # one panel per parameter: the costly one
                sections.append(("Parameters and region of interest",
                                 embed_png(plots.parameter_trajectories(
                                     done, names, plot_file("parameters"),
                                     _parameter_units(study)))))
        sections.append(("Iterations", _iterations_table(iterations, names)))
    if study.spec.multi_objective and not runs.empty:
        from ..results import pareto_runs
        front = pareto_runs(runs, study.spec)
        sections.append(("Trade-off: the Pareto front", "<p>Every successful run by its iteration, the computed "
                         "Pareto front (red), the front's hypervolume per iteration; the front's runs:</p>"
                         + embed_png(plots.tradeoff(runs, study.spec.objectives, front, iterations,
                                                    plot_file("tradeoff"), labels))
                         + _table(front[["run", *study.parameter_names, *[o.name for o in study.spec.objectives]]])))
    fits = tables.get("fit_history")
    if fits or "accuracy" in tables:
        html_ = ""
        if "accuracy" in tables and not tables["accuracy"].empty:
            shown, n_all = _accuracy_outputs(tables["accuracy"])
            more = (f" The {len(shown)} of {n_all} outputs fitted worst (lowest R²); every one is in accuracy.csv."
                    if len(shown) < n_all else "")
            html_ += ("<p>Final iteration's points: predicted by the final surfaces (o) and left out of the fit (x) "
                      f"against computed; hover a point for its run.{more}</p>"
                      + embed_png(plots.accuracy_scatter(tables["accuracy"][tables["accuracy"]["output"].isin(shown)],
                                                         plot_file("accuracy"), _response_units(study), labels)))
        if fits:
            html_ += "<p>R² and PRESS of every surface, per iteration.</p>" + embed_png(plots.fit_history(fits, plot_file("fit_history")))
        sections.append(("Metamodel accuracy", html_))
    ok_runs = runs[runs["status"] == "ok"] if not runs.empty else runs
    if not light and len(ok_runs) >= 3:
        columns = [c for c in [*names, *scalar_responses(study), "objective"] if c in ok_runs]
        sections.append(("Scatter matrix of parameters and responses",
                         "<p>Every successful run, coloured by its objective.</p>"
                         + embed_png(plots.scatter_matrix(ok_runs, columns, plot_file("scatter_matrix"),
                                                          labels))))
    if not light and tables.get("surface_map") is not None and len(ok_runs):
        sm = tables["surface_map"]
        sections.append(("Response surface over two parameters",
                         f"<p>The final metamodel's objective over {html.escape(sm['names'][0])} and "
                         f"{html.escape(sm['names'][1])}, the two it varies most along through the best run "
                         "(the others at the best run's values); hover a run for its parameters.</p>"
                         + embed_png(plots.surface_map(sm, ok_runs, plot_file("surface_map"), labels,
                                                       _parameter_units(study)))))
    if tables.get("curves"):
        sections.append(("Curves against the targets", "<p>Every successful run (grey), the best run (red), the "
                         "target (black), CORA's inner and outer corridors.</p>"
                         + embed_png(plots.curve_bundles(tables["curves"], _axis_labels(study), plot_file("curves")))))
    for method in ("pearson", "spearman"):
        if method in tables:
            R, P = tables[method]
            keep = _strongest_columns(R, HEATMAP_COLUMNS)
            more = (f"<p>The {len(keep)} of {R.shape[1]} columns with the largest |r|; every one is in "
                    f"correlation{'' if method == 'pearson' else '_' + method}.csv.</p>" if len(keep) < R.shape[1] else "")
            png = plots.correlation_heatmap(R[keep], P[keep], plot_file(f"correlation_{method}"),
                                            f"{method.title()} correlation")
            sections.append((f"{method.title()} correlation", more + embed_png(png)))
    if "anova" in tables and not tables["anova"].empty:
        sections.append(("ANOVA of the final linear surfaces",
                         embed_png(plots.anova_bars(tables["anova"], plot_file("anova"))) + _table(tables["anova"])))
    if "sensitivity" in tables and not tables["sensitivity"].empty:
        sections.append(("Global sensitivity (Sobol indices on the final metamodels)",
                         embed_png(plots.sensitivity_bars(tables["sensitivity"], plot_file("sensitivity")))
                         + _table(tables["sensitivity"])))
    sections += _monte_carlo_sections(tables, study, plot_file)
    if study.spec.strategy.type == "bayes":
        from .posterior import posterior_sections
        sections += posterior_sections(tables, study, plot_file, embed_png, lambda df: _table(df))
    check = tables.get("reliability_check")
    if check is not None and not check.empty:
        sections.append(("Reliability of the design", "<p>Each probabilistic constraint at the design (the last "
                         "verified optimum): its probability through the evaluator — importance sampling around the "
                         "final metamodel's FORM point, or plain Monte Carlo — with its interval, against the target; "
                         "β on the metamodel against the target β = Φ⁻¹(1 − target).</p>"
                         + _table(_rounded(check))))
    if "confidence" in tables:
        sections.append(("Confidence intervals of the identified parameters", _table(tables["confidence"])))
    if "profiles" in tables and not tables["profiles"].empty and not light and study.spec.strategy.type != "monte_carlo":
        sections.append(("Identifiability of the parameters", _identifiability_html(tables, summary, study, plot_file)))
    rating_cols = [c for c in runs.columns if c.startswith(("cora:", "iso18571:"))]
    best = summary.get("best")
    if rating_cols and best:
        row = runs[runs["run"] == best["run"]][rating_cols]
        sections.append(("Ratings of the best run (CORA, ISO/TS 18571)", _table(_rating_rows(row))))
    bad = runs[runs["status"] != "ok"] if not runs.empty else runs
    sections.append(("Failed runs", _table(bad[["run", "iteration", "role", "status", "message"]]) if len(bad) else "<p>none</p>"))
    sections.append(("Study as run", f"<pre>{html.escape(study.text)}</pre><p>{html.escape(_versions())}; the "
                     "log of every session, run and iteration: <a href='neckopt.log'>neckopt.log</a></p>"))
    partial = summary.get("state") != "finished"
    body = "".join(f"<section><h2>{html.escape(t)}</h2>{c}</section>" for t, c in sections)
    state = html.escape(str(summary.get("state", "unknown")))
    banner = (f"<p class='partial'>This study is not finished (state: {state}): the report is partial.</p>"
              if partial else "")
    head = ""
    if live is not None:
        running = summary.get("state") in (None, "running")
        head = f"<meta http-equiv='refresh' content='{int(live['refresh_s'])}'>" if running else ""
        banner = (f"<p class='live'>Live view of {html.escape(live['source'])} — state: {state}"
                  + (f", reloaded every {int(live['refresh_s'])} s" if running else "") + "; read-only.</p>")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'>{head}<title>{html.escape(study.spec.name)} — neckopt"
            f"</title><style>{_CSS}</style></head><body><h1>{html.escape(study.spec.name)}</h1>{banner}{body}"
            f"<script>{_SELF_CHECK}{_ZOOM}</script></body></html>")


_CSS = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}table{border-collapse:collapse;"
        "font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}img{max-width:100%}"
        ".partial{background:#fee;padding:.5em;border:1px solid #c00}.live{background:#eef6ff;padding:.5em;"
        "border:1px solid #37c}pre{background:#f6f6f6;padding:1em}"
        "div.card table{font-size:14px;margin:.4em 0}div.card th{text-align:left;background:#f3f3f3}"
        "div.scroll{overflow:auto;max-height:420px;border:1px solid #ddd}div.scroll td{white-space:nowrap}"
        "div.scroll td:last-child{white-space:normal;min-width:20em;text-align:left}"
        "img,div.svg svg{cursor:zoom-in}.zoomed{position:fixed;top:0;left:0;width:100vw!important;"
        "height:100vh!important;max-width:none!important;object-fit:contain;background:#fff;z-index:9;cursor:zoom-out}")


# a click on a plot shows it over the whole window (the curves' detail); another click returns
_ZOOM = ("document.addEventListener('click',function(e){var t=e.target.closest&&e.target.closest('img,div.svg svg');"
         "if(t)t.classList.toggle('zoomed');});")

# after load, the page records on <body> how many images decoded and how many resources it
# fetched (0: everything is embedded); a headless browser reads them back (tests/test_report.py)
_SELF_CHECK = ("window.addEventListener('load',function(){var im=document.images,ok=0;"
               "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)ok++;}"
               "document.body.setAttribute('data-images',ok+'/'+im.length);"
               "document.body.setAttribute('data-resources',performance.getEntriesByType('resource').length);"
               "document.body.setAttribute('data-sections',document.querySelectorAll('section').length);"
               "document.body.setAttribute('data-hover',document.querySelectorAll('svg title').length);});")


def _identifiability_html(tables, summary, study, plot_file) -> str:
    """The objective's profile along each parameter over every run, and, for curve calibration,
    which parameters the data determine (interval under 10 % of the range) and the weakest
    direction of the scaled Jacobian."""
    ident = tables.get("identifiability")
    intervals = None
    if "confidence" in tables and len(tables["confidence"]):
        ci = tables["confidence"]
        intervals = {r["parameter"]: (r["lower"], r["upper"]) for _, r in ci.iterrows()
                     if np.isfinite(float(r["lower"])) and np.isfinite(float(r["upper"]))}
    best = (summary.get("best") or {}).get("parameters")
    units = _parameter_units(study)
    html_ = ("<p>The lowest objective of the runs in each twentieth of a parameter's range: a flat profile is a "
             "parameter the objective does not pin down.</p>"
             + embed_png(plots.objective_profiles(tables["profiles"], best, intervals, plot_file("profiles"), units)))
    if ident is not None and len(ident):
        weak = ", ".join(f"{r['parameter']} {r['weakest_direction']:+.2f}" for _, r in ident.iterrows())
        undetermined = [r["parameter"] for _, r in ident.iterrows() if not r["determined"]]
        html_ += (f"<p>Determined by the data (95 % interval narrower than {DETERMINED_WIDTH * 100:g} % of the range): "
                  f"{'all' if not undetermined else 'all but ' + ', '.join(undetermined)}. Condition number of the "
                  f"range-scaled Jacobian {ident['condition_number'].iloc[0]:.3g}; its weakest direction: {weak}.</p>"
                  + _table(ident))
    return html_


def _best_until(runs: pd.DataFrame, k: int) -> float:
    """The lowest objective of the successful, feasible runs up to iteration ``k``."""
    if runs.empty or "objective" not in runs:
        return float("nan")
    ok = runs[(runs["status"] == "ok") & (runs["iteration"] <= k) & runs["violation"].map(feasible)]
    return float(ok["objective"].min()) if len(ok) else float("nan")


def _versions() -> str:
    import platform
    from importlib.metadata import PackageNotFoundError, version
    parts = [f"neckopt {__version__}", f"Python {platform.python_version()}"]
    for pkg in ("numpy", "scipy", "pandas", "scikit-learn", "optuna", "pyDOE3", "SALib", "numba"):
        try:
            parts.append(f"{pkg} {version(pkg)}")
        except PackageNotFoundError:
            pass
    return ", ".join(parts)


def _axis_labels(study) -> dict:
    """y-axis label per history response: the channel's unit and sign convention where the
    evaluator documents them (head-neck channels), else the response name."""
    labels = {}
    known = {}
    if any(c.evaluator.type == "headneck" for c in study.cases):
        from ..headneck.channels import HISTORIES
        known = HISTORIES
    for name, r in study.responses.items():
        if r.kind != "history":
            continue
        channel = getattr(r, "history", None) or name
        if r.unit:
            labels[name] = f"{name} ({r.unit})"
        elif channel in known:
            unit, desc = known[channel]
            sign = desc.rsplit("(", 1)[-1].rstrip(")") if desc.endswith(")") else ""
            labels[name] = f"{channel} ({unit})" + (f"; {sign}" if sign else "")
        else:
            labels[name] = f"{name} (response units)"
    return labels


def _parameter_units(study) -> dict:
    return {n: p.unit for n, p in study.spec.parameters.items()}


def _response_units(study) -> dict:
    return {n: r.unit for n, r in study.responses.items() if getattr(r, "unit", None)}


def _run_labels(runs: pd.DataFrame, names) -> dict:
    """Hover text per run id: ``run 12 (iteration 3): k = 1750, c = 27.5; objective 0.0126``."""
    out = {}
    for r in runs.to_dict("records"):
        params = ", ".join(f"{n} = {r[n]:.4g}" if isinstance(r[n], float) else f"{n} = {r[n]}" for n in names)
        obj = r.get("objective")
        tail = f"; objective {obj:.4g}" if isinstance(obj, float) and np.isfinite(obj) else ""
        out[int(r["run"])] = f"run {int(r['run'])} (iteration {int(r['iteration'])}): {params}{tail}"
    return out


def _rating_rows(row: pd.DataFrame) -> pd.DataFrame:
    """One line per rated history: its CORA and ISO/TS 18571 rating; the means last."""
    vals = row.iloc[0].to_dict()
    names = list(dict.fromkeys(c.split(":", 1)[1] for c in vals))
    return pd.DataFrame([{"response": n, "CORA": vals.get(f"cora:{n}"), "ISO/TS 18571": vals.get(f"iso18571:{n}")}
                         for n in names])


def embed_png(png) -> str:
    """An <img> with the PNG inlined (base64): the report needs no file beside it; a plot with
    hover text (``png.svg``) goes in as inline SVG instead."""
    if getattr(png, "svg", None):
        return f"<div class='svg'>{png.svg}</div>"
    data = base64.b64encode(Path(png).read_bytes()).decode()
    return f"<img alt='{html.escape(Path(png).stem)}' src='data:image/png;base64,{data}'>"


def _table(df: pd.DataFrame, scroll: bool = False) -> str:
    out = df.to_html(index=False, float_format=lambda v: f"{v:.4g}", na_rep="", border=0)
    return f"<div class='scroll'>{out}</div>" if scroll else out


#: panels of the accuracy plot, and columns of a correlation heatmap, at most (a study of nine
#: cases has hundreds of outputs; the CSVs keep them all)
ACCURACY_PANELS = 12
HEATMAP_COLUMNS = 30


def _strongest_columns(R: pd.DataFrame, n: int) -> list:
    """All columns of ``R`` when they are few, else the ``n`` with the largest |r| in any row, in order."""
    if R.shape[1] <= n:
        return list(R.columns)
    strength = R.abs().max(axis=0).fillna(-1.0)
    top = set(strength.sort_values(ascending=False).index[:n])
    return [c for c in R.columns if c in top]


def _accuracy_outputs(acc: pd.DataFrame) -> tuple[list, int]:
    """The outputs the accuracy plot shows: all when they are few, else the
    :data:`ACCURACY_PANELS` fitted worst (lowest R² of the fitted values), in table order."""
    names = list(dict.fromkeys(acc["output"]))
    if len(names) <= ACCURACY_PANELS:
        return names, len(names)

    def r2(g):
        c, p = g["computed"].to_numpy(float), g["predicted"].to_numpy(float)
        ss = float(np.sum((c - c.mean()) ** 2))
        return 1 - float(np.sum((c - p) ** 2)) / ss if ss > 0 else np.inf
    score = {name: r2(g) for name, g in acc.groupby("output", sort=False)}
    worst = set(sorted(names, key=lambda n: score[n])[:ACCURACY_PANELS])
    return [n for n in names if n in worst], len(names)


def _monte_carlo_sections(tables, study, plot_file) -> list:
    """The sections of a monte_carlo study: histograms and statistics, the probability of passing
    each bound (Monte Carlo, FORM, importance sampling), the stochastic contribution."""
    stats, hist = tables.get("monte_carlo_statistics"), tables.get("monte_carlo_histograms")
    if stats is None or stats.empty:
        return []
    st = study.spec.strategy
    where = ("the final metamodel" if st.mode == "metamodel" else "the runs") + f" ({int(stats['samples'].max())} samples)"
    prob = tables.get("monte_carlo_probabilities")
    bounds = [] if prob is None or prob.empty else list(zip(prob["response"], prob["threshold"], prob["side"]))
    out = [("Distributions of the responses (Monte Carlo)",
            f"<p>Samples of the declared distributions on {where}: mean (solid), 5 % and 95 % quantiles (dotted), "
            "constraint bounds (red).</p>"
            + embed_png(plots.response_histograms(hist, stats, bounds, plot_file("histograms"), _response_units(study)))
            + _table(_rounded(stats)))]
    corr = tables.get("monte_carlo_correlation")
    names = list(study.spec.parameters)
    if corr is not None and not corr.empty and set(names) <= set(corr.index):
        R = corr.loc[names, [c for c in corr.columns if c not in names]]
        if R.shape[1]:
            out.append(("Correlation of the samples", "<p>Pearson correlation of each variable with each response "
                        f"over the samples ({where}).</p>"
                        + embed_png(plots.correlation_heatmap(R, R * np.nan, plot_file("monte_carlo_correlation"),
                                                              "Correlation of the samples"))))
    if prob is not None and not prob.empty:
        out.append(("Probability of passing the bounds", "<p>P(response beyond its bound): Monte Carlo with its exact "
                    f"{study.spec.analysis.confidence:.0%} interval; FORM's reliability index β, Φ(−β) and design "
                    "point; importance sampling around that point with its interval.</p>" + _probability_table(prob)))
    contrib = tables.get("monte_carlo_contribution")
    if contrib is not None and not contrib.empty:
        out.append(("Stochastic contribution", "<p>Each variable's share of each response's variance under the "
                    "declared distributions (first-order Sobol index S1; ST: with its interactions), on "
                    + ("the final metamodel" if st.mode == "metamodel" else "a surface fitted to the runs") + ".</p>"
                    + embed_png(plots.contribution_bars(contrib, plot_file("contribution")))
                    + _table(_rounded(contrib))))
    return out


def _rounded(df: pd.DataFrame) -> pd.DataFrame:
    """Every float of ``df`` to 4 significant digits (text), the rest as it is."""
    return df.map(lambda v: significant(v) if isinstance(v, float) else v)


def _probability_table(prob: pd.DataFrame) -> str:
    def p_ci(p, lo, hi):
        return "" if pd.isna(p) else f"{significant(p, 3)} [{significant(lo, 3)}, {significant(hi, 3)}]"
    rows = []
    for r in prob.to_dict("records"):
        point = {k[len("design_point_"):]: v for k, v in r.items() if k.startswith("design_point_")}
        rows.append({"constraint": r["constraint"], "event": f"{r['response']} {'>' if r['side'] == 'upper' else '<'} "
                     f"{significant(r['threshold'])}",
                     "Monte Carlo": p_ci(r["mc_probability"], r["mc_ci_low"], r["mc_ci_high"]),
                     "β (FORM)": significant(r.get("beta"), 4, missing=""),
                     "Φ(−β)": significant(r.get("form_probability"), 3, missing=""),
                     "importance sampling": p_ci(r.get("is_probability"), r.get("is_ci_low"), r.get("is_ci_high")),
                     "design point": ", ".join(f"{k} {significant(v)}" for k, v in point.items() if not pd.isna(v)),
                     "note": r.get("error", "") if isinstance(r.get("error"), str) else ""})
    return _table(pd.DataFrame(rows))


def _iterations_table(its: pd.DataFrame, names) -> str:
    """One row per iteration: each parameter's optimum with its region as [lower, upper], the
    predicted and computed objectives, the changes, the runs and the note; 4 significant digits,
    scrolling inside its own box."""
    def g(v):
        return significant(v, missing="")
    rows = []
    for r in its.to_dict("records"):
        row = {"iteration": r["iteration"]}
        for n in names:
            row[n] = g(r.get(n))
            if f"lower_{n}" in r:
                row[f"{n} region"] = f"[{g(r[f'lower_{n}'])}, {g(r[f'upper_{n}'])}]"
        for key, label in (("predicted_objective", "predicted"), ("computed_objective", "computed"),
                           ("design_change", "design change"), ("objective_change", "objective change")):
            if key in r:
                row[label] = g(r[key])
        for key, label in (("verify_run", "verify run"), ("n_points", "points"), ("n_failed", "failed")):
            if key in r and not pd.isna(r[key]):
                row[label] = int(r[key])
        row["note"] = r.get("note") if isinstance(r.get("note"), str) else ""
        rows.append(row)
    return _table(pd.DataFrame(rows), scroll=True)


__all__ = ["write_report", "embed_png"]
