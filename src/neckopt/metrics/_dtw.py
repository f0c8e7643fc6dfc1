"""Banded dynamic time warping with linear memory (numba), for the ISO/TS 18571 magnitude score.

Squared local cost, steps (-1, 0), (0, -1), (-1, -1) of weight 1, Sakoe–Chiba band
``|i - j| <= w - 1``.  Instead of storing the cost matrix and backtracking, each cell carries the
sums Σ|c_i - t_j| and Σ|t_j| along its best path; predecessors are chosen in the order vertical,
horizontal, diagonal with strict comparisons, which is the tie rule of the backtracking in the
TU Graz reference (``dtwalign``), so the warped sums are the same.  Memory O(w), time O(n w).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def warped_abs_sums(c, t, w):
    """``(Σ|c_w - t_w|, Σ|t_w|)`` along the optimal banded warping path of ``c`` against ``t``."""
    n = c.shape[0]
    m = t.shape[0]
    width = 2 * w - 1
    inf = np.inf
    d_prev = np.full(width, inf)
    s1_prev = np.zeros(width)
    s2_prev = np.zeros(width)
    d_cur = np.full(width, inf)
    s1_cur = np.zeros(width)
    s2_cur = np.zeros(width)
    # Every predecessor read is a band cell written in this or the previous row (the bounds keep
    # out the others), so rows are never cleared; the horizontal predecessor is carried along.
    for i in range(n):
        ci = c[i]
        j_lo = max(0, i - w + 1)
        j_hi = min(m - 1, i + w - 1)
        left_d = inf
        left_s1 = 0.0
        left_s2 = 0.0
        for j in range(j_lo, j_hi + 1):
            b = j - i + w - 1
            diff = ci - t[j]
            ad = diff if diff >= 0.0 else -diff
            at = t[j] if t[j] >= 0.0 else -t[j]
            if i == 0 and j == 0:
                best, s1, s2 = 0.0, 0.0, 0.0
            else:
                best, s1, s2 = inf, 0.0, 0.0
                if i > 0 and b + 1 < width:  # vertical (i-1, j)
                    v = d_prev[b + 1]
                    if v < best:
                        best, s1, s2 = v, s1_prev[b + 1], s2_prev[b + 1]
                if left_d < best:  # horizontal (i, j-1)
                    best, s1, s2 = left_d, left_s1, left_s2
                if i > 0 and j > 0:  # diagonal (i-1, j-1)
                    v = d_prev[b]
                    if v < best:
                        best, s1, s2 = v, s1_prev[b], s2_prev[b]
            left_d = best + diff * diff
            left_s1 = s1 + ad
            left_s2 = s2 + at
            d_cur[b] = left_d
            s1_cur[b] = left_s1
            s2_cur[b] = left_s2
        d_prev, d_cur = d_cur, d_prev
        s1_prev, s1_cur = s1_cur, s1_prev
        s2_prev, s2_cur = s2_cur, s2_prev
    b = (m - 1) - (n - 1) + w - 1
    return s1_prev[b], s2_prev[b]
