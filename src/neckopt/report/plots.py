"""Plots of a study (matplotlib, Agg backend), saved as PNG (and PDF / SVG) under ``plots/``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # an axis reads its values as they are: no offset ("1e-6 + 9.9999e-1"), which hides them
    matplotlib.rcParams["axes.formatter.useoffset"] = False
    return plt


#: columns of one panel of a correlation heatmap; more columns go on further panels below
HEATMAP_PANEL_COLUMNS = 12


def correlation_heatmap(R, P, path_stem, title, alpha=0.05):
    """Heatmap of a correlation matrix like Fig. 4.4 of the thesis; significant cells marked *.
    Every row and column label is drawn: column labels upright (90°) in cells wide enough for
    their font, at most :data:`HEATMAP_PANEL_COLUMNS` columns a panel, further panels below."""
    plt = _plt()
    n_rows, n_cols = R.shape
    per = HEATMAP_PANEL_COLUMNS
    panels = [list(range(s, min(s + per, n_cols))) for s in range(0, n_cols, per)] or [[]]
    longest = max((len(str(c)) for c in R.columns), default=0)  # the upright labels need room below
    label_h = 0.5 + 0.09 * longest
    width = max(1.0 + 0.7 * min(n_cols, per), 4.0) + 0.1 * max((len(str(i)) for i in R.index), default=0)
    panel_h = 0.6 + 0.45 * n_rows + label_h
    fig, axes = plt.subplots(
        len(panels), 1, figsize=(width + 1.2, panel_h * len(panels) + 0.4), squeeze=False, layout="constrained"
    )
    tested = np.isfinite(P.to_numpy(float)).any()  # no p-values: no stars to explain
    im = None
    for ax, cols in zip(axes[:, 0], panels):
        sub = R.iloc[:, cols].to_numpy(float)
        # every panel as wide as a full one: the same cell size on every panel
        im = ax.imshow(
            sub, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto", extent=(-0.5, len(cols) - 0.5, n_rows - 0.5, -0.5)
        )
        ax.set_xlim(-0.5, max(len(cols), HEATMAP_PANEL_COLUMNS if len(panels) > 1 else len(cols)) - 0.5)
        ax.set_xticks(range(len(cols)), [str(R.columns[j]) for j in cols], rotation=90, fontsize=9)
        ax.set_yticks(range(n_rows), [str(i) for i in R.index], fontsize=9)
        for spine in ("top", "right"):
            ax.spines[spine].set_visible(False)
        for i in range(n_rows):
            for jj, j in enumerate(cols):
                v = R.iat[i, j]
                if np.isfinite(v):
                    star = "*" if np.isfinite(P.iat[i, j]) and P.iat[i, j] < alpha else ""
                    ax.text(
                        jj,
                        i,
                        f"{v:.2f}{star}",
                        ha="center",
                        va="center",
                        fontsize=7.5,
                        color="white" if abs(v) > 0.6 else "black",
                    )
    fig.colorbar(
        im,
        ax=list(axes[:, 0]),
        label="correlation coefficient (-)",
        fraction=0.04,
        pad=0.02,
        shrink=min(1.0, 4.0 / (panel_h * len(panels))),
    )
    more = f", columns in {len(panels)} panels" if len(panels) > 1 else ""
    axes[0, 0].set_title((f"{title}  (* p < {alpha:g})" if tested else title) + more, fontsize=10)
    return _save(fig, path_stem, tight=False, declutter=False, svg_text=True)


def optimisation_history(its, path_stem):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    k = its["iteration"].to_numpy()
    ax.plot(k, its["predicted_objective"], "o--", label="predicted (metamodel)")
    ax.plot(k, its["computed_objective"], "s-", label="computed (verification run)")
    if "best_objective" in its:
        ax.plot(k, its["best_objective"], "k:", label="best run so far")
    ax.set_xlabel("iteration (-)")
    ax.set_ylabel("objective (-)")
    if np.all(its["computed_objective"].dropna() > 0) and len(its["computed_objective"].dropna()):
        ax.set_yscale("log")
    ax.legend()
    ax.grid(alpha=0.3)
    return _save(fig, path_stem)


def parameter_trajectories(its, names, path_stem, units=None):
    """Optimum per iteration with the region of interest as a band (the domain reduction);
    ``units``: {parameter: unit} for the axis labels."""
    units = units or {}
    plt = _plt()
    fig, axes = plt.subplots(len(names), 1, figsize=(6, 1.8 * len(names) + 0.5), sharex=True, squeeze=False)
    k = its["iteration"].to_numpy()
    for ax, n in zip(axes[:, 0], names):
        ax.fill_between(k, its[f"lower_{n}"], its[f"upper_{n}"], alpha=0.25, step="mid", label="region")
        if n in its:
            ax.plot(k, its[n], "o-", label="optimum")
        ax.set_ylabel(f"{n} ({units[n]})" if units.get(n) else n)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("iteration (-)")
    return _save(fig, path_stem)


@dataclass(frozen=True)
class PlotFile:
    """Where a plot goes: ``<stem>.png`` and, beside it, a vector file per extension of
    ``vector`` (``analysis.plot_files``: pdf, svg)."""

    stem: Path
    vector: tuple = ()


class Plot(str):
    """The PNG's path of a saved plot; ``svg``: the same plot as inline SVG whose points carry
    hover text (``<title>``), for the report, or ``None``."""

    svg: str | None = None


def _save(fig, target, hover: dict | None = None, tight: bool = True, declutter: bool = True, svg_text: bool = False):
    """Save ``fig`` to a :class:`PlotFile` (or a bare path stem: PNG only); returns the PNG's
    path as a :class:`Plot`.  ``hover``: ``{gid: [text per point]}`` of scatter collections
    (``set_gid``); the plot then also comes as SVG with that text on each point.  ``declutter``:
    thin out crowded tick labels (no: a plot whose every label counts sizes itself to them).
    ``svg_text``: the plot also as SVG whose labels are text (``<text>``: found, selected and
    measured in the page) rather than glyph outlines."""
    target = target if isinstance(target, PlotFile) else PlotFile(Path(target))
    if tight:
        fig.tight_layout()
    for _ in range(3 if declutter else 0):  # a new layout may crowd labels the last one spaced
        if not (_declutter(fig) and tight):
            break
        fig.tight_layout()
    png = Plot(f"{target.stem}.png")
    fig.savefig(png, dpi=110)
    for ext in target.vector:
        fig.savefig(f"{target.stem}.{ext}")
    if hover or svg_text:
        png.svg = _svg_with_hover(fig, hover or {}, svg_text)
    _plt().close(fig)
    return png


def overlapping_tick_labels(fig) -> list[tuple[str, str]]:
    """The pairs of tick labels of one axis of ``fig`` whose boxes overlap as drawn (texts)."""
    if not hasattr(fig.canvas, "get_renderer"):  # a closed figure: drawn again off screen
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)
    renderer = fig.canvas.get_renderer()
    pairs = []
    for _axis, labels in _drawn_tick_labels(fig):
        boxes = [t.get_window_extent(renderer).expanded(0.98, 0.98) for t in labels]
        pairs += [
            (labels[i].get_text(), labels[j].get_text())
            for i in range(len(boxes))
            for j in range(i + 1, len(boxes))
            if boxes[i].overlaps(boxes[j])
        ]
    return pairs


def _drawn_tick_labels(fig):
    """(axis, its visible non-empty major tick labels inside the view) for every axis of ``fig``."""
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for axis in (ax.xaxis, ax.yaxis):
            axis.get_majorticklabels()  # places the ticks for the current limits
            locs = axis.get_majorticklocs()
            lo, hi = sorted(axis.get_view_interval())
            tol = 1e-9 * (hi - lo)
            labels = [
                tick.label1 for tick, loc in zip(axis.get_major_ticks(len(locs)), locs) if lo - tol <= loc <= hi + tol
            ]
            yield axis, [t for t in labels if t.get_visible() and t.get_text()]


def _declutter(fig) -> bool:
    """Make the tick labels of every axis of ``fig`` stand apart: rotate crowded x labels by 45°,
    then show every second (third, ...) label until none overlaps.  True when it changed a label."""
    renderer = fig.canvas.get_renderer()
    changed = False
    for axis, labels in _drawn_tick_labels(fig):

        def crowded(shown):
            boxes = [t.get_window_extent(renderer) for t in shown]
            return any(a.overlaps(b) for a, b in zip(boxes, boxes[1:]))

        if len(labels) < 2 or not crowded(labels):
            continue
        changed = True
        if axis.axis_name == "x" and all(t.get_rotation() == 0 for t in labels):
            for t in labels:
                t.set_rotation(45)
                t.set_horizontalalignment("right")
                t.set_rotation_mode("anchor")
            if not crowded(labels):
                continue
        step = 2
        while step < len(labels) and crowded(labels[::step]):
            step += 1
        for i, t in enumerate(labels):
            t.set_visible(i % step == 0)
    return changed


def _svg_with_hover(fig, hover: dict, text: bool = False) -> str:
    """``fig`` as SVG text in which the i-th marker of the collection with id ``gid`` has the
    i-th text of ``hover[gid]`` as its ``<title>`` (the browser shows it on hover; no script);
    ``text``: labels as ``<text>`` elements."""
    import io
    import xml.etree.ElementTree as ET

    import matplotlib

    ns = "http://www.w3.org/2000/svg"
    ET.register_namespace("", ns)
    ET.register_namespace("xlink", "http://www.w3.org/1999/xlink")
    buf = io.StringIO()
    with matplotlib.rc_context({"svg.fonttype": "none" if text else "path"}):
        fig.savefig(buf, format="svg")
    root = ET.fromstring(buf.getvalue().split("?>", 1)[-1])
    parents = {c: p for p in root.iter() for c in p}
    for gid, texts in hover.items():
        group = next((e for e in root.iter() if e.get("id") == gid), None)
        if group is None:
            continue
        defined = {e for d in group.iter(f"{{{ns}}}defs") for e in d.iter()}  # marker shapes, not points
        marks = [e for e in group.iter() if e.tag in (f"{{{ns}}}use", f"{{{ns}}}path") and e not in defined]
        for mark, text in zip(marks, texts):
            wrapper = ET.Element(f"{{{ns}}}g", {"class": "point"})
            ET.SubElement(wrapper, f"{{{ns}}}title").text = text
            parent = parents[mark]
            parent.insert(list(parent).index(mark), wrapper)
            parent.remove(mark)
            wrapper.append(mark)
    root.set("style", "max-width:100%;height:auto")
    return ET.tostring(root, encoding="unicode")


def _grid(n, width=3.4, height=2.8):
    plt = _plt()
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols + 0.4, height * rows + 0.4), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, axes.ravel()[:n]


def accuracy_scatter(table, path_stem, units=None, labels=None):
    """Predicted (final surfaces, and leave-one-out where known) against computed, one panel per
    response and objective term, with the 1:1 line and R² of the fitted values.  ``labels``:
    hover text per run id (the run and its parameters)."""
    units, labels = units or {}, labels or {}
    outputs = list(dict.fromkeys(table["output"]))
    fig, axes = _grid(len(outputs))
    hover = {}
    for k, (ax, name) in enumerate(zip(axes, outputs)):
        t = table[table["output"] == name]
        c, p = t["computed"].to_numpy(float), t["predicted"].to_numpy(float)
        pts = ax.scatter(c, p, s=16, label="fitted")
        pts.set_gid(f"accuracy-{k}")
        hover[f"accuracy-{k}"] = [
            f"{labels.get(int(r), f'run {int(r)}')}; computed {cv:.4g}, predicted {pv:.4g}"
            for r, cv, pv in zip(t["run"], c, p)
        ]
        if t["loo_predicted"].notna().any():
            ax.plot(c, t["loo_predicted"], "x", ms=4, label="leave-one-out")
        lo, hi = np.nanmin(np.r_[c, p]), np.nanmax(np.r_[c, p])
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
        ss = np.sum((c - c.mean()) ** 2)
        r2 = 1 - np.sum((c - p) ** 2) / ss if ss > 0 else np.nan
        ax.set_title(f"{name}  (R² {r2:.3f})", fontsize=9)
        unit = "-" if t["kind"].iloc[0] == "term" else units.get(name)
        ax.set_xlabel(f"computed ({unit})" if unit else "computed")
        ax.set_ylabel(f"predicted ({unit})" if unit else "predicted")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    return _save(fig, path_stem, hover)


def scatter_matrix(runs, columns, path_stem, labels=None, max_columns: int = 8, hover: bool = False, front=None):
    """LS-OPT Viewer's scatter matrix: every pair of parameters and responses (lower triangle),
    each run a point coloured by its objective (log scale when it spans decades), histograms on
    the diagonal; at most ``max_columns`` columns.  ``hover``: as SVG with the run and its
    parameters on every point (a second of drawing for a 6 × 6 matrix; the report's surface plot
    carries them instead).  ``front``: the run ids of a Pareto front — the points are then
    coloured by non-dominance (the front red, the rest grey) instead of by one objective."""
    plt = _plt()
    from matplotlib.colors import LogNorm, Normalize

    cols = list(columns)[:max_columns]
    n = len(cols)
    if front is not None:
        on_front = runs["run"].isin(list(front)).to_numpy()
        order = np.argsort(on_front, kind="stable")  # the front drawn last, on top
        runs, on_front = runs.iloc[order], on_front[order]
        colour = np.where(on_front, "tab:red", "0.65")
    else:
        f = runs["objective"].to_numpy(float)
        positive = np.isfinite(f) & (f > 0)
        norm = (
            LogNorm(f[positive].min(), f[positive].max())
            if positive.all() and f.max() > 100 * f.min()
            else Normalize(np.nanmin(f), np.nanmax(f))
        )
    fig, axes = plt.subplots(n, n, figsize=(1.45 * n + 1.0, 1.45 * n), squeeze=False)
    texts = [labels.get(int(r), f"run {int(r)}") if labels else f"run {int(r)}" for r in runs["run"]]
    hover_text, sc = {}, None
    for i, yi in enumerate(cols):
        for j, xj in enumerate(cols):
            ax = axes[i, j]
            if j > i:
                ax.set_visible(False)
                continue
            if i == j:
                ax.hist(runs[xj].to_numpy(float), bins=15, color="#8aa")
            else:
                sc = (
                    ax.scatter(runs[xj], runs[yi], c=colour, s=9)
                    if front is not None
                    else ax.scatter(runs[xj], runs[yi], c=f, norm=norm, cmap="viridis_r", s=9)
                )
                sc.set_gid(f"matrix-{i}-{j}")
                hover_text[f"matrix-{i}-{j}"] = texts
            ax.tick_params(labelsize=6)
            if i == n - 1:
                ax.set_xlabel(xj, fontsize=8)
            else:
                ax.set_xticklabels([])
            if j == 0:
                ax.set_ylabel(yi, fontsize=8)
            elif i != j:
                ax.set_yticklabels([])
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.07, top=0.98, wspace=0.12, hspace=0.12)
    if sc is not None and front is not None:
        from matplotlib.lines import Line2D

        fig.legend(
            [Line2D([], [], ls="", marker="o", color=c) for c in ("tab:red", "0.65")],
            [f"Pareto front ({int(on_front.sum())} runs)", f"dominated ({int((~on_front).sum())} runs)"],
            loc="upper right",
            bbox_to_anchor=(0.98, 0.95),
            fontsize=9,
        )
    elif sc is not None:  # in the empty upper right triangle
        fig.colorbar(sc, cax=fig.add_axes([0.82, 0.58, 0.025, 0.34]), label="objective")
    return _save(fig, path_stem, hover_text if hover else None, tight=False)


def surface_map(table, runs, path_stem, labels=None, units=None):
    """The final metamodel's objective over two parameters (contours), the others fixed at the
    best run's values, with every successful run at its place (coloured by its computed
    objective) and the best run marked.  Hover: the run and its parameters."""
    plt = _plt()
    (a, b), units = table["names"], units or {}
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    z = np.asarray(table["z"], float)
    cs = ax.contourf(table["x"], table["y"], z, levels=20, cmap="viridis_r")
    ax.contour(table["x"], table["y"], z, levels=10, colors="k", linewidths=0.4)
    fig.colorbar(cs, ax=ax, label="predicted objective")
    pts = ax.scatter(runs[a], runs[b], c="w", edgecolors="k", s=18, label="runs")
    pts.set_gid("surface-runs")
    best = runs.loc[runs["objective"].idxmin()]
    ax.plot(best[a], best[b], "r*", ms=14, label="best run")
    ax.set_xlim(table["x"][0], table["x"][-1])
    ax.set_ylim(table["y"][0], table["y"][-1])
    ax.set_xlabel(f"{a} ({units[a]})" if units.get(a) else a)
    ax.set_ylabel(f"{b} ({units[b]})" if units.get(b) else b)
    fixed = ", ".join(f"{k} = {v:.4g}" for k, v in table["fixed"].items())
    ax.set_title("final metamodel's objective" + (f" at {fixed}" if fixed else ""), fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    texts = [labels.get(int(r), f"run {int(r)}") if labels else f"run {int(r)}" for r in runs["run"]]
    return _save(fig, path_stem, {"surface-runs": texts})


def fit_history(fits, path_stem):
    """R² and PRESS RMSE of every surface per iteration (``fits``: {iteration: {name: {r2, press_rmse}}})."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4))
    names = list(dict.fromkeys(n for f in fits.values() for n in f))
    k = sorted(fits)
    press = []
    for n in names:
        a1.plot(k, [fits[i].get(n, {}).get("r2", np.nan) for i in k], "o-", ms=3, label=n)
        p = [fits[i].get(n, {}).get("press_rmse", np.nan) for i in k]
        a2.plot(k, p, "o-", ms=3, label=n)
        press += p
    a1.set_ylabel("R² of the fit (-)")
    a2.set_ylabel("PRESS RMSE (in the output's unit)")
    # an exact fit (PRESS 0 everywhere) has nothing to log-scale
    if np.nanmax(np.r_[np.array(press, dtype=float), 0.0]) > 0:
        a2.set_yscale("log")
    for a in (a1, a2):
        a.set_xlabel("iteration (-)")
        a.grid(alpha=0.3)
    if len(names) <= 12:
        a1.legend(fontsize=7)
    else:  # a legend of hundreds of surfaces hides the plot
        a1.set_title(f"{len(names)} surfaces", fontsize=9)
    return _save(fig, path_stem)


def curve_bundles(bundles, labels, path_stem):
    """Every run's history (grey), the best run's (red) and the target (black) with CORA's inner
    and outer corridors, one panel per curve term; ``labels``: {response: y-axis label}."""
    fig, axes = _grid(len(bundles), 4.2, 3.0)
    for ax, (name, b) in zip(axes, bundles.items()):
        t, y = b["t"], b["target"]
        ax.fill_between(t, y - b["outer"], y + b["outer"], color="tab:orange", alpha=0.15, label="CORA outer")
        ax.fill_between(t, y - b["inner"], y + b["inner"], color="tab:green", alpha=0.25, label="CORA inner")
        for row in b["runs"]:
            ax.plot(t, row, color="0.6", lw=0.5, alpha=0.5)
        ax.plot(t, y, "k-", lw=1.5, label="target")
        if b["best"] is not None:
            ax.plot(t, b["best"], "r-", lw=1.2, label="best run")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(labels.get(b["response"], b["response"]), fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    return _save(fig, path_stem)


def objective_profiles(profiles, best, intervals, path_stem, units=None):
    """One panel per parameter: the lowest objective of the runs per bin of its range (the
    profile), the best run's value of it (red) and its confidence interval (shaded) when known."""
    names = list(dict.fromkeys(profiles["parameter"]))
    units = units or {}
    fig, axes = _grid(len(names))
    for ax, n in zip(axes, names):
        p = profiles[profiles["parameter"] == n]
        mid = 0.5 * (p["bin_lower"].to_numpy(float) + p["bin_upper"].to_numpy(float))
        ax.plot(mid, p["best_objective"], "o-", ms=3)
        if intervals is not None and n in intervals:
            ax.axvspan(*intervals[n], color="tab:green", alpha=0.2, label="95 % interval")
        if best is not None and isinstance(best.get(n), (int, float)):
            ax.axvline(best[n], color="tab:red", lw=1, label="best run")
        ax.set_xlabel(f"{n} ({units[n]})" if units.get(n) else n)
        ax.set_ylabel("lowest objective in the bin (-)")
        ax.grid(alpha=0.3)
    if axes[0].get_legend_handles_labels()[0]:  # no best run and no interval: nothing to name
        axes[0].legend(fontsize=7)
    return _save(fig, path_stem)


def anova_bars(table, path_stem):
    """|t| of every linear coefficient, per response; significant ones dark (ANOVA, Fig. 4.4's companion)."""
    responses = list(dict.fromkeys(table["response"]))
    fig, axes = _grid(len(responses), 3.2, 2.8)
    for ax, r in zip(axes, responses):
        t = table[table["response"] == r]
        colors = ["tab:blue" if s else "lightsteelblue" for s in t["significant"]]
        ax.bar(range(len(t)), np.abs(t["t_value"].to_numpy(float)), color=colors)
        ax.set_xticks(range(len(t)), t["parameter"], rotation=45, ha="right", fontsize=8)
        ax.set_title(r, fontsize=9)
        ax.set_ylabel("|t| of the linear coefficient (-)", fontsize=8)
    return _save(fig, path_stem)


def sensitivity_bars(table, path_stem):
    """One chart of the Sobol indices: a cell per response (rows) and parameter (columns), its
    colour and first number the total index ST, the first-order index S1 in parentheses."""
    plt = _plt()
    responses = list(dict.fromkeys(table["response"]))
    params = list(dict.fromkeys(table["parameter"]))
    st = table.pivot(index="response", columns="parameter", values="ST").reindex(index=responses, columns=params)
    s1 = table.pivot(index="response", columns="parameter", values="S1").reindex(index=responses, columns=params)
    fig, ax = plt.subplots(figsize=(2.0 + 1.1 * len(params), 1.2 + 0.45 * len(responses)))
    im = ax.imshow(st.to_numpy(float), cmap="Blues", vmin=0, vmax=1, aspect="auto")
    ax.set_xticks(range(len(params)), params, rotation=30, ha="right")
    ax.set_yticks(range(len(responses)), responses)
    for i in range(len(responses)):
        for j in range(len(params)):
            v, w = st.iat[i, j], s1.iat[i, j]
            if np.isfinite(v):
                ax.text(
                    j,
                    i,
                    f"{v:.2f} ({w:.2f})",
                    ha="center",
                    va="center",
                    fontsize=8,
                    color="white" if v > 0.6 else "black",
                )
    fig.colorbar(im, ax=ax, label="total Sobol index ST (-)")
    ax.set_title("Sobol indices on the final metamodels: ST (S1)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path_stem)


def best_so_far(curves, x, reference, path_stem, label=None):
    """Median (and quartile band) over seeds of the best noise-free objective so far, per method,
    against evaluations or rounds (``x``: ``evaluation`` | ``round``); the gap to ``reference``
    on a log axis when it is known.  ``label``: what ``best`` is when it is no objective
    (``"hypervolume"``: higher is better)."""
    from pathlib import Path

    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    for method, g in curves.groupby("method", sort=False):
        per = g.groupby([x, "seed"])["best"]
        per = (per.max() if label else per.min()).unstack()  # rows: x, columns: seeds
        per = per.ffill()
        y = per - reference if reference is not None else per
        if reference is not None:
            y = y.clip(lower=1e-12 * max(abs(reference), 1.0))
        med, q1, q3 = y.median(axis=1), y.quantile(0.25, axis=1), y.quantile(0.75, axis=1)
        (line,) = ax.plot(per.index, med, label=method)
        ax.fill_between(per.index, q1, q3, color=line.get_color(), alpha=0.15)
    ax.set_xlabel("evaluations (-)" if x == "evaluation" else "rounds = sequential batches (-)")
    ax.set_ylabel(
        f"{label} (-)" if label else "best objective − reference (-)" if reference is not None else "best objective (-)"
    )
    if reference is not None:
        ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return Path(_save(fig, path_stem))


def tradeoff(runs, objectives, front, its, path_stem, labels=None, knee=None):
    """Several objectives: every successful run coloured by its iteration, the computed Pareto
    front joined up, and the front's hypervolume per iteration (two objectives: one panel, more: a
    scatter matrix of them).  Two objectives: hover a run for its parameters (``labels``);
    ``knee``: the knee run's id, marked."""
    plt = _plt()
    names = [o.name for o in objectives]
    ok = runs[runs["status"] == "ok"]
    m = len(names)
    hover = None
    if m == 2:
        fig, (ax, axh) = plt.subplots(1, 2, figsize=(9.5, 4), gridspec_kw={"width_ratios": [2, 1]})
        sc = ax.scatter(ok[names[0]], ok[names[1]], c=ok["iteration"], cmap="viridis", s=14, alpha=0.8)
        sc.set_gid("tradeoff-runs")
        hover = {
            "tradeoff-runs": [
                (labels or {}).get(int(r), f"run {int(r)}") + f"; {names[0]} {a:.4g}, {names[1]} {b:.4g}"
                for r, a, b in zip(ok["run"], ok[names[0]], ok[names[1]])
            ]
        }
        f = front.sort_values(names[0])
        ax.plot(f[names[0]], f[names[1]], "r.-", label=f"Pareto front ({len(f)} runs)")
        k = f[f["run"] == knee]
        if len(k):
            ax.plot(k[names[0]], k[names[1]], "k*", ms=12, mfc="gold", label=f"knee (run {int(knee)})")
        for a, o in zip((ax.set_xlabel, ax.set_ylabel), objectives):
            a(f"{o.name} ({o.goal})")
        ax.legend(fontsize=8)
        fig.colorbar(sc, ax=ax, label="iteration (-)")
        ax.grid(alpha=0.3)
    else:
        fig, axes = plt.subplots(
            m, m + 1, figsize=(2.6 * (m + 1), 2.4 * m), squeeze=False, gridspec_kw={"width_ratios": [1] * m + [1.2]}
        )
        for i in range(m):
            for j in range(m):
                ax = axes[i, j]
                if i == j:
                    ax.hist(ok[names[i]], bins=20, color="grey")
                else:
                    ax.scatter(ok[names[j]], ok[names[i]], c=ok["iteration"], cmap="viridis", s=6, alpha=0.7)
                    ax.scatter(front[names[j]], front[names[i]], c="red", s=10)
                if i == m - 1:
                    ax.set_xlabel(names[j])
                if j == 0:
                    ax.set_ylabel(names[i])
        for i in range(1, m):
            axes[i, m].set_visible(False)
        axh = axes[0, m]
    if "hypervolume" in its:
        axh.plot(its["iteration"], its["hypervolume"], "o-")
    axh.set_xlabel("iteration (-)")
    axh.set_ylabel("hypervolume (-)")
    axh.grid(alpha=0.3)
    return _save(fig, path_stem, hover)


def response_histograms(hist, stats, bounds, path_stem, units=None):
    """Monte Carlo histograms, one panel per response: the samples' density, the mean (solid) and
    the 5 % / 95 % quantiles (dotted), each constraint bound in red.  ``bounds``: [(response,
    threshold, side)]."""
    units = units or {}
    names = list(dict.fromkeys(hist["response"]))
    fig, axes = _grid(len(names), 3.4, 2.6)
    for ax, name in zip(axes, names):
        h = hist[hist["response"] == name]
        width = (h["upper"] - h["lower"]).to_numpy(float)
        ax.bar(h["lower"], h["count"] / max(h["count"].sum(), 1) / width, width=width, align="edge", color="#8aa")
        s = stats[stats["response"] == name].iloc[0]
        ax.axvline(s["mean"], color="k", lw=1)
        for q in ("q05", "q95"):
            ax.axvline(s[q], color="k", lw=0.8, ls=":")
        for response, threshold, side in bounds:
            if response == name:
                ax.axvline(threshold, color="tab:red", lw=1.2)
                ax.annotate(
                    "limit",
                    (threshold, 0.95),
                    xycoords=("data", "axes fraction"),
                    color="tab:red",
                    fontsize=7,
                    ha="right" if side == "upper" else "left",
                )
        ax.set_xlabel(f"{name} ({units[name]})" if units.get(name) else name)
        ax.set_ylabel("density")
        ax.grid(alpha=0.3)
    return _save(fig, path_stem)


def contribution_bars(table, path_stem):
    """LS-OPT's stochastic contribution: per response a bar split into each variable's share of
    the variance (first-order Sobol index S1 under the declared distributions) and, grey, the
    share of interactions (1 − Σ S1)."""
    plt = _plt()
    responses = list(dict.fromkeys(table["response"]))
    params = list(dict.fromkeys(table["parameter"]))
    s1 = table.pivot(index="response", columns="parameter", values="S1").reindex(index=responses, columns=params)
    S = np.clip(s1.to_numpy(float), 0, 1)
    fig, ax = plt.subplots(figsize=(7.5, 1.0 + 0.45 * len(responses)))
    left = np.zeros(len(responses))
    colours = plt.get_cmap("tab10")
    for j, p in enumerate(params):
        ax.barh(range(len(responses)), S[:, j], left=left, color=colours(j % 10), label=p)
        left += S[:, j]
    ax.barh(range(len(responses)), np.clip(1 - left, 0, 1), left=left, color="#ccc", label="interactions")
    ax.set_yticks(range(len(responses)), responses)
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of the response's variance (-)")
    ax.invert_yaxis()
    ax.legend(fontsize=7, ncol=min(len(params) + 1, 5), loc="lower center", bbox_to_anchor=(0.5, 1.0))
    return _save(fig, path_stem)
