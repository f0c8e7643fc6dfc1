"""Metrics against formulas, hand calculations, the reference file's vectors and the TU Graz
ISO/TS 18571 reference implementation."""

import numpy as np
import pytest
from scipy import signal

from neckopt import metrics
from neckopt.metrics.cora import CoraReference, auto_interval
from neckopt.metrics.signals import ISO6487_CONSTANT, cfc_coefficients

# ------------------------------------------------------------------ CFC filter


def test_cfc_coefficients_match_the_reference_table_and_a_prewarped_butterworth():
    table = {
        60: (0.0014523675, 1.8893432242, -0.8951526941),
        180: (0.0117962711, 1.6701174633, -0.7173025477),
        600: (0.0971846253, 0.9455740091, -0.3343125102),
        1000: (0.2192314172, 0.3118965450, -0.1888222139),
    }
    for cfc, (a0, b1, b2) in table.items():
        c = cfc_coefficients(1e-4, cfc)
        assert c[0] == pytest.approx(a0, abs=1e-10) and c[1] == pytest.approx(2 * a0, abs=1e-10)
        assert c[3] == pytest.approx(b1, abs=1e-10) and c[4] == pytest.approx(b2, abs=1e-10)
        # independent: scipy's bilinear Butterworth, pre-warped at 2.0775·CFC
        b, a = signal.butter(2, 2.0775 * cfc, fs=1e4)
        assert b == pytest.approx([c[0], c[1], c[2]], rel=1e-9)
        assert a == pytest.approx([1.0, -c[3], -c[4]], rel=1e-9)


def _gain(cfc, f, fs=1e4, constant=2.0775):
    t = np.arange(0, 2.0, 1 / fs)
    x = np.sin(2 * np.pi * f * t)
    y = metrics.cfc_filter(x, 1 / fs, cfc, constant=constant)
    mid = slice(len(t) // 4, 3 * len(t) // 4)
    return np.sqrt(np.mean(y[mid] ** 2) / np.mean(x[mid] ** 2))


def test_cfc_gain_follows_the_j211_magnitude_formula():
    fs, T = 1e4, 1e-4
    for cfc in (60, 180):
        fd = 2.0775 * cfc
        for f in (cfc, 5 / 3 * cfc, fd):
            # the 2-pole section's |H|², squared again by the second pass: the 4-pole amplitude gain
            expected = 1 / (1 + (np.tan(np.pi * f * T) / np.tan(np.pi * fd * T)) ** 4)
            assert _gain(cfc, f, fs) == pytest.approx(expected, rel=2e-3)
        assert _gain(cfc, fd, fs) == pytest.approx(0.5, rel=2e-3)  # -6.02 dB at f_d
    assert 20 * np.log10(_gain(60, 100.0)) == pytest.approx(-3.01, abs=0.02)  # -3 dB at 5/3 CFC
    assert 20 * np.log10(_gain(60, 100.0, constant=ISO6487_CONSTANT)) == pytest.approx(-2.98, abs=0.02)


def test_cfc_filter_keeps_constants_and_the_ends_of_a_record():
    dt = 1e-4
    assert np.allclose(metrics.cfc_filter(np.full(500, 7.5), dt, 60), 7.5)
    t = np.arange(0, 0.2, dt)
    ramp = 3.0 + 20.0 * t  # a signal that does not start at zero
    y = metrics.cfc_filter(ramp, dt, 60)
    assert y[0] == pytest.approx(3.0, abs=1e-3) and y[-1] == pytest.approx(ramp[-1], abs=1e-2)
    with pytest.raises(ValueError, match="CFC 600 needs a sampling rate above 2493 Hz"):
        metrics.cfc_filter(ramp, 1e-2, 600)  # far below the Nyquist requirement


def test_cfc_filter_of_several_records_filters_each_as_it_would_alone():
    """The head-neck model filters every run's accelerations in one call (time the last axis)."""
    y = np.random.default_rng(0).normal(size=(5, 700)).cumsum(axis=1)
    out = metrics.cfc_filter(y, 1e-4, 60)
    assert out.shape == y.shape and all(np.array_equal(r, metrics.cfc_filter(x, 1e-4, 60)) for r, x in zip(out, y))


def test_metrics_cora_is_the_function_after_its_module_was_imported_by_name():
    """Importing ``neckopt.metrics.cora`` binds the submodule to the package's attribute of the
    same name; ``metrics.cora`` and ``metrics.iso18571`` stay the functions (in a fresh process:
    here the order of earlier imports decides)."""
    import subprocess
    import sys

    code = (
        "from neckopt.metrics.cora import CoraReference\nimport neckopt.metrics.iso18571\n"
        "from neckopt import metrics\nfrom neckopt.metrics import cora\n"
        "assert callable(metrics.cora) and callable(metrics.iso18571) and callable(cora), metrics.cora"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


# ------------------------------------------------------------------ NIC


def _half_sine(t, amp=50.0, tau=0.1, delay=0.0):
    s = t - delay
    return np.where((s >= 0) & (s <= tau), amp * np.sin(np.pi * s / tau), 0.0)


def test_nic_hand_cases_of_the_reference_file():
    t = np.arange(0, 0.3, 1e-4)
    zero = np.zeros_like(t)
    hist, mx = metrics.nic(t, zero, np.where(t <= 0.1, 50.0, 0.0), cfc=None)
    assert hist[np.argmin(np.abs(t - 0.1))] == pytest.approx(35.0, rel=1e-3)  # case A: 0.2·50 + 5²
    hist, mx = metrics.nic(t, zero, _half_sine(t), cfc=None)
    assert mx == pytest.approx(14.4966, abs=1e-3)  # case B
    assert t[np.argmax(hist)] == pytest.approx(0.07206, abs=2e-4)
    _, mx = metrics.nic(t, _half_sine(t, delay=0.02), _half_sine(t), cfc=None)
    assert mx == pytest.approx(5.9702, abs=1e-3)  # case C


def test_nic_with_a_head_restraint_contact_window_and_filtering():
    t = np.arange(0, 0.3, 1e-4)
    zero = np.zeros_like(t)
    _, mx = metrics.nic(t, zero, _half_sine(t), t_end=0.05, cfc=None)
    assert mx == pytest.approx(10.0 + (5 / np.pi) ** 2, abs=1e-3)  # analytic NIC(50 ms)
    _, filtered = metrics.nic(t, zero, _half_sine(t))  # CFC 60: a 100 ms pulse passes
    assert filtered == pytest.approx(14.4966, rel=0.01)


def test_relative_displacement_and_iv_nic():
    dx, dz, rel = metrics.relative_displacement(1.0, 0.0, 0.0, 0.0, np.pi / 2, theta_head=0.5)
    assert (dx, dz) == pytest.approx((0.0, -1.0), abs=1e-12) and rel == pytest.approx(0.5 - np.pi / 2)
    out = metrics.iv_nic({"C5/C6": np.array([0.1, -0.05])}, {"C5/C6": (-0.2, 0.25)})
    assert out["C5/C6"] == pytest.approx([0.4, 0.25])


# ------------------------------------------------------------------ CORA


def _cora_case(x_of_y):
    t = np.arange(2000) * 1e-4
    y = _half_sine(t, 1.0)
    return metrics.cora(t, y, x_of_y(t, y))


def test_cora_worked_half_sine_cases_of_the_reference_file():
    cases = {
        "0.9": (lambda t, y: 0.9 * y, dict(corridor=0.9537, phase=1, size=0.81, progression=1, total=0.9531)),
        "1.1": (lambda t, y: 1.1 * y, dict(corridor=0.9537, size=0.8264, total=0.9552)),
        "1.5": (lambda t, y: 1.5 * y, dict(corridor=0.6363, size=0.4444, cross_correlation=0.8611, total=0.7487)),
        "5ms": (
            lambda t, y: _half_sine(t, 1.0, delay=0.005),
            dict(corridor=0.8923, phase=0.8635, size=1, progression=1, cross_correlation=0.9659, total=0.9291),
        ),
    }
    for label, (make, expected) in cases.items():
        r = _cora_case(make)
        for key, value in expected.items():
            assert r[key] == pytest.approx(value, abs=1e-4), (label, key)


def test_cora_identities():
    r = _cora_case(lambda t, y: y)
    assert [r[k] for k in ("total", "corridor", "phase", "size", "progression")] == pytest.approx([1.0] * 5, abs=1e-12)
    shifted = _cora_case(lambda t, y: _half_sine(t, 1.0, delay=0.01))
    assert shifted["size"] == pytest.approx(1) and shifted["progression"] == pytest.approx(1)
    assert shifted["phase"] < 1 and shifted["shift"] == pytest.approx(0.01)
    for s in (0.7, 1.3):
        scaled = _cora_case(lambda t, y: s * y)
        assert scaled["phase"] == 1 and scaled["progression"] == pytest.approx(1)
        assert scaled["size"] == pytest.approx(min(s * s, 1 / (s * s)))


def test_cora_sub_ratings_are_monotonic():
    t = np.arange(2000) * 1e-4
    y = _half_sine(t, 1.0)
    phases = [metrics.cora(t, y, _half_sine(t, 1.0, delay=d))["phase"] for d in np.arange(0, 0.03, 0.002)]
    assert np.all(np.diff(phases) <= 1e-12) and phases[0] == 1 and phases[-1] == 0
    sizes = [metrics.cora(t, y, s * y)["size"] for s in (1.0, 1.2, 1.5, 2.0, 3.0)]
    corridors = [metrics.cora(t, y, s * y)["corridor"] for s in (1.0, 1.2, 1.5, 2.0, 3.0)]
    assert np.all(np.diff(sizes) < 0) and np.all(np.diff(corridors) <= 0)
    rng = np.random.default_rng(0)
    noise = rng.normal(size=len(t))
    prog = [metrics.cora(t, y, y + a * noise)["progression"] for a in (0.0, 0.05, 0.1, 0.2, 0.4)]
    assert np.all(np.diff(prog) < 0)


def test_cora_interval_and_options():
    t = np.arange(3000) * 1e-4
    y = _half_sine(t, 1.0, delay=0.05)
    lo, hi = auto_interval(t, y, 1.0)
    assert 0.05 < lo < 0.06 and 0.14 < hi < 0.151
    r = metrics.cora(t, y, 0.9 * y, interval="auto")
    assert r["t_min"] == pytest.approx(lo, abs=1e-4) and r["t_max"] == pytest.approx(hi, abs=1e-4)
    wide = metrics.cora(t, y, 1.3 * y, b_0=1.0)
    assert wide["corridor"] > metrics.cora(t, y, 1.3 * y)["corridor"]
    with pytest.raises(TypeError, match="unknown CORA options: bogus"):
        metrics.cora(t, y, y, bogus=1)


def test_a_prepared_cora_reference_rates_many_curves_as_cora_does_and_a_zero_width_corridor_is_a_step():
    t = np.arange(1500) * 1e-4
    y = _half_sine(t, 1.0, delay=0.02)
    ref = CoraReference(t, y, t_min=0.01, t_max=0.14)
    for s, d in ((0.8, 0.0), (1.2, 0.004), (2.0, -0.003)):
        x = s * _half_sine(t, 1.0, delay=0.02 + d)
        assert ref.rate(x) == metrics.cora(t, y, x, t_min=0.01, t_max=0.14)
    x = y + np.where(np.arange(len(t)) % 4 == 0, 0.2, 0.05)  # every 4th sample off by 0.2, the rest 0.05
    step = metrics.cora(t, y, x, a_0=0.1, b_0=0.1)["corridor"]  # δ_i = δ_o = 0.1: in 1, out 0
    assert step == pytest.approx(1 - np.mean(np.arange(len(t)) % 4 == 0))


# ------------------------------------------------------------------ ISO/TS 18571


def test_iso18571_readme_examples_of_the_tu_graz_implementation():
    t = np.arange(0, 0.15, 1e-4)
    r = metrics.iso18571(np.sin(20 * t), 1.3 * np.sin(20 * t))
    assert round(r["total"], 3) == 0.713
    parts = (round(r["corridor"], 3), r["phase"], round(r["magnitude"], 3), round(r["slope"], 3))
    assert parts == (0.478, 1.0, 0.76, 0.85)
    t = 0.01 + np.arange(1400) * 1e-4  # the comparison 10 ms late, both on the common interval
    r = metrics.iso18571(np.sin(20 * t), np.sin(20 * (t - 0.01)))
    assert round(r["total"], 3) == 0.815 and r["shift"] == 100 and r["phase"] == pytest.approx(0.6429, abs=1e-4)


def _pairs(n_pairs=50):
    rng = np.random.default_rng(18571)
    out = []
    for k in range(n_pairs):
        N = int(rng.integers(600, 1500))
        t = np.arange(N) * 1e-4
        shape = k % 5
        if shape == 0:
            base = lambda s: np.sin(2 * np.pi * s / (N * 1e-4) * rng.uniform(0.5, 2.5))
        elif shape == 1:
            c, w = rng.uniform(0.3, 0.6) * N * 1e-4, rng.uniform(0.05, 0.2) * N * 1e-4
            base = lambda s, c=c, w=w: np.exp(-(((s - c) / w) ** 2))
        elif shape == 2:
            base = lambda s: np.where(s < 0.5 * N * 1e-4, np.sin(np.pi * s / (0.5 * N * 1e-4)), 0.0)
        elif shape == 3:
            base = lambda s: np.exp(-8 * s / (N * 1e-4)) * np.sin(2 * np.pi * 4 * s / (N * 1e-4))
        else:
            base = lambda s: np.tanh(6 * (s / (N * 1e-4) - 0.4)) + 0.3 * np.sin(12 * s / (N * 1e-4))
        ref = base(t) + 0.02 * rng.normal(size=N) * (k % 3 == 0)
        shift = rng.uniform(-0.15, 0.15) * N * 1e-4
        scale = rng.uniform(0.6, 1.5)
        comp = scale * base(t - shift) + rng.uniform(0, 0.08) * rng.normal(size=N) + rng.uniform(-0.05, 0.05)
        out.append((t, ref, comp))
    return out


@pytest.mark.slow
def test_iso18571_equals_the_tu_graz_reference_on_50_signal_pairs():
    from objective_rating_metrics.rating import ISO18571  # test-only dependency (the [test] extra)

    for i, (t, ref, comp) in enumerate(_pairs()):
        ours = metrics.iso18571(ref, comp)
        theirs = ISO18571(np.column_stack([t, ref]), np.column_stack([t, comp]))
        expect = {
            "corridor": theirs.corridor_rating(-1),
            "phase": theirs.phase_rating(-1),
            "magnitude": theirs.magnitude_rating(-1),
            "slope": theirs.slope_rating(-1),
            "total": theirs.overall_rating(-1),
        }
        for key, value in expect.items():
            assert ours[key] == pytest.approx(value, abs=1e-3), (i, key, ours[key], value)


def test_iso18571_resamples_time_value_pairs_to_10_khz():
    t1 = np.linspace(0, 0.2, 201)  # 1 kHz
    t2 = np.linspace(0, 0.2, 801)
    r = metrics.iso18571((t1, np.sin(20 * t1)), (t2, np.sin(20 * t2)))
    assert r["total"] == pytest.approx(1.0, abs=1e-3)
    with pytest.raises(ValueError, match=r"reference and comparison differ in length \(100 and 90\)"):
        metrics.iso18571(np.ones(100), np.ones(90))


# ------------------------------------------------------------------ curve matching


def _frechet_bruteforce(P, Q):
    n, m = len(P), len(Q)
    d = np.linalg.norm(P[:, None, :] - Q[None, :, :], axis=2)
    ca = np.full((n, m), np.inf)
    for i in range(n):
        for j in range(m):
            prev = (
                0.0
                if i == j == 0
                else min(
                    ca[i - 1, j] if i else np.inf,
                    ca[i, j - 1] if j else np.inf,
                    ca[i - 1, j - 1] if i and j else np.inf,
                )
            )
            ca[i, j] = max(prev, d[i, j])
    return ca[-1, -1]


def test_curve_mapping_metrics():
    rng = np.random.default_rng(3)
    P = np.column_stack([np.linspace(0, 1, 40), rng.normal(size=40)])
    Q = np.column_stack([np.linspace(0, 1, 35), rng.normal(size=35)])
    assert metrics.frechet(P, Q) == pytest.approx(_frechet_bruteforce(P, Q))
    loop = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 60)), np.sin(np.linspace(0, 2 * np.pi, 60))])
    assert metrics.frechet(loop, loop) == 0.0
    assert metrics.partial_curve_mapping(loop, loop) == pytest.approx(0.0, abs=1e-9)
    assert metrics.area_between(loop, 1.1 * loop) > 0
