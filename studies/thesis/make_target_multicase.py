"""Target curves of the multi-case Paper E study (paper-e-multicase.yaml): the built-in female
model with the twin's controller (KP 1 /rad, KD 0.08 s/rad, TND 25 ms; PDE 3e4 Pa s, 2 %
co-contraction) in Sato 2014's three sled pulses — 5.8, 8.1 and 10 km/h (delta-v 1.61, 2.25,
2.78 m/s; peaks 42, 27, 37 m/s²) — plus 2 % Gaussian noise (SD = 2 % of each channel's largest
magnitude, seed 2014 + the case's index).  The volunteer curves are not public.

    python make_target_multicase.py     # writes data/multicase_<case>.csv
"""
from pathlib import Path

import numpy as np
import pandas as pd

from neckopt.headneck import simulate

TRUTH = {"KP": 1.0, "KD": 0.08, "TND": 0.025}
PULSES = {"v58": (1.61, 42.0), "v81": (2.25, 27.0), "v100": (2.78, 37.0)}
CHANNELS = ["head_cg_x_rel_t1", "head_rot_rel_t1", "c4_rot_y"]


def settings(delta_v, peak):
    return {"type": "headneck", "model": "female50", "duration": 0.25,
            "pulse": {"type": "sled", "delta_v": delta_v, "peak": peak},
            "controller": {"type": "apf", "kp": "{KP}", "kd": "{KD}", "delay": "{TND}"},
            "muscles": {"damping": 30000.0, "cocontraction": 0.02}, "channels": CHANNELS}


def make(folder: Path):
    for k, (case, (dv, peak)) in enumerate(PULSES.items()):
        run = simulate(settings(dv, peak), [TRUTH])[0]
        rng = np.random.default_rng(2014 + k)
        df = pd.DataFrame({"time": run.histories[CHANNELS[0]][0]})
        for name in CHANNELS:
            y = run.histories[name][1]
            df[name] = y + rng.normal(0.0, 0.02 * np.abs(y).max(), len(y))
        df.to_csv(folder / f"multicase_{case}.csv", index=False, float_format="%.6g")


if __name__ == "__main__":
    make(Path(__file__).parent / "data")
