"""ISO/TS 18571 objective rating of non-ambiguous signals, as the TU Graz / VSI reference
implementation computes it (docs/reference/rating-and-injury-metrics.md §3.2).

Corridor score Z (a_0 0.05, b_0 0.5, k_Z 2), phase score E_P (Pearson correlation over shifts up
to ε_P = 1 - init_min = 20 % of N, left before right, the smallest shift on ties; k_P 1),
magnitude score E_M (banded DTW, squared cost, Sakoe–Chiba band ceil(0.1 n) - 1; ε_M 0.5,
k_M 1), slope score E_S (central differences, 9-point moving average with 1/3/5/7-point ends;
ε_S 2), overall R = 0.4 Z + 0.2 E_P + 0.2 E_M + 0.2 E_S.  Signals at 10 kHz on one grid.
"""

from __future__ import annotations

import math

import numpy as np

from ._dtw import warped_abs_sums
from .signals import common_grid, cross_correlation, resample

RATE = 10_000.0


def iso18571(
    reference,
    comparison,
    *,
    k_z=2,
    k_p=1,
    k_m=1,
    eps_m=0.5,
    e_s=2.0,
    init_min=0.8,
    a_0=0.05,
    b_0=0.5,
    w_z=0.4,
    w_p=0.2,
    w_m=0.2,
    w_s=0.2,
    rate=RATE,
    t_min=None,
    t_max=None,
) -> dict:
    """Rate ``comparison`` against ``reference``.

    Each is either ``(t, y)`` (then both are resampled to ``rate`` Hz on their common interval,
    or on ``[t_min, t_max]``) or a 1-D array already on a common ``rate`` grid.  Returns
    ``{"total", "corridor", "phase", "magnitude", "slope", "shift"}`` (shift in samples,
    positive when the comparison lags)."""
    if abs(w_z + w_p + w_m + w_s - 1.0) > 1e-12:
        raise ValueError("the weights w_z, w_p, w_m, w_s must sum to 1")
    T, C = _on_grid(reference, comparison, rate, t_min, t_max)
    N = len(T)
    if N < 10:
        raise ValueError(f"ISO/TS 18571 needs at least 10 samples on the common grid (got {N})")
    z = corridor(T, C, a_0, b_0, k_z)
    max_shift = round(1.0 - init_min, 2)
    n_eps, lag, Ts, Cs = _best_shift(T, C, max_shift)
    thr = N * max_shift
    if n_eps == 0:
        e_p = 1.0
    elif n_eps >= thr:
        e_p = 0.0
    else:
        e_p = ((thr - n_eps) / thr) ** k_p
    e_m = magnitude(Ts, Cs, eps_m, k_m)
    e_sl = slope(Ts, Cs, e_s, 1.0 / rate)
    total = w_z * z + w_p * e_p + w_m * e_m + w_s * e_sl
    return {
        "total": float(total),
        "corridor": float(z),
        "phase": float(e_p),
        "magnitude": float(e_m),
        "slope": float(e_sl),
        "shift": int(lag),
    }


def _on_grid(reference, comparison, rate, t_min, t_max):
    if isinstance(reference, tuple) or isinstance(comparison, tuple):
        (tr, yr), (tc, yc) = reference, comparison
        grid = common_grid(tr, tc, rate, t_min, t_max)
        return resample(tr, yr, grid), resample(tc, yc, grid)
    T, C = np.asarray(reference, float).ravel(), np.asarray(comparison, float).ravel()
    if T.shape != C.shape:
        raise ValueError(
            f"reference and comparison differ in length ({len(T)} and {len(C)}); pass (t, y) pairs to resample"
        )
    return T, C


def corridor(T, C, a_0=0.05, b_0=0.5, k_z=2) -> float:
    """Share of points inside the inner corridor a_0·max|T|, falling as a power k_z to 0 at b_0·max|T|."""
    t_norm = float(np.max(np.abs(T)))
    inner, outer = a_0 * t_norm, b_0 * t_norm
    d = np.abs(C - T)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = ((outer - d) / (outer - inner)) ** k_z
    c[d < inner] = 1.0
    c[d > outer] = 0.0
    return float(np.mean(c))


def _best_shift(T, C, max_shift):
    """Pearson correlation of every shift n = 0..floor(max_shift·N), comparison moved left
    (T[:-n] with C[n:]) and right (T[n:] with C[:-n]); the first maximum in the order
    n = 0, (1 left, 1 right), (2 left, 2 right), ... wins (ISO's rule for ties)."""
    N = len(T)
    W = int(np.floor(N * max_shift) + 1)
    rho0 = _pearson_single(T, C)
    if W <= 1 or not np.isfinite(rho0):
        return 0, 0, T, C
    n = np.arange(1, W)
    left = _pearson_shifts(T, C, n)  # T[:-n], C[n:]
    right = _pearson_shifts(C, T, n)  # C[:-n], T[n:]
    seq = np.empty(1 + 2 * len(n))
    seq[0] = rho0
    seq[1::2], seq[2::2] = left, right
    seq = np.where(np.isfinite(seq), seq, -np.inf)
    k = int(np.argmax(seq))
    if k == 0:
        return 0, 0, T, C
    m = int(n[(k - 1) // 2])
    if k % 2 == 1:  # comparison moved left: it lagged
        return m, m, T[:-m], C[m:]
    return m, -m, T[m:], C[:-m]


def _pearson_single(a, b):
    a = a - a.mean()
    b = b - b.mean()
    den = math.sqrt(float(a @ a) * float(b @ b))
    return float(a @ b) / den if den > 0 else float("nan")


def _pearson_shifts(A, B, n):
    """Pearson r of A[:N-k] with B[k:] for every k in ``n`` (cumulative sums + one correlation)."""
    N = len(A)
    A = A - A.mean()
    B = B - B.mean()
    L = N - n
    cA, cA2 = np.concatenate([[0.0], np.cumsum(A)]), np.concatenate([[0.0], np.cumsum(A * A)])
    cB, cB2 = np.concatenate([[0.0], np.cumsum(B)]), np.concatenate([[0.0], np.cumsum(B * B)])
    sa, saa = cA[L], cA2[L]  # sums over A[:L]
    sb, sbb = cB[N] - cB[n], cB2[N] - cB2[n]  # sums over B[k:]
    xc = cross_correlation(B, A)[N - 1 :]  # xc[k] = Σ_i A[i] B[i+k]
    sab = xc[n]
    cov = sab - sa * sb / L
    var = (saa - sa * sa / L) * (sbb - sb * sb / L)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(var > 0, cov / np.sqrt(np.maximum(var, 0.0)), np.nan)


def magnitude(Ts, Cs, eps_m=0.5, k_m=1) -> float:
    """e_M = Σ|C_w - T_w| / Σ|T_w| along the banded DTW path."""
    n = len(Ts)
    w = int(np.ceil(0.1 * n))
    s1, s2 = warped_abs_sums(np.ascontiguousarray(Cs, float), np.ascontiguousarray(Ts, float), max(w, 1))
    e = s1 / s2 if s2 > 0 else (0.0 if s1 == 0 else np.inf)
    if e == 0:
        return 1.0
    if e > eps_m:
        return 0.0
    return ((eps_m - e) / eps_m) ** k_m


def _smoothed_derivative(y, dt):
    d0 = np.gradient(y, dt)
    d = np.empty_like(d0)
    for idx, nr in enumerate((1, 3, 5, 7)):
        d[idx] = np.mean(d0[:nr])
        d[-idx - 1] = np.mean(d0[-nr:])
    d[4:-4] = np.convolve(d0, np.ones(9) / 9, mode="valid")
    return d


def slope(Ts, Cs, e_s=2.0, dt=1e-4) -> float:
    """e_S = Σ|C'_s - T'_s| / Σ|T'_s| of the smoothed derivatives; E_S = (ε_S - e_S)/ε_S."""
    dc, dtt = _smoothed_derivative(Cs, dt), _smoothed_derivative(Ts, dt)
    den = float(np.sum(np.abs(dtt)))
    e = float(np.sum(np.abs(dc - dtt))) / den if den > 0 else np.inf
    if e <= 0:
        return 1.0
    if e >= e_s:
        return 0.0
    return (e_s - e) / e_s
