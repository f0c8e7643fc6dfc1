"""The HTML report: a single self-contained ``report.html`` (plotly.js and the images embedded,
nothing fetched) and ``plots/`` (PNG, and PDF/SVG, for papers)."""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .. import __version__
from ..fileio import write_atomic
from ..labels import MATPLOTLIB_LOCK, drawable
from ..objectives import feasible
from ..objectives.least_squares import DETERMINED_WIDTH
from ..results import scalar_responses, without_copies_of_objectives
from . import interactive, plots
from .card import interval_digits, significant, study_card


def write_report(
    folder, study, tables: dict, summary: dict, iterations: pd.DataFrame, runs: pd.DataFrame, light: bool = False
) -> Path:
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


@dataclass
class Page:
    """What the section functions draw from: the study, its tables and runs, where a plot's
    files go, and whether the page is the interactive full report (plotly) or the light one."""

    plot_file: object
    study: object
    tables: dict
    summary: dict
    iterations: pd.DataFrame
    runs: pd.DataFrame
    light: bool = False
    live: dict | None = None
    labels: dict = field(default_factory=dict)
    plotted: list = field(default_factory=list)  # the interactive plots' names, in order

    @property
    def interactive(self) -> bool:
        """The full report (not the light one, not the live view): its plots are plotly's."""
        return not self.light and self.live is None

    @property
    def names(self) -> list:
        return list(self.study.spec.parameters)

    @property
    def ok_runs(self) -> pd.DataFrame:
        return self.runs[self.runs["status"] == "ok"] if not self.runs.empty else self.runs

    def plot(self, png, name: str, figure) -> str:
        """The plot in the page: ``figure()`` (a plotly figure) in the full report, else the PNG
        (``png``, saved to ``plots/`` either way)."""
        if not self.interactive:
            return embed_png(png)
        self.plotted.append(name)
        return interactive.div(figure(), name)

    def done_iterations(self) -> pd.DataFrame:
        its = self.iterations
        if its.empty or "predicted_objective" not in its:
            return its.iloc[0:0]
        done = its.dropna(subset=["predicted_objective"]).copy()
        done["best_objective"] = [_best_until(self.runs, k) for k in done["iteration"]]
        return done


def render(plot_file, study, tables, summary, iterations, runs, light=False, live: dict | None = None) -> str:
    """The report page as HTML text: the sections of :data:`SECTIONS`, in order, under a table
    of contents.  ``live``: the live view's page (``neckopt serve``):
    ``{"refresh_s": s, "source": text, "progress": text}`` adds the latest runs and the progress
    line and reloads itself every ``refresh_s`` seconds (no request but the page; with
    ``tables["curves"]``, the best run's, plotly.js embedded to draw them)."""
    with MATPLOTLIB_LOCK:  # one page drawn at a time in this process (the live view's thread too)
        return _render(plot_file, study, tables, summary, iterations, runs, light, live)


def _render(plot_file, study, tables, summary, iterations, runs, light, live) -> str:
    page = Page(plot_file, study, tables, summary, iterations, runs, light, live)
    page.labels = _run_labels(runs, page.names, study) if not runs.empty else {}
    sections = [s for section in SECTIONS for s in section(page)]
    partial = summary.get("state") != "finished"
    anchors = [_anchor(t) for t, _ in sections]
    toc = (
        "<nav class='toc'><b>Contents</b><ol>"
        + "".join(f"<li><a href='#{a}'>{html.escape(t)}</a></li>" for a, (t, _) in zip(anchors, sections))
        + "</ol></nav>"
    )
    body = toc + "".join(
        f"<section id='{a}'><h2>{html.escape(t)}</h2>{c}</section>" for a, (t, c) in zip(anchors, sections)
    )
    state = html.escape(str(summary.get("state", "unknown")))
    banner = (
        f"<p class='partial'>This study is not finished (state: {state}): the report is partial.</p>" if partial else ""
    )
    head = ""
    if live is not None:
        # reloaded until the full report is there, which the live view then serves instead
        head = f"<meta http-equiv='refresh' content='{int(live['refresh_s'])}'>"
        progress = live.get("progress")
        progress = f"<br><b class='progress'>{html.escape(progress)}</b>" if progress else ""
        banner = (
            f"<p class='live'>Live view of {html.escape(live['source'])} — state: {state}, reloaded "
            f"every {int(live['refresh_s'])} s until the full report is drawn; read-only."
            f"{progress}</p>"
        )
    if live is None:
        head += f"<meta name='neckopt-fingerprint' content='{fingerprint(study, summary, iterations, runs)}'>"
    if page.interactive or page.plotted:  # plotly.js once, then what draws the plots (live: the curves)
        head += f"<script>{interactive.plotly_js()}</script><script>{interactive.SCRIPT}</script>"
    if page.interactive:  # where a clicked run is named
        body += "<div id='selected-run'></div>"
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'>{head}<title>{html.escape(study.spec.name)} — neckopt"
        f"</title><style>{_CSS}</style></head><body><h1>{html.escape(study.spec.name)}</h1>{banner}{body}"
        f"<script>{_SELF_CHECK}{_ZOOM}</script></body></html>"
    )


def _anchor(title: str) -> str:
    """A section's id from its title: ``Curves against the targets`` → ``curves-against-the-targets``."""
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") or "section"


def _summary(page):
    t = page.tables
    return [
        (
            "Summary",
            study_card(page.study, page.summary, t.get("confidence"), page.runs, t.get("monte_carlo_statistics")),
        )
    ]


def _latest_runs(page):
    if page.live is None or page.runs.empty:
        return []
    cols = [
        c
        for c in ["run", "iteration", "role", "status", *page.names, "objective", "wall_time", "message"]
        if c in page.runs
    ]
    return [("Latest runs", _table(page.runs[cols].tail(25).iloc[::-1], scroll=True))]


def _history(page):
    done = page.done_iterations()
    if done.empty:
        return []
    out = [
        (
            "Optimisation history",
            page.plot(
                plots.optimisation_history(done, page.plot_file("history")),
                "history",
                lambda: interactive.history(done),
            ),
        )
    ]
    if not page.light:  # one panel per parameter: the costly one
        units = _parameter_units(page.study)
        png = plots.parameter_trajectories(done, page.names, page.plot_file("parameters"), units)
        out.append(
            (
                "Parameters and region of interest",
                page.plot(png, "parameters", lambda: interactive.parameters(done, page.names, units)),
            )
        )
    return out


def _iterations(page):
    if page.iterations.empty or "predicted_objective" not in page.iterations:
        return []
    return [("Iterations", _iterations_table(page.iterations, page.names))]


def _tradeoff(page):
    study, runs = page.study, page.runs
    if not study.spec.multi_objective or runs.empty:
        return []
    from ..results import pareto_runs

    front = pareto_runs(runs, study.spec)
    objectives = study.spec.objectives
    png = plots.tradeoff(
        runs, objectives, front, page.iterations, page.plot_file("tradeoff"), page.labels, _knee_run(page.summary)
    )
    if page.interactive:
        figs = interactive.tradeoff(runs, objectives, front, page.iterations, page.labels, _knee_run(page.summary))
        drawn = "".join(page.plot(png, f"tradeoff{'' if i == 0 else i + 1}", lambda f=f: f) for i, f in enumerate(figs))
    else:
        drawn = embed_png(png)
    return [
        (
            "Trade-off: the Pareto front",
            "<p>Every successful run by its iteration, the computed "
            "Pareto front (red), the front's hypervolume per iteration; the front's runs:</p>"
            + drawn
            + _table(front[["run", *study.parameter_names, *[o.name for o in objectives]]]),
        )
    ]


def _accuracy(page):
    tables, study = page.tables, page.study
    fits = tables.get("fit_history")
    if not fits and "accuracy" not in tables:
        return []
    html_ = ""
    if "accuracy" in tables and not tables["accuracy"].empty:
        acc = tables["accuracy"]
        if study.spec.multi_objective:  # a term that is one response alone: its panel once
            acc = _without_repeated_outputs(acc)
        shown, n_all = _accuracy_outputs(acc)
        more = (
            f" The {len(shown)} of {n_all} outputs fitted worst (lowest R²); every one is in accuracy.csv."
            if len(shown) < n_all
            else ""
        )
        acc = acc[acc["output"].isin(shown)]
        units = _response_units(study)
        html_ += (
            "<p>Final iteration's points: predicted by the final surfaces (o) and left out of the fit (x) "
            f"against computed; hover a point for its run.{more}</p>"
            + page.plot(
                plots.accuracy_scatter(acc, page.plot_file("accuracy"), units, page.labels),
                "accuracy",
                lambda: interactive.accuracy(acc, shown, units, page.labels),
            )
        )
    if fits:
        html_ += "<p>R² and PRESS of every surface, per iteration.</p>" + page.plot(
            plots.fit_history(fits, page.plot_file("fit_history")), "fit_history", lambda: interactive.fit_history(fits)
        )
    return [("Metamodel accuracy", html_)]


def _objective_columns(page) -> list:
    spec = page.study.spec
    return [o.name for o in spec.objectives] if spec.multi_objective else ["objective"]


def _front(page):
    """The Pareto front's run ids (several objectives), else ``None``."""
    if not page.study.spec.multi_objective:
        return None
    return set((page.summary.get("pareto") or {}).get("runs") or [])


def _scatter_matrix(page):
    ok = page.ok_runs
    if page.light or len(ok) < 3:
        return []
    study, names = page.study, page.names
    if study.spec.multi_objective:
        responses = [c for c in scalar_responses(study) if c in ok]
        columns = [*names, *_objective_columns(page), *without_copies_of_objectives(ok, study.spec, responses)]
        words = "<p>Every successful run: the Pareto front's red, the runs it dominates grey.</p>"
    else:
        columns = [c for c in [*names, *scalar_responses(study), "objective"] if c in ok]
        words = "<p>Every successful run, coloured by its objective.</p>"
    front = _front(page)
    units = {**_parameter_units(study), **_response_units(study)}
    png = plots.scatter_matrix(ok, columns, page.plot_file("scatter_matrix"), page.labels, front=front)
    shown = columns[:8]
    return [
        (
            "Scatter matrix of parameters and responses",
            words
            + page.plot(
                png, "scatter_matrix", lambda: interactive.scatter_matrix(ok, shown, page.labels, units, front)
            ),
        )
    ]


def _runs_and_objectives(page):
    """``(successful runs, objective columns)`` for the interactive run plots, or ``None``
    (the light page, fewer than 3 runs, no objective column)."""
    ok = page.ok_runs
    if not page.interactive or len(ok) < 3:
        return None
    objectives = [c for c in _objective_columns(page) if c in ok]
    return (ok, objectives) if objectives else None


def _parallel_coordinates(page):
    found = _runs_and_objectives(page)
    if found is None:
        return []
    ok, objectives = found
    fig = interactive.parallel_coordinates(ok, page.names, objectives, _parameter_units(page.study), _front(page))
    colour = "the Pareto front red" if page.study.spec.multi_objective else "coloured by the objective"
    page.plotted.append("parallel_coordinates")
    return [
        (
            "Parallel coordinates",
            f"<p>Every successful run a line through its parameters and "
            f"objective{'s' if len(objectives) > 1 else ''}, {colour}; drag along an axis to keep the runs in "
            "a range, drag an axis' title to reorder.</p>" + interactive.div(fig, "parallel_coordinates"),
        )
    ]


def _slices(page):
    found = _runs_and_objectives(page)
    if found is None:
        return []
    ok, objectives = found
    page.plotted.append("slices")
    fig = interactive.slices(ok, page.names, objectives, page.labels, _parameter_units(page.study))
    return [
        (
            "Objective against each parameter",
            "<p>Every successful run, coloured by its iteration (the "
            "slice plot); click a run to see its curves.</p>" + interactive.div(fig, "slices"),
        )
    ]


def _surface(page):
    sm, ok = page.tables.get("surface_map"), page.ok_runs
    if page.light or sm is None or not len(ok):
        return []
    units = _parameter_units(page.study)
    png = plots.surface_map(sm, ok, page.plot_file("surface_map"), page.labels, units)
    return [
        (
            "Response surface over two parameters",
            f"<p>The final metamodel's objective over {html.escape(sm['names'][0])} and "
            f"{html.escape(sm['names'][1])}, the two it varies most along through the best run "
            "(the others at the best run's values); hover a run for its parameters.</p>"
            + page.plot(png, "surface_map", lambda: interactive.surface(sm, ok, page.labels, units)),
        )
    ]


def _curves(page):
    bundles = page.tables.get("curves")
    if not bundles:
        return []
    labels = _axis_labels(page.study)
    best = (page.summary.get("best") or {}).get("run")
    if page.live is not None:  # the best run's curves alone (read for it), drawn by plotly, no PNG
        page.plotted.append("curves")
        return [
            (
                "Curves against the targets",
                "<p>The best run so far (red) against the target (black) "
                "and CORA's inner and outer corridors; hover a curve for its values. The other runs' curves "
                "come with the full report.</p>"
                + interactive.div(interactive.curves(bundles, labels, best, others=False), "curves"),
            )
        ]
    png = plots.curve_bundles(bundles, labels, page.plot_file("curves"))
    if not page.interactive:
        return [
            (
                "Curves against the targets",
                "<p>Every successful run (grey), the best run (red), the "
                "target (black), CORA's inner and outer corridors.</p>" + embed_png(png),
            )
        ]
    ok = page.ok_runs
    order = [int(r) for r in ok.sort_values("objective")["run"]] if "objective" in ok else _ids(ok)
    text, kept, total = interactive.curves_json(bundles, order)
    cap = (
        f"the curves of the best {kept} of the {total} successful runs are embedded in this page (at most "
        f"{interactive.CURVE_RUNS}, for its size)"
        if kept < total
        else f"the curves of all {total} successful runs are embedded in this page"
    )
    return [
        (
            "Curves against the targets",
            "<p>The target (black), CORA's inner and outer corridors, the best "
            "run (red) and the embedded runs (grey). Click a run — here, in any plot or in the runs table — to "
            f"draw its curves in blue; {cap}.</p>"
            + f"<script type='application/json' id='neckopt-curves'>{text}</script>"  # before the plot: read by it
            + page.plot(png, "curves", lambda: interactive.curves(bundles, labels, best)),
        )
    ]


def _runs_table(page):
    if not page.interactive or page.runs.empty:
        return []
    study, runs = page.study, page.runs
    units = {**_parameter_units(study), **_response_units(study)}
    objectives = _objective_columns(page)
    responses = [c for c in scalar_responses(study) if c in runs and c not in objectives]
    if study.spec.multi_objective:  # a response that is one objective alone: once
        responses = without_copies_of_objectives(runs, study.spec, responses)
    cols = [
        c
        for c in ["run", "iteration", "role", "status", *page.names, *objectives, *responses, "wall_time", "message"]
        if c in runs
    ]
    head = "".join(f"<th title='click to sort'>{html.escape(_unit_label(c, units))}</th>" for c in cols)
    rows = []
    for r in runs[cols].to_dict("records"):
        cells = []
        for c in cols:
            v = r[c]
            if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
                num = float(v)
                shown = (
                    ""
                    if not np.isfinite(num)
                    else (str(int(num)) if c in ("run", "iteration") else significant(num, 4))
                )
                cells.append(f"<td data-v='{num!r}'>{shown}</td>" if np.isfinite(num) else "<td data-v=''></td>")
            else:
                cells.append(
                    f"<td>{html.escape('' if v is None or (isinstance(v, float) and pd.isna(v)) else str(v))}</td>"
                )
        rows.append(f"<tr data-run='{int(r['run'])}'>{''.join(cells)}</tr>")
    box = (
        "<input type='search' class='filter' placeholder='filter: any text of a row (a run, a status, …)' "
        "data-table='runs-table' oninput='neckoptFilter(this)'> "
        f"<span id='runs-table-count'>{len(rows)} shown</span>"
    )
    return [
        (
            "Runs",
            f"<p>Every run of the study ({len(rows)}): click a column's header to sort by it, type in "
            "the box to keep the rows that contain the text, click a row to draw that run's curves against the "
            "targets.</p>"
            + box
            + "<div class='scroll runs'><table class='runs' id='runs-table'><thead><tr>"
            + head
            + "</tr></thead><tbody>"
            + "".join(rows)
            + "</tbody></table></div>",
        )
    ]


def _unit_label(name, units):
    if name == "wall_time":
        return "wall_time (s)"
    return f"{name} ({units[name]})" if units.get(name) else name


def _correlations(page):
    out = []
    for method in ("pearson", "spearman"):
        if method in page.tables:
            R, P = page.tables[method]
            keep = _strongest_columns(R, HEATMAP_COLUMNS)
            more = (
                f"<p>The {len(keep)} of {R.shape[1]} columns with the largest |r|; every one is in "
                f"correlation{'' if method == 'pearson' else '_' + method}.csv.</p>"
                if len(keep) < R.shape[1]
                else ""
            )
            png = plots.correlation_heatmap(
                R[keep], P[keep], page.plot_file(f"correlation_{method}"), f"{method.title()} correlation"
            )
            out.append((f"{method.title()} correlation", more + embed_png(png)))  # the thesis' figure
    return out


def _anova(page):
    t = page.tables.get("anova")
    if t is None or t.empty:
        return []
    return [
        (
            "ANOVA of the final linear surfaces",
            page.plot(plots.anova_bars(t, page.plot_file("anova")), "anova", lambda: interactive.anova(t)) + _table(t),
        )
    ]


def _sensitivity(page):
    t = page.tables.get("sensitivity")
    if t is None or t.empty:
        return []
    return [
        (
            "Global sensitivity (Sobol indices on the final metamodels)",
            page.plot(
                plots.sensitivity_bars(t, page.plot_file("sensitivity")),
                "sensitivity",
                lambda: interactive.sensitivity(t),
            )
            + _table(t),
        )
    ]


def _reliability(page):
    check = page.tables.get("reliability_check")
    if check is None or check.empty:
        return []
    return [
        (
            "Reliability of the design",
            "<p>Each probabilistic constraint at the design (the last "
            "verified optimum): its probability through the evaluator — importance sampling around the "
            "final metamodel's FORM point, or plain Monte Carlo — with its interval, against the target; "
            "β on the metamodel against the target β = Φ⁻¹(1 − target).</p>" + _table(_rounded(check)),
        )
    ]


def _posterior(page):
    """The Bayesian calibration's posterior (strategy ``bayes``): pair plot, summary, bands."""
    if page.study.spec.strategy.type != "bayes":
        return []
    from .posterior import posterior_sections

    return posterior_sections(page.tables, page.study, page.plot_file, embed_png, _table)


def _confidence(page):
    if "confidence" not in page.tables:
        return []
    return [("Confidence intervals of the identified parameters", _confidence_table(page.tables["confidence"]))]


def _identifiability(page):
    t = page.tables
    if "profiles" not in t or t["profiles"].empty or page.light or page.study.spec.strategy.type == "monte_carlo":
        return []
    return [("Identifiability of the parameters", _identifiability_html(page))]


def _ratings(page):
    runs, best = page.runs, page.summary.get("best")
    rating_cols = [c for c in runs.columns if c.startswith(("cora:", "iso18571:"))]
    if not rating_cols or not best:
        return []
    row = runs[runs["run"] == best["run"]][rating_cols]
    return [("Ratings of the best run (CORA, ISO/TS 18571)", _table(_rating_rows(row)))]


def _failed(page):
    runs = page.runs
    bad = runs[runs["status"] != "ok"] if not runs.empty else runs
    return [
        ("Failed runs", _table(bad[["run", "iteration", "role", "status", "message"]]) if len(bad) else "<p>none</p>")
    ]


def _study_as_run(page):
    return [
        (
            "Study as run",
            f"<pre>{html.escape(page.study.text)}</pre><p>{html.escape(_versions())}; the "
            "log of every session, run and iteration: <a href='neckopt.log'>neckopt.log</a></p>",
        )
    ]


def _knee_run(summary: dict):
    return ((summary.get("pareto") or {}).get("knee") or {}).get("run")


def fingerprint(study, summary: dict, iterations: pd.DataFrame, runs: pd.DataFrame) -> str:
    """What a report was drawn from, as a hash: the study text, its runs and iterations, its
    state and neckopt's version (the same → the report is current)."""
    import hashlib

    h = hashlib.sha256()
    for part in (
        __version__,
        study.text,
        str(summary.get("state")),
        runs.to_csv(index=False),
        iterations.to_csv(index=False),
    ):
        h.update(part.encode("utf-8") + b"\0")
    return h.hexdigest()[:32]


def is_current(folder) -> bool:
    """Whether ``folder/report.html`` is the full report of what the folder's store holds now
    (drawn from the same runs, iterations and state by this version of neckopt)."""
    from ..results import iterations_frame, study_runs, summary as summary_of
    from ..store import Store
    from ..study import load_study

    folder = Path(folder)
    try:
        text = (folder / "report.html").read_text(encoding="utf-8", errors="replace")
    except OSError:
        return False
    stamp = re.search(r"<meta name='neckopt-fingerprint' content='(\w+)'>", text)
    if stamp is None or "class='partial'" in text:
        return False
    study = load_study(folder / "study.yaml", check_evaluator=False)
    store = Store(folder, readonly=True)
    try:
        runs, its = study_runs(store, study), iterations_frame(store)
        summ = summary_of(store, runs, its, list(study.spec.parameters), study.spec.seed)
    finally:
        store.db.close()
    return stamp.group(1) == fingerprint(study, summ, its, runs)


_CSS = (
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}table{border-collapse:collapse;"
    "font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}img{max-width:100%}"
    ".partial,.warning{background:#fee;padding:.5em;border:1px solid #c00}"
    ".live{background:#eef6ff;padding:.5em;"
    "border:1px solid #37c}pre{background:#f6f6f6;padding:1em}"
    "div.card table{font-size:14px;margin:.4em 0}div.card th{text-align:left;background:#f3f3f3}"
    "div.scroll{overflow:auto;max-height:420px;border:1px solid #ddd}div.scroll td{white-space:nowrap}"
    "div.scroll td:last-child{white-space:normal;min-width:20em;text-align:left}"
    "div.wide{overflow-x:auto;border:1px solid #ddd}div.wide td{white-space:nowrap}"
    "div.wide td:nth-child(2),details td:last-child{white-space:normal;min-width:22em;text-align:left}"
    "details{margin:.5em 0}summary{cursor:pointer;color:#246}"
    "img,div.svg svg{cursor:zoom-in}.zoomed{position:fixed;top:0;left:0;width:100vw!important;"
    "height:100vh!important;max-width:none!important;object-fit:contain;background:#fff;z-index:9;cursor:zoom-out}"
    "nav.toc{background:#f6f8fa;border:1px solid #ddd;padding:.4em 1em;font-size:14px;columns:2}"
    "nav.toc ol{margin:.3em 0}div.plotly{width:100%}input.filter{width:28em;margin:.3em 0}"
    "table.runs th{cursor:pointer;position:sticky;top:0;background:#f3f3f3}table.runs tr[data-run]{cursor:pointer}"
    "table.runs tr:hover{background:#eef}table.runs tr.selected{background:#cde}"
    "table.runs th[data-order=asc]:after{content:' ▲'}table.runs th[data-order=desc]:after{content:' ▼'}"
    "div.scroll.runs td:last-child{min-width:10em}"
    "#selected-run{display:none;position:fixed;bottom:1em;right:1em;background:#fff;border:2px solid #1f5fd6;"
    "padding:.4em .8em;font-size:13px;max-width:30em;z-index:5}"
)


# a click on a plot shows it over the whole window (the curves' detail); another click returns
_ZOOM = (
    "document.addEventListener('click',function(e){var t=e.target.closest&&e.target.closest('img,div.svg svg');"
    "if(t)t.classList.toggle('zoomed');});"
)

# after load, the page records on <body> how many images decoded and how many resources it
# fetched (0: everything is embedded); a headless browser reads them back (tests/test_report.py)
_SELF_CHECK = (
    "window.addEventListener('load',function(){var im=document.images,ok=0;"
    "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)ok++;}"
    "var b=document.body;b.setAttribute('data-images',ok+'/'+im.length);"
    "b.setAttribute('data-sections',document.querySelectorAll('section').length);"
    "b.setAttribute('data-hover',document.querySelectorAll('svg title').length);"
    "Promise.all(window.neckoptPlots||[]).then(function(gds){var bare=[],bad=[];"
    "gds.forEach(function(gd){if(!gd||!gd.data){bad.push(gd&&gd.error||'?');return;}"
    "gd.data.forEach(function(t,k){if(t.type==='parcoords'||t.hoverinfo==='skip')return;"
    "if(!t.hovertemplate&&!t.text)bare.push(gd.id+':'+k);});});"
    "var ids=Array.prototype.map.call(document.querySelectorAll('.js-plotly-plot'),"
    "function(g){return g.id;});"
    "b.setAttribute('data-plots',ids.length);b.setAttribute('data-plotids',ids.join(' '));"
    "b.setAttribute('data-unhovered',bare.join(' '));b.setAttribute('data-ploterrors',bad.join(' | '));"
    "b.setAttribute('data-resources',performance.getEntriesByType('resource').length);"
    "b.setAttribute('data-height',document.documentElement.scrollHeight);"
    "b.setAttribute('data-done','1');});});"
)


def _identifiability_html(page) -> str:
    """The objective's profile along each parameter over every run, and, for curve calibration,
    which parameters the data determine (interval under 10 % of the range) and the weakest
    direction of the scaled Jacobian."""
    tables, summary, study = page.tables, page.summary, page.study
    ident = tables.get("identifiability")
    intervals = None
    if "confidence" in tables and len(tables["confidence"]):
        ci = tables["confidence"]
        intervals = {
            r["parameter"]: (r["lower"], r["upper"])
            for _, r in ci.iterrows()
            if np.isfinite(float(r["lower"])) and np.isfinite(float(r["upper"]))
        }
    best = (summary.get("best") or {}).get("parameters")
    units = _parameter_units(study)
    html_ = (
        "<p>The lowest objective of the runs in each twentieth of a parameter's range: a flat profile is a "
        "parameter the objective does not pin down.</p>"
        + page.plot(
            plots.objective_profiles(tables["profiles"], best, intervals, page.plot_file("profiles"), units),
            "profiles",
            lambda: interactive.profiles(tables["profiles"], best, intervals, units),
        )
    )
    if ident is not None and len(ident):
        weak = ", ".join(f"{r['parameter']} {r['weakest_direction']:+.2f}" for _, r in ident.iterrows())
        undetermined = [r["parameter"] for _, r in ident.iterrows() if not r["determined"]]
        html_ += (
            f"<p>Determined by the data (95 % interval narrower than {DETERMINED_WIDTH * 100:g} % of the range): "
            f"{'all' if not undetermined else 'all but ' + ', '.join(undetermined)}. Condition number of the "
            f"range-scaled Jacobian {ident['condition_number'].iloc[0]:.3g}; its weakest direction: {weak}.</p>"
            + _table(ident)
        )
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
    for pkg in ("numpy", "scipy", "pandas", "scikit-learn", "optuna", "pyDOE3", "SALib", "numba", "plotly"):
        try:
            parts.append(f"{pkg} {version(pkg)}")
        except PackageNotFoundError:
            pass
    return ", ".join(parts)


def response_units(study) -> dict:
    """The unit of every response that has one: its ``unit:``, else the evaluator's for the
    channel or scalar it reads (head-neck), else — for a max, min, value at a time or final
    value of a history — that history's."""
    from_evaluator = {}
    if any(c.evaluator.type == "headneck" for c in study.cases):
        from ..headneck.channels import HISTORIES, SCALARS

        from_evaluator = {k: u for k, (u, _) in {**HISTORIES, **SCALARS}.items()}
    out = {}
    for case in study.cases:
        for name, r in case.responses.items():
            read = r.history or r.scalar
            unit = r.unit or (from_evaluator.get(read) if case.evaluator.type == "headneck" else None)
            if unit:
                out[case.qualify(name)] = unit
    for case in study.cases:  # derived ones, once their sources are known
        for name, r in case.responses.items():
            q = case.qualify(name)
            if q not in out and r.from_ is not None and r.op in ("max", "min", "at", "final"):
                source = out.get(case.qualify(r.from_))
                if source:
                    out[q] = source
    return out


def _axis_labels(study) -> dict:
    """y-axis label per history response: the channel's unit and sign convention where the
    evaluator documents them (head-neck channels), else the response name with its unit."""
    labels = {}
    known = {}
    if any(c.evaluator.type == "headneck" for c in study.cases):
        from ..headneck.channels import HISTORIES

        known = HISTORIES
    units = response_units(study)
    kinds = study.response_kinds
    for name, r in study.responses.items():
        if kinds[name] != "history":
            continue
        channel = getattr(r, "history", None) or name
        if r.unit:
            labels[name] = f"{name} ({r.unit})"
        elif channel in known:
            unit, desc = known[channel]
            sign = desc.rsplit("(", 1)[-1].rstrip(")") if desc.endswith(")") else ""
            labels[name] = f"{channel} ({unit})" + (f"; {sign}" if sign else "")
        else:
            labels[name] = f"{name} ({units[name]})" if units.get(name) else name
    return {n: drawable(label) for n, label in labels.items()}


def _parameter_units(study) -> dict:
    """Per parameter its unit as a label can show it (bad mathtext as plain text)."""
    return {n: p.unit and drawable(p.unit) for n, p in study.spec.parameters.items()}


def _response_units(study) -> dict:
    return {n: drawable(u) for n, u in response_units(study).items() if u}


def _run_labels(runs: pd.DataFrame, names, study=None) -> dict:
    """Hover text per run id: ``run 12 (iteration 3): k = 1750 1/s², c = 27.5 1/s; objective 0.0126``."""
    units = _parameter_units(study) if study is not None else {}
    out = {}
    for r in runs.to_dict("records"):
        params = ", ".join(
            (f"{n} = {r[n]:.4g}" if isinstance(r[n], float) else f"{n} = {r[n]}")
            + (f" {units[n]}" if units.get(n) else "")
            for n in names
        )
        obj = r.get("objective")
        tail = f"; objective {obj:.4g}" if isinstance(obj, float) and np.isfinite(obj) else ""
        out[int(r["run"])] = f"run {int(r['run'])} (iteration {int(r['iteration'])}): {params}{tail}"
    return out


def _rating_rows(row: pd.DataFrame) -> pd.DataFrame:
    """One line per rated history: its CORA and ISO/TS 18571 rating; the means last."""
    vals = row.iloc[0].to_dict()
    names = list(dict.fromkeys(c.split(":", 1)[1] for c in vals))
    return pd.DataFrame(
        [{"response": n, "CORA": vals.get(f"cora:{n}"), "ISO/TS 18571": vals.get(f"iso18571:{n}")} for n in names]
    )


def embed_png(png) -> str:
    """An <img> with the PNG inlined (base64): the report needs no file beside it; a plot with
    hover text (``png.svg``) goes in as inline SVG instead."""
    if getattr(png, "svg", None):
        return f"<div class='svg'>{png.svg}</div>"
    data = base64.b64encode(Path(png).read_bytes()).decode()
    return f"<img alt='{html.escape(Path(png).stem)}' src='data:image/png;base64,{data}'>"


def _ids(runs: pd.DataFrame) -> list:
    return [int(r) for r in runs["run"]]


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


def _without_repeated_outputs(acc: pd.DataFrame) -> pd.DataFrame:
    """The accuracy table without an output whose computed values repeat an earlier one's."""
    seen, keep = [], []
    for name, g in acc.groupby("output", sort=False):
        c = g.sort_values("run")[["run", "computed"]].to_numpy(float)
        if not any(c.shape == s.shape and np.array_equal(c, s, equal_nan=True) for s in seen):
            keep.append(name)
            seen.append(c)
    return acc[acc["output"].isin(keep)]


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


def _monte_carlo_sections(page) -> list:
    """The sections of a monte_carlo study: histograms and statistics, the probability of passing
    each bound (Monte Carlo, FORM, importance sampling), the stochastic contribution."""
    tables, study, plot_file = page.tables, page.study, page.plot_file
    stats, hist = tables.get("monte_carlo_statistics"), tables.get("monte_carlo_histograms")
    if stats is None or stats.empty:
        return []
    st = study.spec.strategy
    where = (
        "the final metamodel" if st.mode == "metamodel" else "the runs"
    ) + f" ({int(stats['samples'].max())} samples)"
    prob = tables.get("monte_carlo_probabilities")
    bounds = [] if prob is None or prob.empty else list(zip(prob["response"], prob["threshold"], prob["side"]))
    out = [
        (
            "Distributions of the responses (Monte Carlo)",
            f"<p>Samples of the declared distributions on {where}: mean (solid), 5 % and 95 % quantiles (dotted), "
            "constraint bounds (red).</p>"
            + page.plot(
                plots.response_histograms(hist, stats, bounds, plot_file("histograms"), _response_units(study)),
                "histograms",
                lambda: interactive.histograms(hist, stats, bounds, _response_units(study)),
            )
            + _table(_rounded(stats)),
        )
    ]
    corr = tables.get("monte_carlo_correlation")
    names = list(study.spec.parameters)
    if corr is not None and not corr.empty and set(names) <= set(corr.index):
        R = corr.loc[names, [c for c in corr.columns if c not in names]]
        if R.shape[1]:
            out.append(
                (
                    "Correlation of the samples",
                    "<p>Pearson correlation of each variable with each response "
                    f"over the samples ({where}).</p>"
                    + embed_png(
                        plots.correlation_heatmap(
                            R, R * np.nan, plot_file("monte_carlo_correlation"), "Correlation of the samples"
                        )
                    ),
                )
            )
    if prob is not None and not prob.empty:
        out.append(
            (
                "Probability of passing the bounds",
                "<p>P(response beyond its bound): Monte Carlo with its exact "
                f"{study.spec.analysis.confidence:.0%} interval; FORM's reliability index β, Φ(−β) and design "
                "point; importance sampling around that point with its interval.</p>" + _probability_table(prob),
            )
        )
    contrib = tables.get("monte_carlo_contribution")
    if contrib is not None and not contrib.empty:
        out.append(
            (
                "Stochastic contribution",
                "<p>Each variable's share of each response's variance under the "
                "declared distributions (first-order Sobol index S1; ST: with its interactions), on "
                + ("the final metamodel" if st.mode == "metamodel" else "a surface fitted to the runs")
                + ".</p>"
                + page.plot(
                    plots.contribution_bars(contrib, plot_file("contribution")),
                    "contribution",
                    lambda: interactive.contribution(contrib),
                )
                + _table(_rounded(contrib)),
            )
        )
    return out


def _confidence_table(ci: pd.DataFrame) -> str:
    """The confidence table, each row's value and bounds with the digits that show its width."""
    rows = []
    for r in ci.to_dict("records"):
        d = interval_digits(r.get("lower"), r.get("upper"))
        rows.append(
            {
                k: significant(v, d)
                if k in ("value", "lower", "upper")
                else significant(v, 4)
                if isinstance(v, float)
                else v
                for k, v in r.items()
            }
        )
    return _table(pd.DataFrame(rows))


def _rounded(df: pd.DataFrame) -> pd.DataFrame:
    """Every float of ``df`` to 4 significant digits (text), the rest as it is."""
    return df.map(lambda v: significant(v) if isinstance(v, float) else v)


def _probability_table(prob: pd.DataFrame) -> str:
    def p_ci(p, lo, hi):
        return "" if pd.isna(p) else f"{significant(p, 3)} [{significant(lo, 3)}, {significant(hi, 3)}]"

    rows = []
    for r in prob.to_dict("records"):
        point = {k[len("design_point_") :]: v for k, v in r.items() if k.startswith("design_point_")}
        rows.append(
            {
                "constraint": r["constraint"],
                "event": f"{r['response']} {'>' if r['side'] == 'upper' else '<'} {significant(r['threshold'])}",
                "Monte Carlo": p_ci(r["mc_probability"], r["mc_ci_low"], r["mc_ci_high"]),
                "β (FORM)": significant(r.get("beta"), 4, missing=""),
                "Φ(−β)": significant(r.get("form_probability"), 3, missing=""),
                "importance sampling": p_ci(r.get("is_probability"), r.get("is_ci_low"), r.get("is_ci_high")),
                "design point": ", ".join(f"{k} {significant(v)}" for k, v in point.items() if not pd.isna(v)),
                "note": r.get("error", "") if isinstance(r.get("error"), str) else "",
            }
        )
    return _table(pd.DataFrame(rows))


#: a part of an iteration's note that reports an optimiser's own counters ("asa: 1000 accepted of
#: 3794 generated", "lfopc: steps per phase 53/0/0"): shown behind a toggle, not in the table
_INTERNAL = re.compile(
    r"^\s*(asa|lfopc|sqp|lbfgs|l-bfgs-b|nsga2|nsga-ii|de|ga|pso|cmaes|slsqp"
    r"|optuna [\w-]+)\s*:",
    re.IGNORECASE,
)


def _iteration_words(r: dict) -> tuple[str, str]:
    """An iteration in plain words (its runs, the verification run against the metamodel's
    prediction, what the strategy noted) and its optimiser internals, apart."""

    def g(v):
        return significant(v, missing="")

    words = []
    if not pd.isna(r.get("n_points", float("nan"))):
        failed = int(r["n_failed"]) if not pd.isna(r.get("n_failed", float("nan"))) else 0
        words.append(f"{int(r['n_points'])} runs" + (f", {failed} failed" if failed else ""))
    nan = float("nan")
    if not pd.isna(r.get("verify_run", nan)) and not pd.isna(r.get("computed_objective", nan)):
        words.append(
            f"run {int(r['verify_run'])} at the metamodel's optimum: "
            f"objective {g(r['computed_objective'])}"
            + (
                f" (predicted {g(r['predicted_objective'])})"
                if not pd.isna(r.get("predicted_objective", float("nan")))
                else ""
            )
        )
    note = r.get("note") if isinstance(r.get("note"), str) else ""
    parts = [x.strip() for x in note.split(";") if x.strip()]
    internal = [x for x in parts if _INTERNAL.match(x)]
    words += [x for x in parts if not _INTERNAL.match(x)]
    return "; ".join(words), "; ".join(internal)


def _iterations_table(its: pd.DataFrame, names) -> str:
    """One row per iteration: each parameter's optimum with its region as [lower, upper], the
    predicted and computed objectives, the changes, the runs and what happened in plain words;
    every iteration shown (the table scrolls sideways only); the optimisers' own counters
    behind a toggle below."""

    def g(v):
        return significant(v, missing="")

    rows, internals = [], []
    for r in its.to_dict("records"):
        words, internal = _iteration_words(r)
        row = {"iteration": r["iteration"], "what happened": words}  # first: read without scrolling
        for n in names:
            row[n] = g(r.get(n))
            if f"lower_{n}" in r:
                row[f"{n} region"] = f"[{g(r[f'lower_{n}'])}, {g(r[f'upper_{n}'])}]"
        for key, label in (
            ("predicted_objective", "predicted"),
            ("computed_objective", "computed"),
            ("design_change", "design change"),
            ("objective_change", "objective change"),
        ):
            if key in r:
                row[label] = g(r[key])
        for key, label in (("verify_run", "verify run"), ("n_points", "points"), ("n_failed", "failed")):
            if key in r and not pd.isna(r[key]):
                row[label] = int(r[key])
        rows.append(row)
        if internal:
            internals.append({"iteration": r["iteration"], "optimiser internals": internal})
    out = "<div class='wide'>" + _table(pd.DataFrame(rows)) + "</div>"
    if internals:
        out += (
            "<details><summary>Optimiser internals per iteration (the metamodel optimisers' own "
            "counters)</summary>" + _table(pd.DataFrame(internals)) + "</details>"
        )
    return out


#: the report's sections, in order: each a function of the :class:`Page` giving its
#: ``(title, html)`` sections (none when it has nothing to show)
SECTIONS = [
    _summary,
    _latest_runs,
    _history,
    _iterations,
    _tradeoff,
    _accuracy,
    _scatter_matrix,
    _parallel_coordinates,
    _slices,
    _surface,
    _curves,
    _runs_table,
    _correlations,
    _anova,
    _sensitivity,
    _monte_carlo_sections,
    _posterior,
    _reliability,
    _confidence,
    _identifiability,
    _ratings,
    _failed,
    _study_as_run,
]


__all__ = ["write_report", "embed_png", "SECTIONS", "Page"]
