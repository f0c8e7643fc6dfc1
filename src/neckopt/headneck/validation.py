"""The passive PMHS validation case (spec §7 check 7): Stemper et al. 2004, 1.8 m/s, T1 at 25°.

The corridors are outline polygons in (time ms, value); the band at a time is between the lowest
and highest crossing of the outline there (data README).  Model channels are compared in the
source's units and signs: degrees, extension positive; retraction in mm, rearward negative.
"""

from __future__ import annotations

from importlib import resources

import numpy as np

#: corridor -> (model channel, factor from SI to the corridor's unit)
CHANNELS = {
    "HT1_angle": ("head_rot_rel_t1", 180 / np.pi),
    "HT1_retraction": ("head_cg_x_rel_t1", 1000.0),
    "C23": ("c2c3", 180 / np.pi),
    "C34": ("c3c4", 180 / np.pi),
    "C45": ("c4c5", 180 / np.pi),
    "C56": ("c5c6", 180 / np.pi),
    "C67": ("c6c7", 180 / np.pi),
}
PULSE = ("stemper2004-1.8ms", "t1_pulse.csv")
T1_INCLINATION = np.deg2rad(25.0)


def data_file(*parts):
    return resources.files("neckopt.headneck").joinpath("data", *parts)


def corridors():
    """``{name: (x_ms, y)}`` outline polygons of the shipped Stemper 2004 corridors."""
    import pandas as pd

    with data_file("stemper2004-1.8ms", "corridors.csv").open() as fh:
        df = pd.read_csv(fh, sep=";", header=None)
    out = {}
    for j in range(0, df.shape[1], 2):
        name = df.iloc[1, j] + ("" if df.iloc[2, j] == "corr" else "_" + df.iloc[2, j].lower())
        x = pd.to_numeric(df.iloc[4:, j], errors="coerce").to_numpy()
        y = pd.to_numeric(df.iloc[4:, j + 1], errors="coerce").to_numpy()
        keep = np.isfinite(x) & np.isfinite(y)
        out[name] = (x[keep], y[keep])
    return out


def band(x, y, t):
    """Lower and upper edge of the outline polygon (x, y) at times ``t`` (NaN outside it)."""
    t = np.atleast_1d(np.asarray(t, float))
    lo = np.full(t.shape, np.nan)
    hi = np.full(t.shape, np.nan)
    xs = np.r_[x, x[:1]]
    ys = np.r_[y, y[:1]]
    for x0, x1, y0, y1 in zip(xs[:-1], xs[1:], ys[:-1], ys[1:]):
        a, b = min(x0, x1), max(x0, x1)
        m = (t >= a) & (t <= b)
        if not m.any():
            continue
        yy = np.full(m.sum(), max(y0, y1)) if x1 == x0 else y0 + (y1 - y0) * (t[m] - x0) / (x1 - x0)
        yl = np.full(m.sum(), min(y0, y1)) if x1 == x0 else yy
        lo[m] = np.fmin(lo[m], yl)
        hi[m] = np.fmax(hi[m], yy)
    return lo, hi


def evaluate(histories, t_max_ms: float = 140.0, dt_ms: float = 1.0):
    """Per corridor: fraction of [0, t_max] (where the corridor is defined) that the model's
    channel lies inside, and the CORA score against the mid-line with the corridor as the inner
    corridor.  ``histories``: name -> (t s, y SI)."""
    from ..metrics import cora

    out = {}
    for name, (x, y) in corridors().items():
        ch, factor = CHANNELS[name]
        t_s, v = histories[ch]
        tm = np.arange(0.0, t_max_ms + 1e-9, dt_ms)
        lo, hi = band(x, y, tm)
        ok = np.isfinite(lo)
        model = np.interp(tm, np.asarray(t_s) * 1000.0, np.asarray(v) * factor)
        inside = (model >= lo) & (model <= hi)
        mid = 0.5 * (lo + hi)
        score = cora(tm[ok] / 1000.0, mid[ok], model[ok])["total"]
        out[name] = {
            "inside": float(inside[ok].mean()),
            "cora": float(score),
            "defined_ms": (float(tm[ok][0]), float(tm[ok][-1])),
        }
    return out


def midlines(t_ms):
    """Corridor mid-lines on ``t_ms`` in SI (the calibration targets)."""
    out = {}
    for name, (x, y) in corridors().items():
        ch, factor = CHANNELS[name]
        lo, hi = band(x, y, t_ms)
        out[ch] = 0.5 * (lo + hi) / factor
    return out


def settings(**overrides):
    """The evaluator settings of the PMHS case: male50, passive (no activation), T1 driven."""
    s = {
        "type": "headneck",
        "model": "male50",
        "duration": 0.15,
        "gravity": "balanced",
        "pulse": {"type": "t1", "file": str(data_file(*PULSE)), "t1_inclination": float(T1_INCLINATION)},
        "controller": {"type": "none"},
    }
    s.update(overrides)
    return s


def write_midlines(path, t_ms=None):
    """CSV of the corridor mid-lines (time s, one column per model channel, SI): the targets of
    ``studies/validation/stemper2004-1.8ms.yaml`` (``python -m neckopt.headneck.validation OUT``)."""
    import pandas as pd

    t_ms = np.arange(1.0, 126.0 + 1e-9, 1.0) if t_ms is None else np.asarray(t_ms, float)
    df = pd.DataFrame({"time": t_ms / 1000.0, **midlines(t_ms)})
    df.to_csv(path, index=False, float_format="%.6g")
    return df


if __name__ == "__main__":
    import sys

    write_midlines(sys.argv[1])
