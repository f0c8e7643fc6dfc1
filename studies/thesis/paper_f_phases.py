"""Paper F's head extension relative to T1, split at the rebound and by muscle feature: the nine
pulses of Table 3.1 with the head restraint at 56.3 mm, on the passive model, on each feature of
the thesis' active model alone (APF KP 1 /rad, KD 0.08 s/rad, TND 25 ms; PDE 3e4 Pa s; 2 %
co-contraction) and on all three.  The thesis dates the rebound phase from 142 ms, after the last
head-restraint contact (section 4.5); the peaks are taken before it, after it, and over the whole
300 ms.  Means over the nine crashes, degrees.  Then the head-restraint contact's start and
duration per configuration, over all crashes and per outcome group, and per crash.

    python paper_f_phases.py

docs/headneck.md (Paper F beside the thesis) quotes what it prints.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from neckopt.headneck import anatomy, simulate
from neckopt.headneck.settings import HeadRestraint

HERE = Path(__file__).resolve().parent
REBOUND_S = 0.142                 # the thesis: the rebound starts after the last contact, at 142 ms
LEVELS = [f"c{k}_rot_rel_t1" for k in range(1, 8)]
#: (KP /rad, KD s/rad, PDE Pa s, co-contraction) of each configuration; TND 25 ms throughout
CONFIGS = {"passive": (0.0, 0.0, 0.0, 0.0), "APF alone": (1.0, 0.08, 0.0, 0.0), "PDE alone": (0.0, 0.0, 3e4, 0.0),
           "co-contraction alone": (0.0, 0.0, 0.0, 0.02), "active (APF + PDE + co-contraction)": (1.0, 0.08, 3e4, 0.02)}


def per_crash() -> pd.DataFrame:
    """One row per configuration and crash: the peaks before, after and over the whole event, and
    the head-restraint contact's start and duration (ms)."""
    crashes = pd.read_csv(HERE / "data" / "table-3-1.csv")
    rows = []
    for name, (kp, kd, pde, cco) in CONFIGS.items():
        settings = [{"model": "female50", "duration": 0.3,
                     "pulse": {"type": "sled", "shape": "matched", "delta_v": c.DV, "mean": c.MEAN, "peak": c.PEAK},
                     "head_restraint": {"distance": 0.0563}, "controller": {"type": "apf", "kp": kp, "kd": kd, "delay": 0.025},
                     "muscles": {"damping": pde, "cocontraction": cco}, "channels": ["head_rot_rel_t1", *LEVELS]}
                    for c in crashes.itertuples()]
        for c, s in zip(crashes.itertuples(), settings):
            r = simulate(s)[0]
            h = r.histories
            row = {"configuration": name, "case": c.case, "outcome": c.outcome,
                   "contact start": 1000 * r.scalars["hr_contact_start"],
                   "contact duration": 1000 * (r.scalars["hr_contact_end"] - r.scalars["hr_contact_start"]),
                   "first contact": 1000 * (r.scalars["hr_first_contact_end"] - r.scalars["hr_contact_start"])}
            for channel, label in (("head_rot_rel_t1", "head"), *((lv, lv[:2].upper()) for lv in LEVELS)):
                t, y = h[channel]
                row[f"{label} before"] = np.degrees(np.max(y[t <= REBOUND_S]))
                row[f"{label} after"] = np.degrees(np.max(y[t > REBOUND_S]))
                row[f"{label} whole"] = np.degrees(np.max(y))
            rows.append(row)
    return pd.DataFrame(rows)


def peaks() -> pd.DataFrame:
    """Means over the nine crashes, one row per configuration."""
    return per_crash().groupby("configuration", sort=False).mean(numeric_only=True)


def main() -> int:
    crashes = per_crash()
    m = crashes.groupby("configuration", sort=False).mean(numeric_only=True)
    pd.set_option("display.width", 200)
    print("head extension relative to T1, peak (deg): before the rebound (0-142 ms), after it, whole 300 ms")
    print(m[["head before", "head after", "head whole"]].round(2).to_string())
    for when in ("before", "whole"):
        cols = [f"C{k} {when}" for k in range(1, 8)]
        red = m.loc["passive", cols].to_numpy() - m.loc["active (APF + PDE + co-contraction)", cols].to_numpy()
        print(f"\nreduction by the muscles of each level's peak rotation relative to T1 ({when}; deg): "
              + ", ".join(f"C{k}-T1 {r:+.2f}" for k, r in enumerate(red, start=1)))
        print(f"  least C{np.argmin(red) + 1}-T1, most C{np.argmax(red) + 1}-T1 (thesis: least C2-T1 0.31, most C6-T1 4.79)")
    print("\nper level before the rebound (deg):")
    print(m[[f"C{k} before" for k in range(1, 8)]].round(2).to_string())
    print("\nhead-restraint contact (ms), mean over the nine crashes and over the injured (3) / uninjured (6):")
    what = ["contact start", "contact duration", "first contact"]
    groups = crashes.groupby(["configuration", "outcome"], sort=False)[what].mean().unstack("outcome")
    groups.columns = [f"{w}, {outcome}" for w, outcome in groups.columns]
    print("(contact duration: the last contact's end minus the first's start, hr_contact_end - hr_contact_start; "
          "first contact: how long the first one lasts, hr_first_contact_end - hr_contact_start)")
    print(m[what].join(groups).round(2).to_string())
    head = anatomy.build("female50").mass[-1]
    stiffness = HeadRestraint.model_fields["stiffness"].default
    print(f"half-period of the head ({head:.2f} kg) on the restraint's penalty spring ({stiffness:g} N/m): "
          f"pi sqrt(m/k) = {1000 * np.pi * np.sqrt(head / stiffness):.1f} ms")
    for w in ("contact start", "first contact", "contact duration"):
        print(f"\n{w} per crash (ms):")
        print(crashes.pivot(index="case", columns="configuration", values=w)[list(CONFIGS)].round(1).to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
