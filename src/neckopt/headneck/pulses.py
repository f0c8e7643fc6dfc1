"""Sled and T1 pulses: closed-form shapes, a pulse matched to delta-v, mean and peak, and CSV files.

Every function returns the sled's x acceleration (m/s², + = forward, the direction the struck car
is pushed) sampled at the times given (s).  Closed forms from head-neck-model-data.md §7.1:
half-sine of peak A and velocity change dV lasts ``T = pi dV / (2 A)``; its mean is ``2 A / pi``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.optimize import brentq
from scipy.special import gammaln


def half_sine(t, delta_v: float, peak: float, onset: float = 0.0):
    """``peak * sin(pi (t - onset) / T)`` on ``[onset, onset + T]``, ``T = pi delta_v / (2 peak)``."""
    T = math.pi * delta_v / (2.0 * peak)
    x = (np.asarray(t, float) - onset) / T
    return np.where((x >= 0) & (x <= 1), peak * np.sin(np.pi * np.clip(x, 0, 1)), 0.0)


def trapezoid(t, delta_v: float, peak: float, rise: float, onset: float = 0.0):
    """Linear rise and fall of ``rise`` seconds each around a plateau at ``peak``; the duration
    ``T = delta_v / peak + rise`` gives the area ``delta_v``."""
    T = delta_v / peak + rise
    if 2 * rise > T:
        raise ValueError(
            f"rise ({rise} s) too long for delta_v {delta_v} m/s at peak {peak} m/s²: "
            f"the pulse would last only {T:.4f} s"
        )
    s = np.asarray(t, float) - onset
    up = np.clip(s / rise, 0, 1) if rise > 0 else (s >= 0).astype(float)
    down = np.clip((T - s) / rise, 0, 1) if rise > 0 else (s <= T).astype(float)
    return np.where((s >= 0) & (s <= T), peak * np.minimum(up, down), 0.0)


def _sine_power_mean(p: float) -> float:
    """Mean of ``sin(x)**p`` over ``[0, pi]``: ``Gamma((p+1)/2) / (sqrt(pi) Gamma(p/2 + 1))``."""
    return math.exp(gammaln((p + 1) / 2) - gammaln(p / 2 + 1)) / math.sqrt(math.pi)


def matched(t, delta_v: float, mean: float, peak: float, onset: float = 0.0):
    """A smooth pulse ``peak * sin(pi s / T)**p`` with the given velocity change, mean and peak
    acceleration (the real-world pulses of the thesis' Table 3.1, recorded as dV, mean, peak):
    ``T = delta_v / mean`` and ``p`` solves mean(sin**p) = mean / peak (p = 1 is the half-sine)."""
    if not 0 < mean < peak:
        raise ValueError(f"the mean acceleration ({mean}) must be positive and below the peak ({peak})")
    ratio = mean / peak
    p = brentq(lambda q: _sine_power_mean(q) - ratio, 1e-6, 1e4, xtol=1e-12)
    T = delta_v / mean
    x = (np.asarray(t, float) - onset) / T
    return np.where((x >= 0) & (x <= 1), peak * np.sin(np.pi * np.clip(x, 0, 1)) ** p, 0.0)


def file_path(base_dir, name) -> Path:
    """A pulse file named in the settings: relative to the study file's folder unless absolute."""
    p = Path(name)
    return p if p.is_absolute() or base_dir is None else Path(base_dir) / p


def read_csv(path, columns=("sled_ax",), aliases=None):
    """A pulse file: a ``time`` column (s) and the named columns; ``aliases`` maps a column name to
    accepted alternatives (``t1_ax`` for ``sled_ax`` in PMHS files, where T1 is the sled).
    Returns ``{"time": t, name: values}``; raises ValueError with what is wrong."""
    import pandas as pd

    try:
        df = pd.read_csv(path)
    except Exception as exc:
        raise ValueError(f"cannot read pulse file {path}: {exc}") from None
    aliases = aliases or {}
    out = {}
    if "time" not in df.columns:
        raise ValueError(f"pulse file {path}: no 'time' column (found {', '.join(map(str, df.columns))})")
    t = df["time"].to_numpy(float)
    if len(t) < 2 or not np.all(np.diff(t) > 0):
        raise ValueError(f"pulse file {path}: 'time' must have at least 2 strictly increasing values")
    out["time"] = t
    for name in df.columns:
        if name != "time":
            col = df[name].to_numpy(float)
            if not np.all(np.isfinite(col)):
                raise ValueError(f"pulse file {path}: column {name!r} has missing or non-numeric values")
            out[name] = col
    for name in columns:
        if name not in out:
            alt = [a for a in aliases.get(name, ()) if a in out]
            if not alt:
                raise ValueError(
                    f"pulse file {path}: no {name!r} column"
                    + (f" (or {', '.join(aliases[name])})" if aliases.get(name) else "")
                )
            out[name] = out[alt[0]]
    return out
