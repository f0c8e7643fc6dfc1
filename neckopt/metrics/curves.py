"""Curve-matching metrics (pure functions of arrays)."""
from __future__ import annotations

import numpy as np


def resample(t, y, t_new) -> np.ndarray:
    """Linear interpolation of ``(t, y)`` at ``t_new`` (held constant outside ``t``)."""
    return np.interp(np.asarray(t_new, float), np.asarray(t, float), np.asarray(y, float))


def curve_mse(t_ref, y_ref, t, y, scale=None) -> float:
    """LS-OPT's mean squared error: mean over the target points of ((model - target)/scale)²,
    the model interpolated at the target times, ``scale = max |target|`` unless given
    (LS-OPT MSE composite with unit weights; lsopt-methods.md §4, "Curve matching")."""
    y_ref = np.asarray(y_ref, float)
    s = float(np.max(np.abs(y_ref))) if scale is None else float(scale)
    if s <= 0:
        s = 1.0
    m = resample(t, y, t_ref)
    return float(np.mean(((m - y_ref) / s) ** 2))
