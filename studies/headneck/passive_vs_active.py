"""(a) Passive (PSV) versus the parallel damping and co-contraction of the shipped ``apf_pde``
preset without its reflex (PDE) and the whole preset, APF + PDE + co-contraction (APF_PDE),
female50, 5.8 km/h sled (Sato 2014 pulse).

    python studies/headneck/passive_vs_active.py [OUT_DIR]     # default results/passive-vs-active

Writes ``curves.csv`` (time and the main channels of the models, SI; plot-ready) and
``passive_vs_active.png``, and prints per model: peak head extension relative to T1, peak
retraction, NIC, the S-shape margin (check 8), the RMS of the C4–C7 rotational velocities after
150 ms (the late oscillation of check 10 and the thesis' Figs 4.13–4.14), and the largest flexor
and extensor activations with how long a flexor is saturated (≥ 0.99).
"""
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from neckopt.headneck import simulate

BASE = {"model": "female50", "duration": 0.3, "pulse": {"type": "sled", "delta_v": 1.61, "peak": 42.0}}
MODELS = {
    "psv": {},
    "pde": {"preset": "apf_pde", "controller": {"type": "none"}},
    "apf_pde": {"preset": "apf_pde"},
}
CHANNELS = ["head_rot_rel_t1", "head_cg_x_rel_t1", "head_cg_z_rel_t1", "c2_rot_y", "c4_rot_y", "c6_rot_y",
            "t1_rot_y", "head_cg_ax", "t1_ax", "nic"]


def main(out: Path):
    out.mkdir(parents=True, exist_ok=True)
    cols = {}
    for name, extra in MODELS.items():
        run = simulate({**BASE, **extra})[0]
        cols["time"] = run.histories[CHANNELS[0]][0]
        for ch in CHANNELS:
            cols[f"{name}:{ch}"] = run.histories[ch][1]
        sc = run.scalars
        print(f"{name:8s} head extension rel. T1 {np.degrees(sc['head_rot_max']):6.1f}°  "
              f"retraction {1000 * sc['retraction_max']:6.1f} mm  NIC {sc['nic_max']:5.2f} m²/s²  "
              f"S-shape margin {np.degrees(sc['s_shape_margin']):+6.2f}°  "
              f"C4–C7 RMS after 150 ms {np.degrees(sc['c4_c7_rot_vel_rms_late']):5.1f} deg/s  "
              f"activation max flexor {sc['flexor_activation_max']:.2f} extensor {sc['extensor_activation_max']:.2f}  "
              f"flexor saturated {1000 * sc['flexor_saturated_time']:.0f} ms")
    df = pd.DataFrame(cols)
    df.to_csv(out / "curves.csv", index=False, float_format="%.6g")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for name in MODELS:
        ax[0].plot(1000 * df["time"], np.degrees(df[f"{name}:head_rot_rel_t1"]), label=name)
        ax[1].plot(1000 * df["time"], 1000 * df[f"{name}:head_cg_x_rel_t1"], label=name)
    ax[0].set(xlabel="time [ms]", ylabel="head rotation rel. T1 [deg] (+ extension)")
    ax[1].set(xlabel="time [ms]", ylabel="head CG x rel. T1 [mm] (- rearward)")
    ax[0].legend()
    fig.tight_layout()
    fig.savefig(out / "passive_vs_active.png", dpi=120)
    print(f"written: {out / 'curves.csv'}, {out / 'passive_vs_active.png'}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/passive-vs-active"))
