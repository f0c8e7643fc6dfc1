"""Target curves of the head-neck twin studies: the built-in model at known controller values,
5.8 km/h sled pulse (Sato 2014: delta-v 1.61 m/s, peak 42 m/s²), plus 2 % Gaussian noise (SD =
2 % of each channel's largest magnitude, seed 2014) — the Sato curves are not public.

    python make_target.py            # writes data/twin3_target.csv and data/twin6_target.csv
"""
from pathlib import Path

import numpy as np
import pandas as pd

from neckopt.headneck import simulate

TRUTH3 = {"KP": 1.0, "KD": 0.08, "TND": 0.025}
TRUTH6 = {**TRUTH3, "TNA_a": 0.010, "TNA_d": 0.040, "TNE": 0.025}
CHANNELS = ["head_cg_x_rel_t1", "head_rot_rel_t1", "c2_rot_y", "c4_rot_y", "c6_rot_y", "head_cg_ax"]
SETTINGS = {
    "type": "headneck", "model": "female50", "duration": 0.25,
    "pulse": {"type": "sled", "delta_v": 1.61, "peak": 42.0},
    "controller": {"type": "apf", "kp": "{KP}", "kd": "{KD}", "delay": "{TND}"},
    "activation": {"tne": "{TNE}", "tna_a": "{TNA_a}", "tna_d": "{TNA_d}"},
    "muscles": {"damping": 30000.0, "cocontraction": 0.02},
}


def make(truth, path, seed=2014):
    run = simulate(SETTINGS, [{"TNE": 0.025, "TNA_a": 0.010, "TNA_d": 0.040, **truth}])[0]
    rng = np.random.default_rng(seed)
    t = run.histories[CHANNELS[0]][0]
    df = pd.DataFrame({"time": t})
    for name in CHANNELS:
        y = run.histories[name][1]
        df[name] = y + rng.normal(0.0, 0.02 * np.abs(y).max(), len(y))
    df.to_csv(path, index=False, float_format="%.6g")


if __name__ == "__main__":
    here = Path(__file__).parent / "data"
    make(TRUTH3, here / "twin3_target.csv")
    make(TRUTH6, here / "twin6_target.csv")
