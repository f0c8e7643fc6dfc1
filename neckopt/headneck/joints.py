"""Passive flexion–extension laws of the eight joints, fitted to real cadaver data.

Per level and direction (flexion, extension), with ``d`` the deflection from the neutral angle:

    M(d) = k d + s (exp(d / theta_s) - 1)                          for d <= d_t
    M(d) = M(d_t) + M'(d_t) theta_L (exp((d - d_t)/theta_L) - 1)   beyond (the large-angle branch)

plus viscous damping ``c`` on the joint rate.  The first line is the neutral zone and the
stiffening of the quasi-static tests; it is fitted (:func:`fit`) to Panjabi et al. 2001 per level
(±1 N m, rotations taken from the centre of the neutral zone) extended to 3.5 N m with the shape
of Nightingale et al. 2007 (segment OC2 for C0–C1 and C1–C2, C4–C5 for C2–C3…C4–C5, C6–C7 for
C5–C6…C7–T1; C7–T1 takes C6–C7's law): ``rotation(M) = R_Panjabi(1 N m) * N(M) / N(1 N m)``.
``d_t`` is the fitted rotation at 3.5 N m, the end of the data.  Beyond it, the large-angle
branch (ligaments, facets: the range-of-motion stop) has the scale ``theta_L = f * theta_s``;
``f`` per direction was calibrated with neckopt against the PMHS corridors of Stemper et al.
2004 (``studies/validation/stemper2004-1.8ms.yaml``) and is the shipped default.
Damping: HYOID's bushings (Mortensen 2018, §3.1 V): 0.78 / 2.32 / 2.75 N m s/rad.
Both data sets are male; the female model takes 0.8 × the moments (Nightingale 2007: female
segments less stiff; §3.3 suggests 10–30 % lower, E).
"""
from __future__ import annotations

from importlib import resources

import numpy as np

from . import _kernel

LEVELS = ("c7t1", "c6c7", "c5c6", "c4c5", "c3c4", "c2c3", "c1c2", "c0c1")
_PANJABI = {"c0c1": "C0C1", "c1c2": "C1C2", "c2c3": "C2C3", "c3c4": "C3C4", "c4c5": "C4C5",
            "c5c6": "C5C6", "c6c7": "C6C7", "c7t1": "C6C7"}
_NIGHTINGALE = {"c0c1": "OC2", "c1c2": "OC2", "c2c3": "C45", "c3c4": "C45", "c4c5": "C45",
                "c5c6": "C67", "c6c7": "C67", "c7t1": "C67"}
DAMPING = {"c0c1": 0.78, "c1c2": 0.78, "c2c3": 0.78, "c3c4": 2.32, "c4c5": 2.32,
           "c5c6": 2.75, "c6c7": 2.75, "c7t1": 2.75}          # N m s/rad, HYOID (V)
FEMALE_MOMENT_SCALE = 0.8                                      # E (Nightingale 2007 direction)
NIGHTINGALE_MOMENTS = (1.5, 2.0, 2.5, 3.0, 3.5)               # N m

# Fitted by fit() from the shipped data (regenerate: python -m neckopt.headneck.joints):
# level: (k N m/rad, flexion (s N m, theta_s rad, d_t rad), extension (s, theta_s, d_t))
FITTED = {
    "c7t1": (0.05, (0.159421, 0.035095, 0.109918), (0.241396, 0.039992, 0.109550)),   # max error 0.49° / 0.67°
    "c6c7": (0.05, (0.159421, 0.035095, 0.109918), (0.241396, 0.039992, 0.109550)),   # max error 0.49° / 0.67°
    "c5c6": (0.05, (0.110640, 0.047193, 0.164376), (0.237813, 0.049184, 0.135403)),   # max error 0.99° / 0.94°
    "c4c5": (0.05, (0.062436, 0.037817, 0.152855), (0.209720, 0.055186, 0.158429)),   # max error 0.49° / 0.74°
    "c3c4": (0.05, (0.060910, 0.030478, 0.123945), (0.130449, 0.027284, 0.090715)),   # max error 0.44° / 0.66°
    "c2c3": (0.05, (0.066045, 0.022979, 0.091629), (0.172816, 0.024261, 0.074127)),   # max error 0.29° / 0.37°
    "c1c2": (0.05, (0.044520, 0.085411, 0.373413), (0.001742, 0.028959, 0.220172)),   # max error 1.17° / 0.55°
    "c0c1": (0.05, (0.016427, 0.058630, 0.314362), (0.000673, 0.036776, 0.314523)),   # max error 1.56° / 1.01°
}
#: large-angle scale factors f (theta_L = f theta_s), calibrated on the PMHS case (see module doc)
LARGE_ANGLE = {"flexion": 1.0, "extension": 1.0}


def _data_path(*parts):
    return resources.files("neckopt.headneck").joinpath("data", *parts)


def quasi_static_targets(level: str, direction: str):
    """(moments N m, rotations rad) the law of ``level`` is fitted to, from the shipped files."""
    import pandas as pd
    with _data_path("cervical-segment-stiffness", "panjabi2001-flexion-extension.csv").open() as fh:
        p = pd.read_csv(fh, sep=";", header=None)
    with _data_path("cervical-segment-stiffness", "nightingale2007-flexion-extension.csv").open() as fh:
        n = pd.read_csv(fh, sep=";", header=None)
    col = list(p.iloc[0]).index(_PANJABI[level])
    M = p.iloc[2:, col].astype(float).to_numpy()
    R = p.iloc[2:, col + 1].astype(float).to_numpy()
    zero = np.abs(M) < 0.05
    centre = R[zero].mean()                         # middle of the neutral zone
    sel = M > 0.1 if direction == "flexion" else M < -0.1
    m, r = np.abs(M[sel]), np.abs(R[sel] - centre)
    r1 = r[np.argmax(m)]
    branch = "FLEX" if direction == "flexion" else "EXT"
    cols = [j for j in range(0, n.shape[1], 2)
            if n.iloc[0, j] == branch and n.iloc[1, j] == _NIGHTINGALE[level] + "A"]
    nm = np.abs(n.iloc[3:, cols[0]].astype(float).to_numpy())
    nr = np.abs(n.iloc[3:, cols[0] + 1].astype(float).to_numpy())
    shape = np.interp(NIGHTINGALE_MOMENTS, nm, nr) / np.interp(1.0, nm, nr)
    return np.r_[m, NIGHTINGALE_MOMENTS], np.deg2rad(np.r_[r, r1 * shape])


def rotation_at(moment, k, s, ts):
    """Inverse of the quasi-static law (bisection, vectorised): deflection at ``moment``."""
    moment = np.asarray(moment, float)
    lo, hi = np.zeros_like(moment), np.full_like(moment, 2.0)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        big = k * mid + s * np.expm1(mid / ts) > moment
        hi, lo = np.where(big, mid, hi), np.where(big, lo, mid)
    return 0.5 * (lo + hi)


def fit(level: str, direction: str, k: float = 0.05):
    """Least-squares fit of (s, theta_s) on the rotation error, with the neutral-zone stiffness
    ``k`` at its floor; returns (s, theta_s, d_t, max error in degrees)."""
    from scipy.optimize import least_squares
    M, R = quasi_static_targets(level, direction)
    res = least_squares(lambda x: np.rad2deg(rotation_at(M, k, *x) - R), [0.05, 0.04],
                        bounds=([1e-5, np.deg2rad(0.5)], [50.0, np.deg2rad(30.0)]))
    s, ts = res.x
    return float(s), float(ts), float(rotation_at(3.5, k, s, ts)), float(np.abs(res.fun).max())


def parameters(model: str, stiffness_scale=1.0, damping_scale=1.0, large_angle=None):
    """(8, N_JOINT_PARAMS) array of the kernel's joint parameters, C7–T1 … C0–C1."""
    la = dict(LARGE_ANGLE, **(large_angle or {}))
    scale = stiffness_scale * (FEMALE_MOMENT_SCALE if model == "female50" else 1.0)
    out = np.zeros((8, _kernel.N_JOINT_PARAMS))
    for i, lv in enumerate(LEVELS):
        k, (sf, tf, df), (se, te, de) = FITTED[lv]
        out[i, _kernel.JK] = k * scale
        out[i, [_kernel.JSF, _kernel.JTF, _kernel.JDF, _kernel.JLF]] = sf * scale, tf, df, tf * la["flexion"]
        out[i, [_kernel.JSE, _kernel.JTE, _kernel.JDE, _kernel.JLE]] = se * scale, te, de, te * la["extension"]
        out[i, _kernel.JC] = DAMPING[lv] * damping_scale
    return out


def moment(d, params):
    """Passive moment (N m, + = extension) at deflections ``d`` (rad) for one level's parameters."""
    return np.array([_kernel.joint_moment(float(x), params)[0] for x in np.ravel(d)])


if __name__ == "__main__":     # regenerate FITTED
    for lv in LEVELS:
        f = fit(lv, "flexion")
        e = fit(lv, "extension")
        print(f'    "{lv}": (0.05, ({f[0]:.6f}, {f[1]:.6f}, {f[2]:.6f}), ({e[0]:.6f}, {e[1]:.6f}, {e[2]:.6f})),'
              f"   # max error {f[3]:.2f}° / {e[3]:.2f}°")
