"""CORA (CORrelation and Analysis; Gehre, Gades & Wernicke, ESV 2009, paper 09-0407), clean-room
from docs/reference/rating-and-injury-metrics.md §2 with the CORAplus 4.0.5 defaults (§2.2, verified).

``R = g_1 Z + g_2 E``, ``E = g_v E_V + g_g E_G + g_p E_P``.
  * corridor Z: mean over the interval of 1 inside ``δ_i = a_0 Y_norm + a_sigma σ``, 0 outside
    ``δ_o = b_0 Y_norm + b_sigma σ``, ``((δ_o - |x - y|)/(δ_o - δ_i))^K`` between;
  * cross-correlation: the comparison shifted by ``m Δt`` with ``|m| Δt <= (1 - INT_MIN) T``;
    non-centred ``K_xy(m) = Σ x(t_i + mΔt) y(t_i) / sqrt(Σ x² Σ y²)`` over the overlap, best
    shift ``δ*``; phase ``E_P`` 1 below ``δ_min = D_MIN T``, 0 above ``δ_max = D_MAX T``, a power
    ``K_P`` between; size ``E_G = (Σx²/Σy²)^K_G`` or its inverse, whichever is <= 1; progression
    ``E_V = (½ (K_xy(δ*) + 1))^K_V``.
Recalled, not verified against PDB's manual or binary [L]: the non-centred K_xy, the shift-range
rule from INT_MIN, E_G over the shifted overlap, and the automatic interval of evaluation
(:func:`auto_interval`, a reconstruction).  Prefer an explicit ``t_min``/``t_max`` per signal.
"""

from __future__ import annotations

import numpy as np

from .signals import cross_correlation, resample

DEFAULTS = dict(
    a_0=0.05,
    b_0=0.5,
    k=2,
    a_sigma=0.0,
    b_sigma=0.0,
    d_min=0.01,
    d_max=0.12,
    int_min=0.8,
    k_v=10,
    k_g=1,
    k_p=1,
    g_v=0.5,
    g_g=0.25,
    g_p=0.25,
    g_1=0.5,
    g_2=0.5,
    a_thres=0.03,
    b_thres=0.075,
    a_eval=0.01,
    b_delta_end=0.2,
)


def cora(
    t,
    reference,
    comparison,
    *,
    t_min=None,
    t_max=None,
    interval: str = "explicit",
    y_norm=None,
    sigma=None,
    wf_norm: bool = True,
    **options,
) -> dict:
    """CORA rating of ``comparison`` against ``reference`` sampled at times ``t``.

    ``comparison`` may be an array on ``t`` or a ``(t_c, y_c)`` pair (interpolated onto ``t``).
    The interval of evaluation is ``[t_min, t_max]`` (default: all of ``t``), or with
    ``interval="auto"`` the reconstructed automatic rule.  ``sigma`` is the standard deviation of
    the reference tests (for a_sigma/b_sigma corridors).  Returns ``{"total", "corridor",
    "cross_correlation", "phase", "size", "progression", "shift", "t_min", "t_max"}`` (shift in s,
    positive when the comparison lags)."""
    ref = CoraReference(
        t,
        reference,
        t_min=t_min,
        t_max=t_max,
        interval=interval,
        y_norm=y_norm,
        sigma=sigma,
        wf_norm=wf_norm,
        **options,
    )
    x = resample(*comparison, ref.t) if isinstance(comparison, tuple) else np.asarray(comparison, float)
    if x.shape != ref.t.shape:
        raise ValueError("t, reference and comparison must have the same length")
    return ref.rate(x)


class CoraReference:
    """A reference curve prepared for CORA (:func:`cora`'s arguments but the comparison): the
    interval, corridors, lags and reference sums are computed once, so rating many comparisons
    (a metamodel optimiser's thousands of predicted curves) costs only what depends on them."""

    def __init__(
        self,
        t,
        reference,
        *,
        t_min=None,
        t_max=None,
        interval: str = "explicit",
        y_norm=None,
        sigma=None,
        wf_norm: bool = True,
        **options,
    ):
        p = {**DEFAULTS, **options}
        unknown = set(options) - set(DEFAULTS)
        if unknown:
            raise TypeError(f"unknown CORA options: {', '.join(sorted(unknown))}")
        self.t = t = np.asarray(t, float)
        y = np.asarray(reference, float)
        if y.shape != t.shape:
            raise ValueError("t, reference and comparison must have the same length")
        s = np.zeros_like(y) if sigma is None else np.broadcast_to(np.asarray(sigma, float), y.shape)
        yn = float(np.max(np.abs(y))) if y_norm is None else float(y_norm)
        if interval == "auto":
            t_min, t_max = auto_interval(t, y, yn, p["a_thres"], p["b_thres"], p["a_eval"], p["b_delta_end"])
        lo = t[0] if t_min is None else t_min
        hi = t[-1] if t_max is None else t_max
        self.mask = m = (t >= lo - 1e-12) & (t <= hi + 1e-12)
        if m.sum() < 3:
            raise ValueError(f"the interval [{lo}, {hi}] holds fewer than 3 samples")
        tt, self.y = t[m], y[m]
        if y_norm is None:
            yn = float(np.max(np.abs(self.y)))
        self.inner, self.outer = p["a_0"] * yn + p["a_sigma"] * s[m], p["b_0"] * yn + p["b_sigma"] * s[m]
        self.k = p["k"]
        width = self.outer - self.inner
        self._inv_width = 1.0 / width if np.all(width > 0) else None  # None: a corridor of zero width
        self.dt = float(np.median(np.diff(tt)))
        T = tt[-1] - tt[0]
        self.t_range = (float(tt[0]), float(tt[-1]))
        # lags m with |m| dt <= (1 - INT_MIN) T; overlap i in [max(0, -m), min(N, N - m)), x index i + m
        N = len(self.y)
        M = min(int(np.floor((1.0 - p["int_min"]) * T / self.dt + 1e-9)), N - 2)
        self.lags = lags = np.arange(-M, M + 1)
        self.i0, self.i1 = np.maximum(0, -lags), np.minimum(N, N - lags)
        cy2 = np.concatenate([[0.0], np.cumsum(self.y * self.y)])
        self.syy = cy2[self.i1] - cy2[self.i0]
        self.order = np.argsort(np.abs(lags), kind="stable")  # 0, -1, 1, -2, 2 ...: smallest shift on ties
        self.dmin, self.dmax = p["d_min"] * T, p["d_max"] * T
        self.p = p
        gv, gg, gp, g1, g2 = p["g_v"], p["g_g"], p["g_p"], p["g_1"], p["g_2"]
        if wf_norm:
            sw, s12 = gv + gg + gp, g1 + g2
            gv, gg, gp, g1, g2 = gv / sw, gg / sw, gp / sw, g1 / s12, g2 / s12
        self.weights = gv, gg, gp, g1, g2

    def rate(self, comparison) -> dict:
        """The CORA rating (the dict of :func:`cora`) of ``comparison``, an array on ``t``."""
        x = np.asarray(comparison, float)[self.mask]
        z = self._corridor(x)
        lag, kxy, ex, ey = self._best_lag(x)
        p = self.p
        delta = abs(lag) * self.dt
        if delta <= self.dmin:
            e_p = 1.0
        elif delta >= self.dmax:
            e_p = 0.0
        else:
            e_p = ((self.dmax - delta) / (self.dmax - self.dmin)) ** p["k_p"]
        if ex == 0 and ey == 0:
            e_g = 1.0
        elif ex == 0 or ey == 0:
            e_g = 0.0
        else:
            e_g = (min(ex, ey) / max(ex, ey)) ** p["k_g"]
        e_v = (0.5 * (kxy + 1.0)) ** p["k_v"]
        gv, gg, gp, g1, g2 = self.weights
        e = gv * e_v + gg * e_g + gp * e_p
        return {
            "total": float(g1 * z + g2 * e),
            "corridor": float(z),
            "cross_correlation": float(e),
            "phase": float(e_p),
            "size": float(e_g),
            "progression": float(e_v),
            "shift": float(lag * self.dt),
            "t_min": self.t_range[0],
            "t_max": self.t_range[1],
        }

    def _corridor(self, x):
        di, do = self.inner, self.outer
        d = np.abs(x - self.y)
        if self._inv_width is not None:  # the clip makes 1 inside δ_i and 0 outside δ_o
            return float(np.mean(np.clip((do - d) * self._inv_width, 0.0, 1.0) ** self.k))
        with np.errstate(invalid="ignore", divide="ignore"):
            c = np.clip((do - d) / (do - di), 0.0, 1.0) ** self.k
        c = np.where(d < di, 1.0, np.where(d > do, 0.0, c))
        return float(np.mean(c))

    def _best_lag(self, x):
        """Shift m (samples) maximising the non-centred K_xy; the smallest |m| wins ties.
        Returns (m, K_xy, Σx², Σy²) over the overlap."""
        N, lags = len(self.y), self.lags
        sxy = cross_correlation(x, self.y)[N - 1 + lags]  # Σ_i x[i+m] y[i]
        cx2 = np.concatenate([[0.0], np.cumsum(x * x)])
        sxx = cx2[self.i1 + lags] - cx2[self.i0 + lags]
        den = np.sqrt(np.maximum(sxx * self.syy, 0.0))
        k = np.divide(sxy, den, out=np.full_like(den, -np.inf), where=den > 0)
        best = self.order[int(np.argmax(k[self.order]))]
        kxy = float(k[best]) if np.isfinite(k[best]) else 0.0
        return int(lags[best]), kxy, float(sxx[best]), float(self.syy[best])


def auto_interval(t, y, y_norm, a_thres=0.03, b_thres=0.075, a_eval=0.01, b_delta_end=0.2):
    """Reconstructed automatic interval of evaluation [L — not verified against PDB's manual]:
    start where |y| first reaches a_thres·Y_norm, end where it last reaches b_thres·Y_norm, both
    extended by a_eval of the length; for a signal that does not return to zero the end is moved
    back to where y enters its final band of ±b_delta_end·Y_norm."""
    a = np.abs(y)
    above_a = np.flatnonzero(a >= a_thres * y_norm)
    above_b = np.flatnonzero(a >= b_thres * y_norm)
    if not len(above_a) or not len(above_b):
        return t[0], t[-1]
    t0, t1 = t[above_a[0]], t[above_b[-1]]
    if b_delta_end > 0:
        outside = np.flatnonzero(np.abs(y - y[-1]) > b_delta_end * y_norm)
        if len(outside) and abs(y[-1]) >= b_thres * y_norm:
            t1 = min(t1, t[min(outside[-1] + 1, len(t) - 1)])
    ext = a_eval * (t1 - t0)
    return max(t[0], t0 - ext), min(t[-1], t1 + ext)
