"""Plots of a study (matplotlib, Agg backend), saved as PNG and PDF under ``plots/``."""
from __future__ import annotations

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
    ax.set_xlabel("iteration (-)")
    ax.set_ylabel("objective (-)")
    if np.all(its["computed_objective"].dropna() > 0) and len(its["computed_objective"].dropna()):
        ax.set_yscale("log")
    ax.legend()
    ax.grid(alpha=0.3)
    return _save(fig, path_stem)


def parameter_trajectories(its, names, path_stem):
    """Optimum per iteration with the region of interest as a band (the domain reduction)."""
    plt = _plt()
    fig, axes = plt.subplots(len(names), 1, figsize=(6, 1.8 * len(names) + 0.5), sharex=True, squeeze=False)
    k = its["iteration"].to_numpy()
    for ax, n in zip(axes[:, 0], names):
        ax.fill_between(k, its[f"lower_{n}"], its[f"upper_{n}"], alpha=0.25, step="mid", label="region")
        if n in its:
            ax.plot(k, its[n], "o-", label="optimum")
        ax.set_ylabel(n)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("iteration (-)")
    return _save(fig, path_stem)


def _save(fig, path_stem):
    fig.tight_layout()
    png = f"{path_stem}.png"
    fig.savefig(png, dpi=110)
    fig.savefig(f"{path_stem}.pdf")
    _plt().close(fig)
    return png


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


def best_so_far(curves, x, reference, path_stem):
    """Median (and quartile band) over seeds of the best noise-free objective so far, per method,
    against evaluations or rounds (``x``: ``evaluation`` | ``round``); the gap to ``reference``
    on a log axis when it is known."""
    from pathlib import Path
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    for method, g in curves.groupby("method", sort=False):
        per = g.groupby([x, "seed"])["best"].min().unstack()          # rows: x, columns: seeds
        per = per.ffill()
        y = per - reference if reference is not None else per
        if reference is not None:
            y = y.clip(lower=1e-12 * max(abs(reference), 1.0))
        med, q1, q3 = y.median(axis=1), y.quantile(0.25, axis=1), y.quantile(0.75, axis=1)
        line, = ax.plot(per.index, med, label=method)
        ax.fill_between(per.index, q1, q3, color=line.get_color(), alpha=0.15)
    ax.set_xlabel("evaluations (-)" if x == "evaluation" else "rounds = sequential batches (-)")
    ax.set_ylabel("best objective − reference (-)" if reference is not None else "best objective (-)")
    if reference is not None:
        ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return Path(_save(fig, path_stem))
