"""Signal conditioning: resampling and the SAE J211/1 CFC filter."""

from __future__ import annotations

import numpy as np

#: SAE J211/1 (1995) Appendix C constant; ISO 6487 (and later J211 text, reportedly) use 25/12 [L].
J211_CONSTANT = 2.0775
ISO6487_CONSTANT = 25.0 / 12.0


def resample(t, y, t_new) -> np.ndarray:
    """Linear interpolation of ``(t, y)`` at ``t_new`` (held constant outside ``t``)."""
    return np.interp(np.asarray(t_new, float), np.asarray(t, float), np.asarray(y, float))


def common_grid(t_a, t_b, rate: float, t_min=None, t_max=None) -> np.ndarray:
    """A uniform grid at ``rate`` (Hz) over the overlap of two time ranges (or ``[t_min, t_max]``)."""
    lo = max(float(np.min(t_a)), float(np.min(t_b))) if t_min is None else float(t_min)
    hi = min(float(np.max(t_a)), float(np.max(t_b))) if t_max is None else float(t_max)
    if not hi > lo:
        raise ValueError(f"the curves do not overlap in time ([{lo}, {hi}])")
    n = int(np.floor((hi - lo) * rate + 1e-9)) + 1
    return lo + np.arange(n) / rate


def cfc_coefficients(dt: float, cfc: float, constant: float = J211_CONSTANT):
    """Second-order section of the J211/1 filter (Appendix C, Eq. C1):
    ``ω_d = 2π·CFC·constant``, ``ω_a = tan(ω_d T / 2)``, ``D = 1 + √2 ω_a + ω_a²``,
    ``a0 = a2 = ω_a²/D``, ``a1 = 2 a0``, ``b1 = -2(ω_a² - 1)/D``, ``b2 = (-1 + √2 ω_a - ω_a²)/D``
    for ``Y(t) = a0 X(t) + a1 X(t-1) + a2 X(t-2) + b1 Y(t-1) + b2 Y(t-2)``.
    Returns ``(a0, a1, a2, b1, b2)``."""
    wd = 2.0 * np.pi * cfc * constant
    wa = np.tan(wd * dt / 2.0)
    D = 1.0 + np.sqrt(2.0) * wa + wa**2
    a0 = wa**2 / D
    return a0, 2 * a0, a0, -2.0 * (wa**2 - 1.0) / D, (-1.0 + np.sqrt(2.0) * wa - wa**2) / D


def cfc_filter(y, dt: float, cfc: float = 60, *, constant: float | str = J211_CONSTANT, padding: str = "odd"):
    """Phaseless 4-pole Butterworth CFC filter (SAE J211/1): the 2-pole section run forward and
    backward.  ``constant`` is 2.0775 (J211) or ``"iso"`` (ISO 6487, 25/12).  The record is
    extended at both ends (``odd``: point-reflected about the end value, as scipy's filtfilt;
    ``constant``: the end value held) and the filter starts in its steady state, so a constant
    stays constant and the ends are not pulled towards zero.  ``y`` may hold several records
    (the last axis is time), each filtered as it would be alone."""
    from scipy.signal import filtfilt

    if constant == "iso":
        constant = ISO6487_CONSTANT
    if not 0 < cfc * constant * dt < 0.5:
        raise ValueError(f"CFC {cfc} needs a sampling rate above {2 * cfc * constant:.0f} Hz (got {1 / dt:.0f} Hz)")
    a0, a1, a2, b1, b2 = cfc_coefficients(dt, cfc, float(constant))
    y = np.asarray(y, float)
    padlen = min(y.shape[-1] - 1, max(3 * 3, int(round(0.01 / dt))))  # 10 ms of extension (pyavia's advice)
    return filtfilt([a0, a1, a2], [1.0, -b1, -b2], y, padtype=padding, padlen=padlen)


def cross_correlation(x, y) -> np.ndarray:
    """``out[N - 1 + m] = Σ_i x[i + m] y[i]`` for lags m = -(N-1)..(N-1) (equal lengths N), by FFT
    for long signals (O(N log N)) and directly for short ones."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 512:
        return np.correlate(x, y, mode="full")
    from scipy.signal import fftconvolve

    return fftconvolve(x, y[::-1], mode="full")
