"""Paper F: the nine real-world pulses of Table 3.1 on the passive and the active female model
with a head restraint at 56.3 mm (paper-f.yaml: one study, the nine pulses as load cases, a design
of experiments over the two models), then the thesis' comparisons with t-tests at the 0.05 level:
passive vs active over the nine crashes (paired), injured (3) vs uninjured (6) per model (Welch).

    python paper_f.py [--output results/thesis-paper-f]

Writes paper-f.csv (one row per crash and model: NIC max in the first 100 ms, peak head extension
relative to T1, peak retraction, head-restraint contact start and end) and paper-f-ttests.csv.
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
            "hr_contact_end": "head-restraint contact end (ms)"}
SCALE = {"head_rot_max": np.degrees(1.0), "retraction_max": 1e3, "hr_contact_start": 1e3, "hr_contact_end": 1e3}


def run_study(out):
    """The study, then one row per crash and model from its runs (``<case>.<measure>`` columns)."""
    neckopt.run_study(HERE / "paper-f.yaml", output=out / "study", resume=True)
    runs = pd.read_csv(out / "study" / "runs.csv")
    crashes = pd.read_csv(HERE / "data" / "table-3-1.csv")
    rows = []
    for _, run in runs.iterrows():
        for _, crash in crashes.iterrows():
            case = crash["case"].replace("-", "_").lower()
            rows.append({**crash[["case", "outcome", "delta_v_kmh", "mean_g", "peak_g"]].to_dict(),
                         "model": "active" if run["active"] == 1 else "passive", "status": run["status"],
                         **{k: run[f"{case}.{k}"] * SCALE.get(k, 1.0) for k in MEASURES}})
    return pd.DataFrame(rows)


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
    table.to_csv(out / "paper-f.csv", index=False, float_format="%.5g")
    tests.to_csv(out / "paper-f-ttests.csv", index=False, float_format="%.5g")
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        print()
        print(tests.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    print(f"written: {out / 'paper-f.csv'}, {out / 'paper-f-ttests.csv'}")


if __name__ == "__main__":
    main()
