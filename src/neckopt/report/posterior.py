"""The report's sections of a ``bayes`` study: the posterior's pair (corner) plot with each
marginal's 95 % credible interval, the summary with its diagnostics (R-hat, ESS), each marginal
with its credible interval beside the linearised (least-squares) interval of the analysis
(``confidence.csv``), and the posterior predictive bands of every curve against its target (the
curves of a ``predict`` case marked: they were not in the likelihood)."""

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
    ci = tables.get("confidence")
    if ci is not None and len(ci):
        level = float(ci["confidence"].iloc[0])
        out.append(
            (
                "Credible against linearised intervals",
                "<p>Each parameter's posterior marginal with its 95 % credible interval (blue band) and, "
                f"below it, the linearised {level * 100:g} % interval of least squares at the best fit "
                "(black: the analysis' confidence interval, from the Jacobian of history surfaces of the "
                "calibration runs)"
                + (", the truth in red" if truth else "")
                + ".  A linearised interval assumes the model linear in the parameters across it and "
                "knows nothing of the bounds; where they disagree, the posterior is the one to believe "
                "(it samples the nonlinear model, bounds and prior included).</p>"
                + embed(marginal_intervals(draws, s, ci, truth, plot_file("posterior_intervals")))
                + table(interval_table(s, ci, tables.get("identifiability"), level)),
            )
        )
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


def interval_table(s, ci, ident, level):
    """Per parameter: the posterior's mean ± sd and 95 % credible interval, the linearised
    interval, the ratio of their widths and (with the identifiability table) whether the
    linearised analysis calls it determined."""
    import pandas as pd

    from .card import interval_digits, significant

    lin = ci.set_index("parameter")
    det = ident.set_index("parameter")["determined"] if ident is not None and len(ident) else {}
    rows = []
    for r in s.to_dict("records"):
        name, q_lo, q_hi = r["parameter"], r["q2.5"], r["q97.5"]
        d = interval_digits(q_lo, q_hi)
        row = {
            "parameter": name,
            "posterior mean ± sd": f"{significant(r['mean'], d)} ± {significant(r['sd'], 3)}",
            "95 % credible": f"[{significant(q_lo, d)}, {significant(q_hi, d)}]",
        }
        if name in lin.index:
            lo, hi = float(lin.at[name, "lower"]), float(lin.at[name, "upper"])
            dl = interval_digits(lo, hi)
            row[f"linearised {level * 100:g} %"] = f"[{significant(lo, dl)}, {significant(hi, dl)}]"
            row["width credible / linearised"] = significant((q_hi - q_lo) / (hi - lo), 3) if hi > lo else "–"
        if name in det:
            row["linearised: determined"] = "yes" if bool(det[name]) else "no"
        rows.append(row)
    return pd.DataFrame(rows)


def marginal_intervals(draws, s, ci, truth, target):
    """Per parameter a panel: the marginal histogram, its 95 % credible interval and below it the
    linearised interval (clipped to the panel, an arrow where it runs beyond)."""
    plt = plots._plt()
    names = list(s["parameter"])
    lin = ci.set_index("parameter")
    cols = min(3, len(names))
    rows = int(np.ceil(len(names) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 2.8 * rows), squeeze=False)
    for ax, row in zip(axes.ravel(), s.to_dict("records")):
        name = row["parameter"]
        x = draws[name].to_numpy(float)
        counts, edges, _ = ax.hist(x, bins=40, density=True, color="0.7")
        top = float(counts.max()) if len(counts) else 1.0
        # the band over the histogram only (y from 0): the linearised interval is drawn below it
        ax.axvspan(
            row["q2.5"], row["q97.5"], ymin=0.25 / 1.30, color="tab:blue", alpha=0.2, lw=0, label="95 % credible"
        )
        ax.axvline(row["q50"], color="tab:blue", lw=1)
        lo_x, hi_x = edges[0], edges[-1]
        if name in lin.index:
            lo, hi = float(lin.at[name, "lower"]), float(lin.at[name, "upper"])
            value = float(lin.at[name, "value"])
            span = hi_x - lo_x
            lo_x, hi_x = min(lo_x, max(lo, lo_x - span)), max(hi_x, min(hi, hi_x + span))
            y = -0.12 * top
            ax.plot([max(lo, lo_x), min(hi, hi_x)], [y, y], color="black", lw=2, label="linearised")
            ax.plot([value], [y], "k|", ms=10)
            for end, edge, mark in ((lo, lo_x, "<"), (hi, hi_x, ">")):
                if (end < edge) if mark == "<" else (end > edge):
                    ax.plot([edge], [y], "k" + mark, ms=6)
        if name in truth:
            span = hi_x - lo_x
            lo_x, hi_x = min(lo_x, max(truth[name], lo_x - span)), max(hi_x, min(truth[name], hi_x + span))
            ax.axvline(truth[name], color="red", lw=1)
        ax.set_xlim(lo_x, hi_x)
        ax.set_ylim(-0.25 * top, 1.05 * top)
        ax.set_yticks([])
        ax.set_xlabel(name)
    axes.ravel()[0].legend(fontsize=7, loc="upper right")
    for ax in axes.ravel()[len(names) :]:
        ax.axis("off")
    return plots._save(fig, target)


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
