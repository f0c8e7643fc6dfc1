"""The report's sections of a ``bayes`` study: the posterior's pair (corner) plot with each
marginal's 95 % credible interval, the summary with its diagnostics (R-hat, ESS), and the
posterior predictive bands of every curve against its target (the curves of a ``predict`` case
marked: they were not in the likelihood)."""

from __future__ import annotations

import numpy as np

from . import plots

#: draws shown in the pair plot (thinned evenly; the statistics use all of them)
CORNER_POINTS = 4000


def posterior_sections(tables, study, plot_file, embed, table) -> list:
    """``[(title, html)]``; ``embed`` and ``table`` are the report's PNG and table writers."""
    s, draws = tables.get("posterior_summary"), tables.get("posterior")
    if s is None or draws is None or s.empty:
        return []
    names = list(s["parameter"])
    truth = (study.spec.benchmark.truth if study.spec.benchmark is not None else {}) or {}
    out = [
        (
            "Posterior of the parameters",
            "<p>Samples of the posterior (after burn-in): each parameter's marginal with its 95 % credible "
            "interval (dashed) and median, pairs below"
            + (", the truth in red" if truth else "")
            + ". R-hat (each walker a chain) and the bulk and tail effective sample sizes are ArviZ's; "
            "MAP: the highest-posterior draw.</p>"
            + embed(corner(draws[names].to_numpy(float), names, s, truth, plot_file("posterior_corner")))
            + table(s.round(6)),
        )
    ]
    bands = tables.get("posterior_bands")
    if bands is not None and not bands.empty:
        out.append(
            (
                "Posterior predictive bands",
                "<p>Posterior draws run through the model: the model curve's 95 % band (dark), a new "
                "measurement's (light: the model plus the noise), the median (blue), the target (black).  "
                "Curves marked "
                "<em>predicted</em> belong to load cases left out of the likelihood.</p>"
                + embed(band_plot(bands, plot_file("posterior_bands"))),
            )
        )
    return out


def corner(X, names, s, truth, target):
    """Pair plot of the draws ``X`` (draws x n)."""
    plt = plots._plt()
    n = len(names)
    step = max(1, len(X) // CORNER_POINTS)
    Xs = X[::step]
    fig, axes = plt.subplots(n, n, figsize=(2.2 * n + 0.6, 2.2 * n + 0.6), squeeze=False)
    for i in range(n):
        for j in range(n):
            ax = axes[i, j]
            if j > i:
                ax.axis("off")
                continue
            if i == j:
                ax.hist(X[:, i], bins=40, color="0.6")
                row = s.iloc[i]
                for q, style in (("q2.5", "--"), ("q50", "-"), ("q97.5", "--")):
                    ax.axvline(row[q], color="tab:blue", ls=style, lw=1)
                if names[i] in truth:
                    ax.axvline(truth[names[i]], color="red", lw=1)
                ax.set_yticks([])
            else:
                ax.scatter(Xs[:, j], Xs[:, i], s=2, alpha=0.3, color="0.3", rasterized=True)
                if names[i] in truth and names[j] in truth:
                    ax.plot(truth[names[j]], truth[names[i]], "r+", ms=10)
                ax.set_ylabel(names[i] if j == 0 else "")
            ax.set_xlabel(names[j] if i == n - 1 else "")
    return plots._save(fig, target)


def band_plot(bands, target):
    """Per curve term a panel: the model's and the predictive 95 % bands over the target."""
    plt = plots._plt()
    terms = list(dict.fromkeys(bands["term"]))
    cols = min(3, len(terms))
    rows = int(np.ceil(len(terms) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax, term in zip(axes.ravel(), terms):
        b = bands[bands["term"] == term]
        t = b["time"].to_numpy(float)
        ax.fill_between(t, b["predictive_q2.5"], b["predictive_q97.5"], color="tab:blue", alpha=0.2, lw=0)
        ax.fill_between(t, b["model_q2.5"], b["model_q97.5"], color="tab:blue", alpha=0.5, lw=0)
        ax.plot(t, b["model_q50"], color="tab:blue", lw=1)
        ax.plot(t, b["target"], color="black", lw=0.8)
        predicted = not bool(b["in_likelihood"].iloc[0])
        ax.set_title(f"{b['response'].iloc[0]}" + (" (predicted)" if predicted else ""), fontsize=9)
        ax.set_xlabel("time (s)")
    for ax in axes.ravel()[len(terms) :]:
        ax.axis("off")
    return plots._save(fig, target)
