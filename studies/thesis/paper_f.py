"""Paper F: the nine real-world pulses of Table 3.1 on the passive and the active female model
with a head restraint at 56.3 mm (paper-f.yaml: one study, the nine pulses as load cases, a design
of experiments over the two models), then the thesis' comparisons with t-tests at the 0.05 level:
passive vs active over the nine crashes (paired), injured (3) vs uninjured (6) per model (Welch).

    python paper_f.py [--output results/thesis-paper-f]

Writes paper-f.csv (one row per crash and model: NIC max in the first 100 ms, peak head extension
relative to T1, peak retraction, head-restraint contact start and end, and the peaks the thesis
reports besides: head x-acceleration, head and T1 rotation, C1…C7 rotation relative to T1),
paper-f-ttests.csv, and paper-f-thesis.csv: every quantity section 4.5 of the thesis gives a
number for, the thesis' value beside the model's, whether the direction of the difference
(passive → active, uninjured → injured) is the thesis', and how firmly the model's crashes fix that
direction (the t-test's p and the share of bootstrap resamples that keep it).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

import neckopt

HERE = Path(__file__).resolve().parent
MEASURES = {"nic_100": "NIC max 0-100 ms (m²/s²)", "head_rot_max": "head extension rel. T1 (deg)",
            "retraction_max": "retraction (mm)", "hr_contact_start": "head-restraint contact start (ms)",
            "hr_contact_end": "head-restraint contact end (ms)",
            "hr_first_contact_end": "head-restraint first contact's end (ms)"}
LEVELS = [f"c{k}_t1_max" for k in range(1, 8)]
EXTRA = ["head_ax_max", "head_rot_y_max", "t1_rot_max", *LEVELS]
SCALE = {"head_rot_max": np.degrees(1.0), "retraction_max": 1e3, "hr_contact_start": 1e3, "hr_contact_end": 1e3,
         "hr_first_contact_end": 1e3,
         "head_rot_y_max": np.degrees(1.0), "t1_rot_max": np.degrees(1.0), **{k: np.degrees(1.0) for k in LEVELS}}

#: Section 4.5 of the thesis (VIVA+ 50F, the same nine pulses, head restraint at 56.3 mm): means over
#: the crashes as its text gives them — (quantity, column, comparison, thesis value 1, thesis value 2).
#: "passive → active" over the nine crashes; "uninjured → injured" on the active model.
THESIS = [
    ("NIC max 0-100 ms (m²/s²)", "nic_100", "passive → active", 7.86, 7.24),
    ("head rotation rel. T1 max (deg)", "head_rot_max", "passive → active", None, None),   # "reduced", no number
    ("head CG x-acceleration max (m/s²)", "head_ax_max", "passive → active", 121.14, 116.67),
    ("head-restraint contact start (ms)", "hr_contact_start", "passive → active", 71.0, 70.67),
    ("NIC max 0-100 ms (m²/s²)", "nic_100", "uninjured → injured", 7.03, 7.66),
    ("head rotation max (deg)", "head_rot_y_max", "uninjured → injured", 13.16, 11.56),
    ("T1 rotation max (deg)", "t1_rot_max", "uninjured → injured", 9.24, 10.06),
    ("head rotation rel. T1 max (deg)", "head_rot_max", "uninjured → injured", 3.64, 3.72),
    ("head-restraint contact start (ms)", "hr_contact_start", "uninjured → injured", 70.0, 72.0),
    # the thesis' contact ends before the rebound (142 ms): one contact, the first (not a later one in the rebound)
    ("head-restraint contact duration (ms)", "hr_first_contact_duration", "uninjured → injured", 80.0, 75.0),
]


def run_study(out):
    """The study, then one row per crash and model from its runs (``<case>.<measure>`` columns)."""
    neckopt.run_study(HERE / "paper-f.yaml", output=out / "study",
                      resume=(out / "study" / "neckopt.db").exists())       # a rerun continues
    runs = pd.read_csv(out / "study" / "runs.csv")
    crashes = pd.read_csv(HERE / "data" / "table-3-1.csv")
    rows = []
    for _, run in runs.iterrows():
        for _, crash in crashes.iterrows():
            case = crash["case"].replace("-", "_").lower()
            rows.append({**crash[["case", "outcome", "delta_v_kmh", "mean_g", "peak_g"]].to_dict(),
                         "model": "active" if run["active"] == 1 else "passive", "status": run["status"],
                         **{k: run[f"{case}.{k}"] * SCALE.get(k, 1.0) for k in [*MEASURES, *EXTRA]}})
    table = pd.DataFrame(rows)
    table["hr_contact_duration"] = table["hr_contact_end"] - table["hr_contact_start"]
    table["hr_first_contact_duration"] = table["hr_first_contact_end"] - table["hr_contact_start"]
    return table


#: bootstrap resamples for how firmly the model's crashes fix the direction of a difference
RESAMPLES = 10_000


def direction_evidence(x1, x2, paired: bool, seed: int = 0):
    """How firmly the crashes fix the sign of mean(x2) - mean(x1): the t-test's p (paired over the
    crashes, or Welch between the groups) and the fraction of bootstrap resamples (crashes drawn
    with replacement, within each group when unpaired) whose difference keeps the sign."""
    x1, x2 = np.asarray(x1, float), np.asarray(x2, float)
    rng = np.random.default_rng(seed)
    sign = np.sign(x2.mean() - x1.mean())
    if paired:
        d = x2 - x1
        pvalue = stats.ttest_rel(x1, x2).pvalue
        boot = d[rng.integers(0, len(d), (RESAMPLES, len(d)))].mean(axis=1)
    else:
        pvalue = stats.ttest_ind(x2, x1, equal_var=False).pvalue
        boot = (x2[rng.integers(0, len(x2), (RESAMPLES, len(x2)))].mean(axis=1)
                - x1[rng.integers(0, len(x1), (RESAMPLES, len(x1)))].mean(axis=1))
    return float(pvalue), float(np.mean(np.sign(boot) == sign))


def thesis_side_by_side(p, a):
    """The thesis' numbers of section 4.5 beside the model's (``p``, ``a``: passive and active
    rows per crash), with how firmly the model's nine crashes fix each direction
    (:func:`direction_evidence`), and the per-level reductions of the peak rotation relative to
    T1, which the thesis gives as least at C2–T1 (0.31°) and largest at C6–T1 (4.79°)."""
    rows = []
    for label, col, comparison, t1, t2 in THESIS:
        if comparison == "passive → active":
            x1, x2, paired = p[col], a.loc[p.index, col], True
        else:
            x1, x2, paired = a[a["outcome"] == "uninjured"][col], a[a["outcome"] == "injured"][col], False
        m1, m2 = x1.mean(), x2.mean()
        if t1 is None:          # the text says the relative rotations are smaller with the muscles
            thesis, same = "lower (Figs 4.13–4.14; no number)", bool(m2 < m1)
        else:
            thesis, same = f"{t1:g} → {t2:g}", bool(np.sign(m2 - m1) == np.sign(t2 - t1))
        pvalue, kept = direction_evidence(x1, x2, paired)
        rows.append({"quantity": label, "comparison": comparison, "thesis": thesis, "model": f"{m1:.3g} → {m2:.3g}",
                     "same direction": same, "model p": round(pvalue, 3), "direction kept": round(kept, 3)})
    drop = {f"C{k}–T1": p[f"c{k}_t1_max"].mean() - a[f"c{k}_t1_max"].mean() for k in range(1, 8)}
    least, most = min(drop, key=drop.get), max(drop, key=drop.get)
    rows.append({"quantity": "peak rotation rel. T1: level reduced least / most by the muscles",
                 "comparison": "passive → active", "thesis": "C2–T1 (0.31°) / C6–T1 (4.79°)",
                 "model": f"{least} ({drop[least]:.2f}°) / {most} ({drop[most]:.2f}°)",
                 "same direction": least == "C2–T1" and most == "C6–T1"})
    return pd.DataFrame(rows), drop


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--output", default="results/thesis-paper-f")
    args = ap.parse_args()
    out = Path(args.output)
    table = run_study(out)
    tests = []
    p, a = (table[table["model"] == m].set_index("case") for m in ("passive", "active"))
    for k, label in MEASURES.items():
        r = stats.ttest_rel(p[k], a[k])
        tests.append({"comparison": "passive vs active (paired, 9 crashes)", "measure": label,
                      "mean_1": p[k].mean(), "mean_2": a[k].mean(), "t": r.statistic, "p": r.pvalue,
                      "significant": bool(r.pvalue < 0.05)})
        for model, d in (("passive", p), ("active", a)):
            inj, uninj = d[d["outcome"] == "injured"][k], d[d["outcome"] == "uninjured"][k]
            r = stats.ttest_ind(inj, uninj, equal_var=False)
            tests.append({"comparison": f"injured (3) vs uninjured (6), {model} (Welch)", "measure": label,
                          "mean_1": inj.mean(), "mean_2": uninj.mean(), "t": r.statistic, "p": r.pvalue,
                          "significant": bool(r.pvalue < 0.05)})
    tests = pd.DataFrame(tests)
    side, drop = thesis_side_by_side(p, a)
    table.to_csv(out / "paper-f.csv", index=False, float_format="%.5g")
    tests.to_csv(out / "paper-f-ttests.csv", index=False, float_format="%.5g")
    side.to_csv(out / "paper-f-thesis.csv", index=False)
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        print()
        print(tests.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
        print()
        print("the thesis (section 4.5) beside the model:")
        print(side.to_string(index=False))
        print("reduction of the peak rotation relative to T1 by the muscles, mean over the nine crashes (deg): "
              + ", ".join(f"{k} {v:+.2f}" for k, v in drop.items()))
    for col, label in (("hr_contact_start", "head-restraint contact start"), ("head_rot_y_max", "head rotation max")):
        rho = stats.spearmanr(a["mean_g"], a[col])
        print(f"active model, {label} against the pulse's mean acceleration over the nine crashes: Spearman "
              f"{rho.statistic:+.2f} (p {rho.pvalue:.4f}); range {a[col].min():.4g}-{a[col].max():.4g}")
    print("mean acceleration of the pulses (g): injured " + f"{a[a['outcome'] == 'injured']['mean_g'].mean():.2f}, "
          f"uninjured {a[a['outcome'] == 'uninjured']['mean_g'].mean():.2f}")
    print(f"written: {out / 'paper-f.csv'}, {out / 'paper-f-ttests.csv'}, {out / 'paper-f-thesis.csv'}")


if __name__ == "__main__":
    main()
