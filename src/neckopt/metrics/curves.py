"""Curve-matching metrics (pure functions of arrays).

``curve_mse`` is LS-OPT's MSE.  For hysteretic or non-monotonic curves (force–deflection loops,
cross-plots) the discrete Fréchet distance, partial curve mapping (PCM; Witowski et al.) and the
area between curves come from ``similaritymeasures`` (Jekel, Venter, Venter & Stander 2019), a
maintained implementation checked here against a brute-force Fréchet recursion.
"""

from __future__ import annotations

import numpy as np

from .signals import resample


def curve_mse(t_ref, y_ref, t, y, scale=None) -> float:
    """LS-OPT's mean squared error: mean over the target points of ((model - target)/scale)²,
    the model interpolated at the target times, ``scale = max |target|`` unless given
    (LS-OPT MSE composite with unit weights; docs/reference/lsopt-methods.md §4, "Curve matching")."""
    y_ref = np.asarray(y_ref, float)
    s = float(np.max(np.abs(y_ref))) if scale is None else float(scale)
    if s <= 0:
        s = 1.0
    m = resample(t, y, t_ref)
    return float(np.mean(((m - y_ref) / s) ** 2))


def _xy(curve):
    a = np.asarray(curve, float)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError("a curve is an (n, 2) array of (x, y) points")
    return a


def frechet(reference, comparison) -> float:
    """Discrete Fréchet distance between two (n, 2) point sequences (Eiter & Mannila 1994)."""
    import similaritymeasures

    return float(similaritymeasures.frechet_dist(_xy(reference), _xy(comparison)))


def partial_curve_mapping(reference, comparison) -> float:
    """Partial curve mapping value between two (n, 2) curves (similaritymeasures.pcm)."""
    import similaritymeasures

    return float(similaritymeasures.pcm(_xy(reference), _xy(comparison)))


def area_between(reference, comparison) -> float:
    """Area between two (n, 2) curves (similaritymeasures.area_between_two_curves)."""
    import similaritymeasures

    return float(similaritymeasures.area_between_two_curves(_xy(reference), _xy(comparison)))


def dtw(reference, comparison) -> float:
    """Dynamic time warping distance between two (n, 2) curves: the least sum of point-to-point
    distances over monotone alignments (similaritymeasures.dtw; Sakoe & Chiba 1978)."""
    import similaritymeasures

    return float(similaritymeasures.dtw(_xy(reference), _xy(comparison))[0])
