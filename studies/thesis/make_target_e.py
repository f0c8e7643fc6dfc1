"""Target of the Paper E studies: the built-in female model in a configuration *none* of the
ranked ones has, so that the ranking is not decided by the target — the distributed controller
of Paper D (APF on the superficial muscles: KP 1 /rad, KD 0.08 s/rad, TND 25 ms; muscle-length
feedback on the deep ones: KP_MLF 3.5 per unit strain, the MyoSuite calibration) with parallel
damping 3e4 Pa s and 2 % co-contraction — in the 5.8 km/h sled case, plus 2 % Gaussian noise
(SD = 2 % of each channel's largest magnitude, seed 2020), on the channels of the thesis' Table
4.4: head CG x, z (relative to T1), head rotation, C1–C7 rotations.  The Sato volunteer curves
are not public.  (Until this target, it was made with PSV+PDE+CCo+APF, the configuration that
then ranked first: a circular ranking.)

    python make_target_e.py          # writes data/paper_e_target.csv
"""
from pathlib import Path

import numpy as np
import pandas as pd

from neckopt.headneck import simulate

CHANNELS = ["head_cg_x_rel_t1", "head_cg_z_rel_t1", "head_rot_y"] + [f"c{i}_rot_y" for i in range(1, 8)]
TRUTH = {"KP": 1.0, "KD": 0.08, "TND": 0.025, "PDE": 3.0e4, "CCO": 0.02}
SETTINGS = {
    "type": "headneck", "model": "female50", "duration": 0.25,
    "pulse": {"type": "sled", "delta_v": 1.61, "peak": 42.0},
    "controller": {"type": "distributed", "kp": "{KP}", "kd": "{KD}", "delay": "{TND}", "kp_mlf": 3.5},
    "muscles": {"damping": "{PDE}", "cocontraction": "{CCO}"},
    "channels": CHANNELS,
}

if __name__ == "__main__":
    run = simulate(SETTINGS, [TRUTH])[0]
    rng = np.random.default_rng(2020)
    df = pd.DataFrame({"time": run.histories[CHANNELS[0]][0]})
    for name in CHANNELS:
        y = run.histories[name][1]
        df[name] = y + rng.normal(0.0, 0.02 * np.abs(y).max(), len(y))
    df.to_csv(Path(__file__).parent / "data" / "paper_e_target.csv", index=False, float_format="%.6g")
