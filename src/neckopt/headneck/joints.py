"""Passive flexion–extension laws of the eight joints, from cadaver segment data alone.

Per level and direction (flexion, extension), with ``d`` the deflection from the neutral angle:

    M(d) = k d + s (exp(d / theta_s) - 1)                              for d <= d_t
    M(d) = M_t + (M_f - M_t) tanh(M'_t (d - d_t) / (M_f - M_t))        beyond (large angles)

(``M_t``, ``M'_t``: moment and stiffness at ``d_t``) plus viscous damping ``c`` on the joint rate.
The first line is fitted (:func:`fit`) to quasi-static tests, up to 3.5 N m, the end of the data
(``d_t`` is the fitted rotation there):

- C2–C3 … C7–T1: Panjabi et al. 2001 per level (±1 N m, rotations from the centre of the neutral
  zone), extended to 3.5 N m with the shape of Nightingale et al. 2007 (segment C4–C5 for
  C2–C3…C4–C5, C6–C7 for C5–C6…C7–T1; C7–T1 takes C6–C7's law):
  ``rotation(M) = R_Panjabi(1 N m) * N(M) / N(1 N m)``.
- C0–C1, C1–C2: Nightingale's occiput–C2 curve from 0.5 to 3.5 N m, split between the two levels
  by Panjabi's shares at 1 N m (:func:`quasi_static_targets` says why).

Beyond the data the moment keeps rising with the slope it has there and levels off at the
segment's failure moment ``M_f`` (:data:`FAILURE_MOMENT`): it stays bounded, where an exponential
continued past the data reached hundreds of N m within a few degrees.  Damping: HYOID's rule,
10 % of the stiffness (:func:`damping`).  Nothing here is fitted to a dynamic test; the PMHS
case of Stemper et al. 2004 is the check (``tests/test_headneck.py``, ``docs/validation.md``).
Both data sets are male; the female model takes 0.8 × the moments (Nightingale 2007: female
segments less stiff; head-neck-model-data.md §3.3 suggests 10–30 % lower, E).
"""

from __future__ import annotations

import functools
from importlib import resources

import numpy as np

from . import _kernel

LEVELS = ("c7t1", "c6c7", "c5c6", "c4c5", "c3c4", "c2c3", "c1c2", "c0c1")
_PANJABI = {
    "c0c1": "C0C1",
    "c1c2": "C1C2",
    "c2c3": "C2C3",
    "c3c4": "C3C4",
    "c4c5": "C4C5",
    "c5c6": "C5C6",
    "c6c7": "C6C7",
    "c7t1": "C6C7",
}
_NIGHTINGALE = {
    "c0c1": "OC2",
    "c1c2": "OC2",
    "c2c3": "C45",
    "c3c4": "C45",
    "c4c5": "C45",
    "c5c6": "C67",
    "c6c7": "C67",
    "c7t1": "C67",
}
#: HYOID's bushings damp with exactly 10 % of their stiffness (head-neck-model-data.md §3.1, V):
#: c = DAMPING_TIME * k.  Applied here to each fitted law's stiffness at the neutral angle.
DAMPING_TIME = 0.1  # s
FEMALE_MOMENT_SCALE = 0.8  # E (Nightingale 2007 direction)
NIGHTINGALE_MOMENTS = (1.5, 2.0, 2.5, 3.0, 3.5)  # N m
UPPER = ("c0c1", "c1c2")

# Fitted by fit() from the shipped data (regenerate: python tools/refit_joint_laws.py):
# level: (k N m/rad, flexion (s N m, theta_s rad, d_t rad), extension (s, theta_s, d_t))
FITTED = {
    "c7t1": (0.05, (0.159421, 0.035095, 0.109918), (0.241396, 0.039992, 0.109550)),  # max error 0.49° / 0.67°
    "c6c7": (0.05, (0.159421, 0.035095, 0.109918), (0.241396, 0.039992, 0.109550)),  # max error 0.49° / 0.67°
    "c5c6": (0.05, (0.110640, 0.047193, 0.164376), (0.237813, 0.049184, 0.135403)),  # max error 0.99° / 0.94°
    "c4c5": (0.05, (0.062436, 0.037817, 0.152855), (0.209720, 0.055186, 0.158429)),  # max error 0.49° / 0.74°
    "c3c4": (0.05, (0.060910, 0.030478, 0.123945), (0.130449, 0.027284, 0.090715)),  # max error 0.44° / 0.66°
    "c2c3": (0.05, (0.066045, 0.022979, 0.091629), (0.172816, 0.024261, 0.074127)),  # max error 0.29° / 0.37°
    "c1c2": (0.05, (0.136776, 0.068949, 0.225973), (0.009145, 0.029088, 0.173000)),  # max error 0.15° / 0.12°
    "c0c1": (0.05, (0.136702, 0.070846, 0.232221), (0.009023, 0.041774, 0.248966)),  # max error 0.15° / 0.18°
}
#: Failure moments of the male segments, N m (flexion, extension): the bound of the large-angle
#: branch.  RECALLED (L), not verified against the paper: Nightingale et al. 2007 (male O–C2
#: about 39 / 49.5 N m; the lower segments C4–C5, C6–C7 weaker, taken here as 15 / 20 N m).
#: Configurable per study (joints.failure_moment); check the primary source before relying on them.
FAILURE_MOMENT = {"upper": (39.0, 49.5), "lower": (15.0, 20.0)}
#: In-vivo flexion–extension range of motion per level, degrees: White & Panjabi 1990's
#: representative values, RECALLED (L).  Their sums, skull–C2 45° and C2–T1 91°, are close to
#: Vasavada, Li & Delp 1998's 40° and 82° (head-neck-model-data.md §2.4, V).
RANGE_OF_MOTION = {
    "c0c1": 25.0,
    "c1c2": 20.0,
    "c2c3": 10.0,
    "c3c4": 15.0,
    "c4c5": 20.0,
    "c5c6": 20.0,
    "c6c7": 17.0,
    "c7t1": 9.0,
}
#: Past the end of the data, a joint nears its failure moment (90 %) within this fraction of its
#: range of motion (sooner if the slope at the data's end takes it there first).  A modelling
#: choice (E): the ligaments and facets stop the joint about a range of motion's half beyond the
#: largest quasi-static rotation.
FAILURE_REACH = 0.5


def _data_path(*parts):
    return resources.files("neckopt.headneck").joinpath("data", *parts)


@functools.lru_cache(maxsize=None)
def _segment_table(name: str):
    """A shipped segment-data CSV (read once: the fits, tests and the protocol ask for it often)."""
    import pandas as pd

    with _data_path("cervical-segment-stiffness", name).open() as fh:
        return pd.read_csv(fh, sep=";", header=None)


def _panjabi(level: str, direction: str):
    """Panjabi 2001 per level: (|M| N m, rotation deg from the centre of the neutral zone)."""
    p = _segment_table("panjabi2001-flexion-extension.csv")
    col = list(p.iloc[0]).index(_PANJABI[level])
    M = p.iloc[2:, col].astype(float).to_numpy()
    R = p.iloc[2:, col + 1].astype(float).to_numpy()
    centre = R[np.abs(M) < 0.05].mean()  # middle of the neutral zone
    sel = M > 0.1 if direction == "flexion" else M < -0.1
    return np.abs(M[sel]), np.abs(R[sel] - centre)


def nightingale(segment: str, direction: str, curve: str = "A"):
    """Nightingale 2007 (male): (|M| N m, |rotation| deg) of ``segment`` (OC2, C45, C67), the
    average curve ``A`` or the corridor's upper ``U`` / lower ``L`` edge."""
    n = _segment_table("nightingale2007-flexion-extension.csv")
    branch = "FLEX" if direction == "flexion" else "EXT"
    j = next(j for j in range(0, n.shape[1], 2) if n.iloc[0, j] == branch and n.iloc[1, j] == segment + curve)
    return (np.abs(n.iloc[3:, j].astype(float).to_numpy()), np.abs(n.iloc[3:, j + 1].astype(float).to_numpy()))


def upper_share(level: str, direction: str) -> float:
    """Share of C0–C1 or C1–C2 in Panjabi's O–C2 rotation at 1 N m."""
    r = {lv: np.interp(1.0, *_panjabi(lv, direction)) for lv in UPPER}
    return float(r[level] / sum(r.values()))


def quasi_static_targets(level: str, direction: str):
    """(moments N m, rotations rad) the law of ``level`` is fitted to, from the shipped files.
    C2–C3 … C7–T1: Panjabi's rotations to 1 N m, then Nightingale's shape to 3.5 N m.
    C0–C1, C1–C2: Nightingale's O–C2 curve (0.5 … 3.5 N m) split by Panjabi's share at 1 N m
    (Panjabi's upper levels, measured from the neutral-zone centre, sum to about 1.3–1.4 × the
    O–C2 rotation Nightingale measured on whole segments; the male whole-range data rule)."""
    nm, nr = nightingale(_NIGHTINGALE[level], direction)
    if level in UPPER:
        moments = np.r_[0.5, 1.0, NIGHTINGALE_MOMENTS]
        return moments, np.deg2rad(upper_share(level, direction) * np.interp(moments, nm, nr))
    m, r = _panjabi(level, direction)
    r1 = r[np.argmax(m)]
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
    res = least_squares(
        lambda x: np.rad2deg(rotation_at(M, k, *x) - R),
        [0.05, 0.04],
        bounds=([1e-5, np.deg2rad(0.5)], [50.0, np.deg2rad(30.0)]),
    )
    s, ts = res.x
    return float(s), float(ts), float(rotation_at(3.5, k, s, ts)), float(np.abs(res.fun).max())


def parameters(model: str, stiffness_scale=1.0, damping_scale=1.0, failure_moment=None, failure_reach=FAILURE_REACH):
    """(8, N_JOINT_PARAMS) array of the kernel's joint parameters, C7–T1 … C0–C1.
    ``failure_moment``: overrides of :data:`FAILURE_MOMENT` (``{"upper": (flex, ext), ...}``);
    ``failure_reach``: of :data:`FAILURE_REACH`."""
    fm = dict(FAILURE_MOMENT, **(failure_moment or {}))
    scale = stiffness_scale * (FEMALE_MOMENT_SCALE if model == "female50" else 1.0)
    out = np.zeros((8, _kernel.N_JOINT_PARAMS))
    for i, lv in enumerate(LEVELS):
        k, (sf, tf, df), (se, te, de) = FITTED[lv]
        mf_flex, mf_ext = fm["upper" if lv in UPPER else "lower"]
        reach = failure_reach * np.deg2rad(RANGE_OF_MOTION[lv])
        out[i, _kernel.JK] = k * scale
        out[i, [_kernel.JSF, _kernel.JTF, _kernel.JDF, _kernel.JLF]] = sf * scale, tf, df, mf_flex * scale
        out[i, [_kernel.JSE, _kernel.JTE, _kernel.JDE, _kernel.JLE]] = se * scale, te, de, mf_ext * scale
        out[i, _kernel.JBF] = _reach_coefficient(k, sf, tf, df, mf_flex, reach)
        out[i, _kernel.JBE] = _reach_coefficient(k, se, te, de, mf_ext, reach)
        out[i, _kernel.JC] = damping(lv) * scale / stiffness_scale * damping_scale
    return out


def _reach_coefficient(k, s, ts, dt, mf, reach):
    """Quadratic coefficient b of the large-angle branch: ``a x + b x² = atanh(0.9)`` at
    ``x = reach``, so the moment is 90 % of the way to ``mf`` there; 0 if the slope alone gets
    there sooner.  Independent of the moment scale (a is a ratio of moments)."""
    mt = k * dt + s * np.expm1(dt / ts)
    a = (k + s / ts * np.exp(dt / ts)) / (mf - mt)
    return max(0.0, (np.arctanh(0.9) - a * reach) / reach**2)


def damping(level: str) -> float:
    """Joint damping (N m s/rad, male): HYOID's ratio ``DAMPING_TIME`` times the fitted law's
    tangent stiffness at the neutral angle, the mean of its flexion and extension branches."""
    k, (sf, tf, _), (se, te, _) = FITTED[level]
    return DAMPING_TIME * (k + 0.5 * (sf / tf + se / te))


def moment(d, params):
    """Passive moment (N m, + = extension) at deflections ``d`` (rad) for one level's parameters."""
    return np.array([_kernel.joint_moment(float(x), params)[0] for x in np.ravel(d)])
