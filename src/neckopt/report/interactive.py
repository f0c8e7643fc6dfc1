"""The report's interactive plots: plotly figures (plain dicts) drawn in the page by the plotly.js
embedded once (offline: no CDN, no MathJax, no font is fetched).  Every point that is a run
carries its id (``customdata``): a click on it shows that run's curves against the targets
(:data:`SCRIPT`).  The PNG/PDF copies for papers stay with :mod:`.plots`."""

from __future__ import annotations

import json
import math

import numpy as np

#: plotly's options for every plot: no logo, no link to plotly's cloud; PNG export at 2x
CONFIG = {
    "displaylogo": False,
    "showLink": False,
    "showSendToCloud": False,
    "showEditInChartStudio": False,
    "responsive": True,
    "toImageButtonOptions": {"format": "png", "scale": 2},
}
_FONT = {"family": "sans-serif", "size": 11}
#: the run a click selects, drawn over the targets
SELECTED = "#1f5fd6"


def plotly_js() -> str:
    """plotly.js as the ``plotly`` package ships it (minified), for one ``<script>`` of the page."""
    from plotly.offline import get_plotlyjs

    return get_plotlyjs()


def div(fig: dict, name: str) -> str:
    """``fig`` as a ``<div>`` and the script that draws it into it (``plot-NAME``)."""
    from plotly.io.json import to_json_plotly

    height = int(fig.get("layout", {}).get("height", 400))
    data = to_json_plotly(fig.get("data", [])).replace("</", "<\\/")
    layout = to_json_plotly(
        {"font": _FONT, "margin": {"l": 60, "r": 20, "t": 40, "b": 50}, "hovermode": "closest", **fig.get("layout", {})}
    ).replace("</", "<\\/")
    return (
        f"<div class='plotly' id='plot-{name}' style='height:{height}px'></div>"
        f"<script>neckoptPlot('plot-{name}',{data},{layout});</script>"
    )


def _label(name, unit):
    return f"{name} ({unit})" if unit else name


def _fmt(name, unit, var):
    """A hover line ``name = %{var:.4g} unit``."""
    return f"{name} = %{{{var}:.4g}}" + (f" {unit}" if unit and unit != "-" else "")


def _log_axis(values) -> bool:
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return bool(len(v)) and bool(np.all(v > 0)) and float(v.max()) > 100 * float(v.min())


def _ids(runs):
    return [int(r) for r in runs["run"]]


def _texts(runs, labels):
    return [labels.get(int(r), f"run {int(r)}") for r in runs["run"]]


def grid(n: int, cols: int, panel_px: float = 260, titles=None, xgap: float = 0.07):
    """A layout of ``n`` panels, ``cols`` a row: ``(layout, [(xref, yref)], height)``."""
    cols = max(1, min(cols, n))
    rows = max(1, -(-n // cols))
    height = int(panel_px * rows + 60)
    vgap = min(0.3, 95 / height) if rows > 1 else 0.0
    w = (1 - xgap * (cols - 1)) / cols
    h = (1 - vgap * (rows - 1)) / rows
    layout, refs, notes = {"height": height}, [], []
    for k in range(n):
        r, c = divmod(k, cols)
        s = "" if k == 0 else str(k + 1)
        x0, y1 = c * (w + xgap), 1 - r * (h + vgap)
        layout[f"xaxis{s}"] = {"domain": [x0, x0 + w], "anchor": f"y{s}", "automargin": True}
        layout[f"yaxis{s}"] = {"domain": [max(0.0, y1 - h), y1], "anchor": f"x{s}", "automargin": True}
        refs.append((f"x{s}", f"y{s}"))
        if titles:
            notes.append(
                {
                    "text": f"<b>{titles[k]}</b>",
                    "xref": "paper",
                    "yref": "paper",
                    "x": x0 + w / 2,
                    "y": y1,
                    "yanchor": "bottom",
                    "showarrow": False,
                    "font": {"size": 11},
                }
            )
    if notes:
        layout["annotations"] = notes
    return layout, refs, height


def _log(values) -> dict:
    """A log axis labelled at each decade (plotly's own: 2 and 5 between them too), or at
    plotly's choice when the values span more than six decades."""
    v = np.asarray([x for x in values if x is not None], float)
    v = v[np.isfinite(v) & (v > 0)]
    few = len(v) and float(v.max()) <= 1e6 * float(v.min())
    return {"type": "log", **({"dtick": 1} if few else {})}


def _axis(layout, ref, title, log=None):
    """Title an axis; ``log``: the values of a log axis."""
    key = ("xaxis" if ref.startswith("x") else "yaxis") + ref[1:]
    layout[key].update({"title": {"text": title, "font": {"size": 10}}, "exponentformat": "e"})
    if log is not None:
        layout[key].update(_log(log))


def history(done) -> dict:
    """Predicted, computed (the verification run) and best objective per iteration."""
    k = done["iteration"].tolist()
    runs = done["verify_run"].tolist() if "verify_run" in done else [None] * len(k)
    data = [
        {
            "type": "scatter",
            "x": k,
            "y": done["predicted_objective"].tolist(),
            "mode": "lines+markers",
            "name": "predicted (metamodel)",
            "line": {"dash": "dash"},
            "hovertemplate": "iteration %{x}<br>predicted objective %{y:.4g}<extra></extra>",
        },
        {
            "type": "scatter",
            "x": k,
            "y": done["computed_objective"].tolist(),
            "mode": "lines+markers",
            "name": "computed (verification run)",
            "marker": {"symbol": "square"},
            "customdata": runs,
            "hovertemplate": "iteration %{x}: run %{customdata}<br>computed objective %{y:.4g}<extra></extra>",
        },
    ]
    if "best_objective" in done:
        data.append(
            {
                "type": "scatter",
                "x": k,
                "y": done["best_objective"].tolist(),
                "mode": "lines",
                "name": "best run so far",
                "line": {"dash": "dot", "color": "black"},
                "hovertemplate": "iteration %{x}<br>best objective so far %{y:.4g}<extra></extra>",
            }
        )
    log = _log_axis(done["computed_objective"].dropna())
    return {
        "data": data,
        "layout": {
            "height": 360,
            "xaxis": {"title": {"text": "iteration (-)"}, "dtick": 1},
            "yaxis": {
                "title": {"text": "objective (-)"},
                "exponentformat": "e",
                **(_log(done["computed_objective"]) if log else {}),
            },
        },
    }


def parameters(done, names, units) -> dict:
    """Each parameter's optimum per iteration inside its region of interest (a band)."""
    layout, refs, _ = grid(len(names), 1, 170)
    data = []
    k = done["iteration"].tolist()
    for i, (n, (xr, yr)) in enumerate(zip(names, refs)):
        u = units.get(n)
        first = i == 0
        data.append(
            {
                "type": "scatter",
                "x": k,
                "y": done[f"upper_{n}"].tolist(),
                "xaxis": xr,
                "yaxis": yr,
                "mode": "lines",
                "line": {"width": 0, "shape": "hvh"},
                "legendgroup": "region",
                "showlegend": False,
                "hovertemplate": f"iteration %{{x}}<br>{_fmt(n, u, 'y')} (upper bound)<extra>region</extra>",
            }
        )
        data.append(
            {
                "type": "scatter",
                "x": k,
                "y": done[f"lower_{n}"].tolist(),
                "xaxis": xr,
                "yaxis": yr,
                "mode": "lines",
                "line": {"width": 0, "shape": "hvh"},
                "fill": "tonexty",
                "fillcolor": "rgba(31,119,180,0.25)",
                "name": "region of interest",
                "legendgroup": "region",
                "showlegend": first,
                "hovertemplate": f"iteration %{{x}}<br>{_fmt(n, u, 'y')} (lower bound)<extra>region</extra>",
            }
        )
        if n in done:
            data.append(
                {
                    "type": "scatter",
                    "x": k,
                    "y": done[n].tolist(),
                    "xaxis": xr,
                    "yaxis": yr,
                    "mode": "lines+markers",
                    "name": "optimum",
                    "legendgroup": "optimum",
                    "showlegend": first,
                    "marker": {"color": "#d62728"},
                    "line": {"color": "#d62728"},
                    "hovertemplate": f"iteration %{{x}}<br>{_fmt(n, u, 'y')}<extra>optimum</extra>",
                }
            )
        _axis(layout, yr, _label(n, u))
    _axis(layout, refs[-1][0], "iteration (-)")
    for xr, _ in refs:
        layout["xaxis" + xr[1:]]["dtick"] = 1
    for xr, _ in refs[:-1]:
        layout["xaxis" + xr[1:]]["matches"] = refs[-1][0]
    return {"data": data, "layout": layout}


def accuracy(acc, outputs, units, labels) -> dict:
    """Predicted against computed per output (fitted: o, leave-one-out: x) with the 1:1 line."""
    titles = []
    for name in outputs:
        t = acc[acc["output"] == name]
        c, p = t["computed"].to_numpy(float), t["predicted"].to_numpy(float)
        ss = np.sum((c - c.mean()) ** 2)
        r2 = 1 - np.sum((c - p) ** 2) / ss if ss > 0 else np.nan
        titles.append(f"{name} (R² {r2:.3f})")
    layout, refs, _ = grid(len(outputs), 3, 280, titles)
    data = []
    for i, (name, (xr, yr)) in enumerate(zip(outputs, refs)):
        t = acc[acc["output"] == name]
        unit = "-" if t["kind"].iloc[0] == "term" else units.get(name)
        c, p = t["computed"].to_numpy(float), t["predicted"].to_numpy(float)
        hover = f"%{{text}}<br>{_fmt('computed', unit, 'x')}<br>{_fmt('predicted', unit, 'y')}"
        data.append(
            {
                "type": "scatter",
                "mode": "markers",
                "x": c.tolist(),
                "y": p.tolist(),
                "xaxis": xr,
                "yaxis": yr,
                "name": "fitted",
                "legendgroup": "fitted",
                "showlegend": i == 0,
                "marker": {"color": "#1f77b4", "size": 6},
                "customdata": _ids(t),
                "text": _texts(t, labels),
                "hovertemplate": hover + "<extra>fitted</extra>",
            }
        )
        if t["loo_predicted"].notna().any():
            data.append(
                {
                    "type": "scatter",
                    "mode": "markers",
                    "x": c.tolist(),
                    "y": t["loo_predicted"].tolist(),
                    "xaxis": xr,
                    "yaxis": yr,
                    "name": "leave-one-out",
                    "legendgroup": "loo",
                    "showlegend": i == 0,
                    "marker": {"symbol": "x", "color": "#ff7f0e", "size": 6},
                    "customdata": _ids(t),
                    "text": _texts(t, labels),
                    "hovertemplate": hover + "<extra>leave-one-out</extra>",
                }
            )
        both = np.r_[c, p]
        lo, hi = float(np.nanmin(both)), float(np.nanmax(both))
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": [lo, hi],
                "y": [lo, hi],
                "xaxis": xr,
                "yaxis": yr,
                "line": {"color": "black", "width": 1},
                "name": "1:1",
                "legendgroup": "1:1",
                "showlegend": i == 0,
                "hovertemplate": "predicted = computed<extra></extra>",
            }
        )
        _axis(layout, xr, _label("computed", unit))
        _axis(layout, yr, _label("predicted", unit))
    return {"data": data, "layout": layout}


def fit_history(fits) -> dict:
    """R² and PRESS RMSE of every surface per iteration; a surface's legend entry toggles both."""
    layout, refs, _ = grid(2, 2, 320, ["R² of the fit (-)", "PRESS RMSE (in the output's unit)"], xgap=0.1)
    names = list(dict.fromkeys(n for f in fits.values() for n in f))
    k = sorted(fits)
    data, press = [], []
    for n in names:
        r2 = [fits[i].get(n, {}).get("r2", None) for i in k]
        p = [fits[i].get(n, {}).get("press_rmse", None) for i in k]
        press += [v for v in p if v is not None]
        for (xr, yr), y, what, show in ((refs[0], r2, "R²", True), (refs[1], p, "PRESS RMSE", False)):
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines+markers",
                    "x": k,
                    "y": y,
                    "xaxis": xr,
                    "yaxis": yr,
                    "name": n,
                    "legendgroup": n,
                    "showlegend": show,
                    "marker": {"size": 4},
                    "hovertemplate": f"{n}<br>iteration %{{x}}<br>{what} %{{y:.4g}}<extra></extra>",
                }
            )
    for xr, _ in refs:
        _axis(layout, xr, "iteration (-)")
        layout["xaxis" + xr[1:]]["dtick"] = 1
    for key in ("yaxis", "yaxis2"):
        layout[key]["exponentformat"] = "e"
    if press and min(press) > 0:
        layout["yaxis2"].update(_log(press))
    layout["showlegend"] = len(names) <= 40
    return {"data": data, "layout": layout}


def scatter_matrix(runs, columns, labels, units, front=None) -> dict:
    """LS-OPT Viewer's scatter matrix (plotly ``splom``, lower half): every run a point coloured by
    its objective, or with ``front`` the Pareto front red and the dominated runs grey."""
    dims = [{"label": _label(c, units.get(c)), "values": runs[c].tolist()} for c in columns]
    hover = "%{text}<br>(%{x:.4g}, %{y:.4g})<extra></extra>"
    base = {"type": "splom", "showupperhalf": False, "diagonal": {"visible": False}, "hovertemplate": hover}
    if front is not None:
        data = []
        on = runs["run"].isin(list(front)).to_numpy()
        for mask, name, colour in (
            (~on, f"dominated ({int((~on).sum())} runs)", "#aaaaaa"),
            (on, f"Pareto front ({int(on.sum())} runs)", "#d62728"),
        ):
            sub = runs[mask]
            data.append(
                {
                    **base,
                    "name": name,
                    "customdata": _ids(sub),
                    "text": _texts(sub, labels),
                    "marker": {"color": colour, "size": 5},
                    "dimensions": [{**d, "values": sub[c].tolist()} for d, c in zip(dims, columns)],
                }
            )
    else:
        f = runs["objective"].to_numpy(float)
        log = _log_axis(f)
        colour = np.log10(f) if log else f
        data = [
            {
                **base,
                "name": "runs",
                "customdata": _ids(runs),
                "text": _texts(runs, labels),
                "dimensions": dims,
                "marker": {
                    "color": colour.tolist(),
                    "colorscale": "Viridis",
                    "reversescale": True,
                    "size": 5,
                    "showscale": True,
                    "colorbar": {"title": {"text": "log10 objective" if log else "objective"}},
                },
            }
        ]
    n = len(columns)
    layout = {"height": int(min(900, 130 * n + 120)), "dragmode": "select"}
    for k in range(1, n + 1):
        s = "" if k == 1 else str(k)
        layout[f"xaxis{s}"] = {"exponentformat": "e", "tickfont": {"size": 9}}
        layout[f"yaxis{s}"] = {"exponentformat": "e", "tickfont": {"size": 9}}
    return {"data": data, "layout": layout}


def parallel_coordinates(runs, names, objectives, units, front=None) -> dict:
    """One line per successful run across its parameters and objective(s) (plotly ``parcoords``;
    drag along an axis to keep a range), coloured by the objective (log10 when it spans
    decades) or, several objectives, by being on the Pareto front."""
    dims = []
    for c in [*names, *objectives]:
        v = runs[c].to_numpy(float)
        if c in objectives and _log_axis(v):
            dims.append({"label": f"log10 {c}", "values": np.log10(v).tolist()})
        else:
            dims.append({"label": _label(c, units.get(c)), "values": v.tolist()})
    if front is not None:
        colour = runs["run"].isin(list(front)).astype(float).tolist()
        line = {"color": colour, "colorscale": [[0, "#bbbbbb"], [1, "#d62728"]], "cmin": 0, "cmax": 1}
    else:
        f = runs[objectives[0]].to_numpy(float)
        f = np.log10(f) if _log_axis(f) else f
        line = {
            "color": f.tolist(),
            "colorscale": "Viridis",
            "reversescale": True,
            "showscale": True,
            "colorbar": {"title": {"text": dims[-1]["label"]}},
        }
    return {
        "data": [
            {
                "type": "parcoords",
                "dimensions": dims,
                "line": line,
                "labelangle": -20,
                "labelside": "bottom",
                "name": "runs",
            }
        ],
        "layout": {"height": 420, "margin": {"l": 70, "r": 70, "t": 60, "b": 70}},
    }


def slices(runs, names, objectives, labels, units) -> dict:
    """Each objective against each parameter, every successful run a point coloured by its
    iteration (optuna's slice plot)."""
    pairs = [(o, n) for o in objectives for n in names]
    layout, refs, _ = grid(len(pairs), 3, 250)
    data = []
    it = runs["iteration"].tolist()
    for i, ((o, n), (xr, yr)) in enumerate(zip(pairs, refs)):
        data.append(
            {
                "type": "scatter",
                "mode": "markers",
                "x": runs[n].tolist(),
                "y": runs[o].tolist(),
                "xaxis": xr,
                "yaxis": yr,
                "customdata": _ids(runs),
                "text": _texts(runs, labels),
                "name": "runs",
                "showlegend": False,
                "marker": {
                    "size": 5,
                    "color": it,
                    "colorscale": "Viridis",
                    "showscale": i == 0,
                    "colorbar": {"title": {"text": "iteration"}, "len": 0.5, "y": 1, "yanchor": "top"},
                },
                "hovertemplate": f"%{{text}}<br>{_fmt(n, units.get(n), 'x')}<br>{o} = %{{y:.4g}}<extra></extra>",
            }
        )
        _axis(layout, xr, _label(n, units.get(n)))
        _axis(layout, yr, f"{o} (-)", log=runs[o].tolist() if _log_axis(runs[o]) else None)
    return {"data": data, "layout": layout}


def surface(sm, runs, labels, units) -> dict:
    """The final metamodel's objective over two parameters (contours) with the runs on it."""
    a, b = sm["names"]
    ua, ub = units.get(a), units.get(b)
    best = runs.loc[runs["objective"].idxmin()]
    data = [
        {
            "type": "contour",
            "x": list(map(float, sm["x"])),
            "y": list(map(float, sm["y"])),
            "z": np.asarray(sm["z"], float).tolist(),
            "colorscale": "Viridis",
            "reversescale": True,
            "ncontours": 20,
            "colorbar": {"title": {"text": "predicted objective"}},
            "name": "metamodel",
            "hovertemplate": f"{_fmt(a, ua, 'x')}<br>{_fmt(b, ub, 'y')}<br>predicted objective %{{z:.4g}}"
            "<extra>metamodel</extra>",
        },
        {
            "type": "scatter",
            "mode": "markers",
            "x": runs[a].tolist(),
            "y": runs[b].tolist(),
            "name": "runs",
            "marker": {"color": "white", "line": {"color": "black", "width": 1}, "size": 7},
            "customdata": _ids(runs),
            "text": _texts(runs, labels),
            "hovertemplate": "%{text}<extra></extra>",
        },
        {
            "type": "scatter",
            "mode": "markers",
            "x": [float(best[a])],
            "y": [float(best[b])],
            "name": f"best run ({int(best['run'])})",
            "marker": {"symbol": "star", "size": 16, "color": "red"},
            "customdata": [int(best["run"])],
            "text": [labels.get(int(best["run"]), "")],
            "hovertemplate": "best: %{text}<extra></extra>",
        },
    ]
    fixed = ", ".join(f"{k} = {v:.4g}" for k, v in sm["fixed"].items())
    return {
        "data": data,
        "layout": {
            "height": 480,
            "title": {"text": "final metamodel's objective" + (f" at {fixed}" if fixed else ""), "font": {"size": 11}},
            "xaxis": {"title": {"text": _label(a, ua)}, "range": [sm["x"][0], sm["x"][-1]]},
            "yaxis": {"title": {"text": _label(b, ub)}, "range": [sm["y"][0], sm["y"][-1]]},
            "legend": {"orientation": "h", "y": -0.15},
        },
    }


def curves(bundles, axis_labels, best_run, others: bool = True) -> dict:
    """Per curve term: CORA's corridors, the target, the best run, and with ``others`` (the full
    report) the embedded runs (grey, filled in by the page from its JSON) and the run a click
    selects (blue, empty until then)."""
    layout, refs, _ = grid(len(bundles), 2, 290, list(bundles))
    data = []
    for i, ((name, b), (xr, yr)) in enumerate(zip(bundles.items(), refs)):
        t, y = np.asarray(b["t"], float), np.asarray(b["target"], float)
        ylabel = axis_labels.get(b["response"], b["response"])
        first = i == 0
        tt = _compact(t)
        for half, colour, label in (
            (b["outer"], "rgba(255,127,14,0.15)", "CORA outer"),
            (b["inner"], "rgba(44,160,44,0.25)", "CORA inner"),
        ):
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "x": tt,
                    "y": _compact(y + half),
                    "xaxis": xr,
                    "yaxis": yr,
                    "line": {"width": 0},
                    "legendgroup": label,
                    "showlegend": False,
                    "hoverinfo": "skip",
                }
            )
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "x": tt,
                    "y": _compact(y - half),
                    "xaxis": xr,
                    "yaxis": yr,
                    "line": {"width": 0},
                    "fill": "tonexty",
                    "fillcolor": colour,
                    "name": label,
                    "legendgroup": label,
                    "showlegend": first,
                    "hovertemplate": f"{label} corridor ± {half:.3g}<extra></extra>",
                }
            )
        if others:
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "x": [],
                    "y": [],
                    "xaxis": xr,
                    "yaxis": yr,
                    "line": {"color": "rgba(120,120,120,0.35)", "width": 0.7},
                    "name": "embedded runs",
                    "legendgroup": "bundle",
                    "showlegend": first,
                    "meta": {"bundle": name},
                    "hovertemplate": "run %{customdata}<br>t = %{x:.4g} s, %{y:.4g}<extra>click: show it</extra>",
                }
            )
        data.append(
            {
                "type": "scatter",
                "mode": "lines",
                "x": tt,
                "y": _compact(y),
                "xaxis": xr,
                "yaxis": yr,
                "line": {"color": "black", "width": 2},
                "name": "target",
                "legendgroup": "target",
                "showlegend": first,
                "hovertemplate": "target<br>t = %{x:.4g} s<br>%{y:.4g}<extra></extra>",
            }
        )
        if b.get("best") is not None:
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "x": tt,
                    "y": _compact(b["best"]),
                    "xaxis": xr,
                    "yaxis": yr,
                    "line": {"color": "#d62728", "width": 1.5},
                    "name": f"best run ({best_run})",
                    "legendgroup": "best",
                    "showlegend": first,
                    "customdata": [best_run] * len(tt),
                    "hovertemplate": "best run %{customdata}<br>t = %{x:.4g} s<br>%{y:.4g}<extra></extra>",
                }
            )
        if others:
            data.append(
                {
                    "type": "scatter",
                    "mode": "lines",
                    "x": [],
                    "y": [],
                    "xaxis": xr,
                    "yaxis": yr,
                    "line": {"color": SELECTED, "width": 2},
                    "name": "selected run",
                    "legendgroup": "selected",
                    "showlegend": first,
                    "meta": {"selected": name},
                    "hovertemplate": "selected run %{customdata}<br>t = %{x:.4g} s<br>%{y:.4g}<extra></extra>",
                }
            )
        _axis(layout, xr, "time (s)")
        _axis(layout, yr, ylabel)
    return {"data": data, "layout": layout}


def _compact(values, digits: int = 4) -> list:
    """Floats to ``digits`` significant digits (``None`` for NaN): the page's JSON stays short."""
    out = []
    for v in np.asarray(values, float).ravel():
        out.append(float(f"{v:.{digits}g}") if math.isfinite(v) else None)
    return out


#: the curves of at most this many runs (the best ones) are embedded in the page
CURVE_RUNS = 200


def curves_json(bundles, order) -> tuple[str, int, int]:
    """The embedded runs' curves as compact JSON: ``{"t": {term: times}, "runs": {id: {term: values}},
    "order": [ids, best first]}`` for the best :data:`CURVE_RUNS` runs of ``order`` (ids from the
    lowest objective up); returns the text, the runs embedded and the runs there are."""
    have = set()
    for b in bundles.values():
        have |= set(int(r) for r in b.get("run_ids", []))
    ranked = [r for r in order if r in have]
    keep = ranked[:CURVE_RUNS]
    runs = {r: {} for r in keep}
    for name, b in bundles.items():
        row = {int(r): i for i, r in enumerate(b.get("run_ids", []))}
        for r in keep:
            if r in row:
                runs[r][name] = _compact(b["runs"][row[r]])
    doc = {
        "t": {name: _compact(b["t"]) for name, b in bundles.items()},
        "runs": {str(r): v for r, v in runs.items()},
        "order": keep,
    }
    return json.dumps(doc, separators=(",", ":")).replace("</", "<\\/"), len(keep), len(have)


def tradeoff(runs, objectives, front, its, labels, knee=None) -> list[dict]:
    """Several objectives: every run by its iteration, the front joined up, the knee; then the
    front's hypervolume per iteration."""
    names = [o.name for o in objectives]
    ok = runs[runs["status"] == "ok"]
    figs = []
    if len(names) == 2:
        a, b = names
        f = front.sort_values(a)
        data = [
            {
                "type": "scatter",
                "mode": "markers",
                "x": ok[a].tolist(),
                "y": ok[b].tolist(),
                "name": "runs",
                "marker": {
                    "color": ok["iteration"].tolist(),
                    "colorscale": "Viridis",
                    "size": 6,
                    "showscale": True,
                    "colorbar": {"title": {"text": "iteration"}},
                },
                "customdata": _ids(ok),
                "text": _texts(ok, labels),
                "hovertemplate": f"%{{text}}<br>{a} = %{{x:.4g}}, {b} = %{{y:.4g}}<extra></extra>",
            },
            {
                "type": "scatter",
                "mode": "lines+markers",
                "x": f[a].tolist(),
                "y": f[b].tolist(),
                "name": f"Pareto front ({len(f)} runs)",
                "marker": {"color": "#d62728", "size": 7},
                "line": {"color": "#d62728"},
                "customdata": _ids(f),
                "text": _texts(f, labels),
                "hovertemplate": f"front: %{{text}}<br>{a} = %{{x:.4g}}, {b} = %{{y:.4g}}<extra></extra>",
            },
        ]
        k = f[f["run"] == knee]
        if len(k):
            data.append(
                {
                    "type": "scatter",
                    "mode": "markers",
                    "x": k[a].tolist(),
                    "y": k[b].tolist(),
                    "name": f"knee (run {int(knee)})",
                    "customdata": _ids(k),
                    "text": _texts(k, labels),
                    "marker": {"symbol": "star", "size": 16, "color": "gold", "line": {"color": "black", "width": 1}},
                    "hovertemplate": "knee: %{text}<extra></extra>",
                }
            )
        figs.append(
            {
                "data": data,
                "layout": {
                    "height": 480,
                    "legend": {"orientation": "h", "y": -0.2},
                    "xaxis": {"title": {"text": f"{a} ({objectives[0].goal})"}},
                    "yaxis": {"title": {"text": f"{b} ({objectives[1].goal})"}},
                },
            }
        )
    else:
        on = ok["run"].isin(front["run"]).to_numpy()
        data = []
        for mask, name, colour in (
            (~on, "dominated", "#aaaaaa"),
            (on, f"Pareto front ({int(on.sum())} runs)", "#d62728"),
        ):
            sub = ok[mask]
            data.append(
                {
                    "type": "splom",
                    "showupperhalf": False,
                    "diagonal": {"visible": False},
                    "name": name,
                    "dimensions": [{"label": n, "values": sub[n].tolist()} for n in names],
                    "customdata": _ids(sub),
                    "text": _texts(sub, labels),
                    "marker": {"color": colour, "size": 5},
                    "hovertemplate": "%{text}<br>(%{x:.4g}, %{y:.4g})<extra></extra>",
                }
            )
        figs.append({"data": data, "layout": {"height": int(150 * len(names) + 120)}})
    if "hypervolume" in its:
        figs.append(
            {
                "data": [
                    {
                        "type": "scatter",
                        "mode": "lines+markers",
                        "x": its["iteration"].tolist(),
                        "y": its["hypervolume"].tolist(),
                        "name": "hypervolume",
                        "hovertemplate": "iteration %{x}<br>hypervolume %{y:.4g}<extra></extra>",
                    }
                ],
                "layout": {
                    "height": 300,
                    "xaxis": {"title": {"text": "iteration (-)"}, "dtick": 1},
                    "yaxis": {"title": {"text": "hypervolume of the front (-)"}},
                },
            }
        )
    return figs


def profiles(table, best, intervals, units) -> dict:
    """The lowest objective per twentieth of each parameter's range, the best run's value and
    the confidence interval."""
    names = list(dict.fromkeys(table["parameter"]))
    layout, refs, _ = grid(len(names), 3, 250)
    data, shapes = [], []
    for n, (xr, yr) in zip(names, refs):
        p = table[table["parameter"] == n]
        mid = 0.5 * (p["bin_lower"].to_numpy(float) + p["bin_upper"].to_numpy(float))
        data.append(
            {
                "type": "scatter",
                "mode": "lines+markers",
                "x": mid.tolist(),
                "y": p["best_objective"].tolist(),
                "xaxis": xr,
                "yaxis": yr,
                "name": "profile",
                "showlegend": False,
                "marker": {"size": 4, "color": "#1f77b4"},
                "hovertemplate": f"{_fmt(n, units.get(n), 'x')} (bin centre)<br>lowest objective "
                "%{y:.4g}<extra></extra>",
            }
        )
        if intervals and n in intervals:
            lo, hi = intervals[n]
            shapes.append(
                {
                    "type": "rect",
                    "xref": xr,
                    "yref": f"{yr} domain",
                    "x0": lo,
                    "x1": hi,
                    "y0": 0,
                    "y1": 1,
                    "fillcolor": "rgba(44,160,44,0.2)",
                    "line": {"width": 0},
                }
            )
        if best is not None and isinstance(best.get(n), (int, float)):
            shapes.append(
                {
                    "type": "line",
                    "xref": xr,
                    "yref": f"{yr} domain",
                    "x0": best[n],
                    "x1": best[n],
                    "y0": 0,
                    "y1": 1,
                    "line": {"color": "#d62728", "width": 1},
                }
            )
        _axis(layout, xr, _label(n, units.get(n)))
        _axis(layout, yr, "lowest objective in the bin (-)")
    layout["shapes"] = shapes
    return {"data": data, "layout": layout}


def anova(table) -> dict:
    """|t| of every linear coefficient per response; the significant ones dark."""
    responses = list(dict.fromkeys(table["response"]))
    layout, refs, _ = grid(len(responses), 3, 240, responses)
    data = []
    for r, (xr, yr) in zip(responses, refs):
        t = table[table["response"] == r]
        sig = t["significant"].astype(bool).tolist()
        data.append(
            {
                "type": "bar",
                "x": t["parameter"].tolist(),
                "y": np.abs(t["t_value"].to_numpy(float)).tolist(),
                "xaxis": xr,
                "yaxis": yr,
                "showlegend": False,
                "name": r,
                "marker": {"color": ["#1f77b4" if s else "#b0c4de" for s in sig]},
                "customdata": ["significant" if s else "not significant" for s in sig],
                "hovertemplate": f"{r}: %{{x}}<br>|t| = %{{y:.3g}} (%{{customdata}})<extra></extra>",
            }
        )
        _axis(layout, yr, "|t| (-)")
    return {"data": data, "layout": layout}


def sensitivity(table) -> dict:
    """Total Sobol index ST per response and parameter (colour), ST (S1) as the cell's text."""
    responses = list(dict.fromkeys(table["response"]))
    params = list(dict.fromkeys(table["parameter"]))
    st = table.pivot(index="response", columns="parameter", values="ST").reindex(index=responses, columns=params)
    s1 = table.pivot(index="response", columns="parameter", values="S1").reindex(index=responses, columns=params)
    text = [
        [f"{a:.2f} ({b:.2f})" if np.isfinite(a) else "" for a, b in zip(ra, rb)]
        for ra, rb in zip(st.to_numpy(float), s1.to_numpy(float))
    ]
    return {
        "data": [
            {
                "type": "heatmap",
                "x": params,
                "y": responses,
                "z": st.to_numpy(float).tolist(),
                "text": text,
                "texttemplate": "%{text}",
                "colorscale": "Blues",
                "reversescale": True,
                "zmin": 0,
                "zmax": 1,
                "colorbar": {"title": {"text": "ST (-)"}},
                "hovertemplate": "%{y} on %{x}<br>ST (S1) = %{text}<extra></extra>",
            }
        ],
        "layout": {"height": int(120 + 32 * len(responses)), "yaxis": {"autorange": "reversed", "automargin": True}},
    }


def histograms(hist, stats, bounds, units) -> dict:
    """Monte Carlo densities per response with the mean, the 5 %/95 % quantiles and the bounds."""
    names = list(dict.fromkeys(hist["response"]))
    layout, refs, _ = grid(len(names), 3, 240, names)
    data, shapes = [], []
    for name, (xr, yr) in zip(names, refs):
        h = hist[hist["response"] == name]
        width = (h["upper"] - h["lower"]).to_numpy(float)
        dens = h["count"].to_numpy(float) / max(h["count"].sum(), 1) / width
        u = units.get(name)
        data.append(
            {
                "type": "bar",
                "x": (h["lower"].to_numpy(float) + width / 2).tolist(),
                "y": dens.tolist(),
                "width": width.tolist(),
                "xaxis": xr,
                "yaxis": yr,
                "showlegend": False,
                "name": name,
                "marker": {"color": "#88aaaa"},
                "hovertemplate": f"{_fmt(name, u, 'x')}<br>density %{{y:.3g}}<extra></extra>",
            }
        )
        s = stats[stats["response"] == name].iloc[0]
        for v, dash, colour in (
            (s["mean"], "solid", "black"),
            (s["q05"], "dot", "black"),
            (s["q95"], "dot", "black"),
            *[(thr, "solid", "#d62728") for resp, thr, _ in bounds if resp == name],
        ):
            shapes.append(
                {
                    "type": "line",
                    "xref": xr,
                    "yref": f"{yr} domain",
                    "x0": v,
                    "x1": v,
                    "y0": 0,
                    "y1": 1,
                    "line": {"color": colour, "dash": dash, "width": 1},
                }
            )
        _axis(layout, xr, _label(name, u))
        _axis(layout, yr, "density")
    layout["shapes"] = shapes
    return {"data": data, "layout": layout}


def contribution(table) -> dict:
    """Each variable's share S1 of each response's variance, stacked; interactions grey."""
    responses = list(dict.fromkeys(table["response"]))
    params = list(dict.fromkeys(table["parameter"]))
    s1 = table.pivot(index="response", columns="parameter", values="S1").reindex(index=responses, columns=params)
    S = np.clip(s1.to_numpy(float), 0, 1)
    data = [
        {
            "type": "bar",
            "orientation": "h",
            "y": responses,
            "x": S[:, j].tolist(),
            "name": p,
            "hovertemplate": f"%{{y}}: {p}'s share %{{x:.3f}}<extra></extra>",
        }
        for j, p in enumerate(params)
    ]
    data.append(
        {
            "type": "bar",
            "orientation": "h",
            "y": responses,
            "x": np.clip(1 - np.nansum(S, axis=1), 0, 1).tolist(),
            "name": "interactions",
            "marker": {"color": "#cccccc"},
            "hovertemplate": "%{y}: interactions %{x:.3f}<extra></extra>",
        }
    )
    return {
        "data": data,
        "layout": {
            "height": int(140 + 30 * len(responses)),
            "barmode": "stack",
            "xaxis": {"range": [0, 1], "title": {"text": "share of the variance (-)"}},
            "yaxis": {"autorange": "reversed", "automargin": True},
        },
    }


#: the page's script (in <head>, after plotly.js): draws the plots, fills in the embedded runs'
#: curves, and shows a run's curves when a point that is a run or a runs-table row is clicked
SCRIPT = r"""
window.neckoptPlots=[];
var NECKOPT_CONFIG=%CONFIG%;
function neckoptCurves(){var e=document.getElementById('neckopt-curves');
 if(!e)return null;if(!e._doc)e._doc=JSON.parse(e.textContent);return e._doc;}
function neckoptPlot(id,data,layout){
 var p=Plotly.newPlot(id,data,layout,NECKOPT_CONFIG).then(function(gd){
  if(id==='plot-curves')neckoptFillBundles(gd);
  gd.on('plotly_click',function(ev){var pt=ev.points&&ev.points[0];if(!pt)return;var r=pt.customdata;
   if(Array.isArray(r))r=r[0];if(r!==undefined&&r!==null&&!isNaN(+r))neckoptShow(+r);});
  return gd;}).catch(function(e){return {error:id+': '+e};});
 window.neckoptPlots.push(p);}
function neckoptFillBundles(gd){var C=neckoptCurves();if(!C)return;var u={x:[],y:[],customdata:[]},ix=[];
 gd.data.forEach(function(tr,i){if(!tr.meta||!tr.meta.bundle)return;var n=tr.meta.bundle,t=C.t[n],x=[],y=[],c=[];
  C.order.forEach(function(r){var v=C.runs[r]&&C.runs[r][n];if(!v)return;
   for(var j=0;j<t.length;j++){x.push(t[j]);y.push(v[j]);c.push(r);}x.push(null);y.push(null);c.push(null);});
  u.x.push(x);u.y.push(y);u.customdata.push(c);ix.push(i);});
 if(ix.length)Plotly.restyle(gd,u,ix);}
function neckoptShow(run){var C=neckoptCurves(),gd=document.getElementById('plot-curves');
 document.querySelectorAll('tr.selected').forEach(function(t){t.classList.remove('selected');});
 var row=document.querySelector("tr[data-run='"+run+"']");if(row)row.classList.add('selected');
 var note=document.getElementById('selected-run'),have=C&&C.runs[String(run)];
 if(note){note.style.display='block';note.innerHTML=have?"run "+run+" selected: its curves are drawn in blue in "
  +"<a href='#curves-against-the-targets'>Curves against the targets</a>":"run "+run+" selected: its curves are "
  +"not embedded (those of the best "+(C?C.order.length:0)+" successful runs are)";}
 if(!gd||!gd.data||!C)return;var u={x:[],y:[],customdata:[],name:[]},ix=[];
 gd.data.forEach(function(tr,i){if(!tr.meta||!tr.meta.selected)return;var n=tr.meta.selected,
  v=have&&C.runs[String(run)][n];u.x.push(v?C.t[n]:[]);u.y.push(v||[]);
  u.customdata.push(v?v.map(function(){return run;}):[]);u.name.push('selected run ('+run+')');ix.push(i);});
 if(ix.length)Plotly.restyle(gd,u,ix);}
function neckoptSort(th){var table=th.closest('table'),body=table.tBodies[0],col=th.cellIndex;
 var asc=th.getAttribute('data-order')!=='asc';
 table.querySelectorAll('th').forEach(function(h){h.removeAttribute('data-order');});
 th.setAttribute('data-order',asc?'asc':'desc');
 var rows=Array.prototype.slice.call(body.rows);
 function key(r){var c=r.cells[col],v=c.getAttribute('data-v');return v!==null&&v!==''?+v:c.textContent;}
 rows.sort(function(a,b){var x=key(a),y=key(b);
  var d=(typeof x==='number'&&typeof y==='number')?(isNaN(x)?1:isNaN(y)?-1:x-y):String(x).localeCompare(String(y));
  return asc?d:-d;});
 rows.forEach(function(r){body.appendChild(r);});}
function neckoptFilter(box){var q=box.value.toLowerCase(),n=0,
 table=document.getElementById(box.getAttribute('data-table'));
 Array.prototype.forEach.call(table.tBodies[0].rows,function(r){
  var show=!q||r.textContent.toLowerCase().indexOf(q)>=0;r.style.display=show?'':'none';if(show)n++;});
 var c=document.getElementById(box.getAttribute('data-table')+'-count');if(c)c.textContent=n+' shown';}
document.addEventListener('click',function(e){var th=e.target.closest&&e.target.closest('table.runs th');
 if(th){neckoptSort(th);return;}var tr=e.target.closest&&e.target.closest('table.runs tr[data-run]');
 if(tr)neckoptShow(+tr.getAttribute('data-run'));});
""".replace("%CONFIG%", json.dumps(CONFIG))
