"""Plots of a study (matplotlib, Agg backend), saved as PNG (and PDF / SVG) under ``plots/``."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def correlation_heatmap(R, P, path_stem, title, alpha=0.05):
    """Heatmap of a correlation matrix like Fig. 4.4 of the thesis; significant cells marked *."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(1.0 + 0.75 * R.shape[1], 1.2 + 0.6 * R.shape[0]))
    im = ax.imshow(R.to_numpy(float), cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
    ax.set_xticks(range(R.shape[1]), R.columns, rotation=45, ha="right")
    ax.set_yticks(range(R.shape[0]), R.index)
    for i in range(R.shape[0]):
        for j in range(R.shape[1]):
            v = R.iat[i, j]
            if np.isfinite(v):
                star = "*" if np.isfinite(P.iat[i, j]) and P.iat[i, j] < alpha else ""
                ax.text(j, i, f"{v:.2f}{star}", ha="center", va="center", fontsize=8,
                        color="white" if abs(v) > 0.6 else "black")
    fig.colorbar(im, ax=ax, label="correlation coefficient (-)")
    ax.set_title(f"{title}  (* p < {alpha:g})")
    return _save(fig, path_stem)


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


def _save(fig, target):
    """Save ``fig`` to a :class:`PlotFile` (or a bare path stem: PNG only); returns the PNG's path."""
    target = target if isinstance(target, PlotFile) else PlotFile(Path(target))
    fig.tight_layout()
    png = f"{target.stem}.png"
    fig.savefig(png, dpi=110)
    for ext in target.vector:
        fig.savefig(f"{target.stem}.{ext}")
    _plt().close(fig)
    return png


def _grid(n, width=3.4, height=2.8):
    plt = _plt()
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols + 0.4, height * rows + 0.4), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, axes.ravel()[:n]


def accuracy_scatter(table, path_stem):
    """Predicted (final surfaces, and leave-one-out where known) against computed, one panel per
    response and objective term, with the 1:1 line and R² of the fitted values."""
    outputs = list(dict.fromkeys(table["output"]))
    fig, axes = _grid(len(outputs))
    for ax, name in zip(axes, outputs):
        t = table[table["output"] == name]
        c, p = t["computed"].to_numpy(float), t["predicted"].to_numpy(float)
        ax.plot(c, p, "o", ms=4, label="fitted")
        if t["loo_predicted"].notna().any():
            ax.plot(c, t["loo_predicted"], "x", ms=4, label="leave-one-out")
        lo, hi = np.nanmin(np.r_[c, p]), np.nanmax(np.r_[c, p])
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
        ss = np.sum((c - c.mean()) ** 2)
        r2 = 1 - np.sum((c - p) ** 2) / ss if ss > 0 else np.nan
        ax.set_title(f"{name}  (R² {r2:.3f})", fontsize=9)
        ax.set_xlabel("computed (-)" if t["kind"].iloc[0] == "term" else "computed (response units)")
        ax.set_ylabel("predicted")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    return _save(fig, path_stem)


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
    a2.set_ylabel("PRESS RMSE (response units)")
    if np.nanmax(np.r_[np.array(press, dtype=float), 0.0]) > 0:       # an exact fit (PRESS 0 everywhere) has nothing to log-scale
        a2.set_yscale("log")
    for a in (a1, a2):
        a.set_xlabel("iteration (-)")
        a.grid(alpha=0.3)
    a1.legend(fontsize=7)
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
    """Total (and first-order) Sobol index per parameter, one panel per response."""
    plt = _plt()
    responses = list(dict.fromkeys(table["response"]))
    fig, axes = plt.subplots(1, len(responses), figsize=(3.2 * len(responses) + 0.5, 3.2), squeeze=False)
    for ax, r in zip(axes[0], responses):
        t = table[table["response"] == r]
        x = np.arange(len(t))
        ax.bar(x - 0.2, t["ST"], 0.4, yerr=t["ST_conf"], label="total")
        ax.bar(x + 0.2, t["S1"], 0.4, yerr=t["S1_conf"], label="first order")
        ax.set_xticks(x, t["parameter"], rotation=45, ha="right")
        ax.set_title(r, fontsize=9)
        ax.set_ylim(0, 1.05)
    axes[0, 0].set_ylabel("Sobol index (-)")
    axes[0, 0].legend(fontsize=8)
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
        per = (per.max() if label else per.min()).unstack()            # rows: x, columns: seeds
        per = per.ffill()
        y = per - reference if reference is not None else per
        if reference is not None:
            y = y.clip(lower=1e-12 * max(abs(reference), 1.0))
        med, q1, q3 = y.median(axis=1), y.quantile(0.25, axis=1), y.quantile(0.75, axis=1)
        line, = ax.plot(per.index, med, label=method)
        ax.fill_between(per.index, q1, q3, color=line.get_color(), alpha=0.15)
    ax.set_xlabel("evaluations (-)" if x == "evaluation" else "rounds = sequential batches (-)")
    ax.set_ylabel(f"{label} (-)" if label else "best objective − reference (-)" if reference is not None
                  else "best objective (-)")
    if reference is not None:
        ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return Path(_save(fig, path_stem))


def tradeoff(runs, objectives, front, its, path_stem):
    """Several objectives: every successful run coloured by its iteration, the computed Pareto
    front joined up, and the front's hypervolume per iteration (two objectives: one panel, more: a
    scatter matrix of them)."""
    plt = _plt()
    names = [o.name for o in objectives]
    ok = runs[runs["status"] == "ok"]
    m = len(names)
    if m == 2:
        fig, (ax, axh) = plt.subplots(1, 2, figsize=(9.5, 4), gridspec_kw={"width_ratios": [2, 1]})
        sc = ax.scatter(ok[names[0]], ok[names[1]], c=ok["iteration"], cmap="viridis", s=14, alpha=0.8)
        f = front.sort_values(names[0])
        ax.plot(f[names[0]], f[names[1]], "r.-", label=f"Pareto front ({len(f)} runs)")
        for a, o in zip((ax.set_xlabel, ax.set_ylabel), objectives):
            a(f"{o.name} ({o.goal})")
        ax.legend(fontsize=8)
        fig.colorbar(sc, ax=ax, label="iteration (-)")
        ax.grid(alpha=0.3)
    else:
        fig, axes = plt.subplots(m, m + 1, figsize=(2.6 * (m + 1), 2.4 * m), squeeze=False,
                                 gridspec_kw={"width_ratios": [1] * m + [1.2]})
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
    return _save(fig, path_stem)
