"""A twin-experiment ODE: a base-excited oscillator with cubic stiffening,
``x'' + c x' + k x + k3 x³ = -a_base(t)``, under a half-sine base pulse.

Parameters (mass-normalised): ``k`` in 1/s², ``c`` in 1/s, ``k3`` in 1/(m² s²).  Histories:
``disp`` (relative displacement, m) and ``acc`` (absolute acceleration x'' + a_base, m/s²),
sampled every 1 ms; scalars ``disp_max`` (m) and ``acc_max`` (m/s²).  Fixed-step RK4, 0.1 ms.
The shipped target ``studies/data/oscillator_target.csv`` is ``simulate(TRUTH)`` (no noise):
``python -m neckopt.examples.oscillator studies/data/oscillator_target.csv`` writes it again.
"""

from __future__ import annotations

import sys

import numpy as np

from . import instrument

TRUTH = {"k": 1500.0, "c": 20.0, "k3": 8.0e5}
DURATION, DT, OUT_DT = 0.3, 1e-4, 1e-3
PULSE_PEAK, PULSE_LENGTH = 50.0, 0.1  # m/s², s


def base_acceleration(t, peak=PULSE_PEAK):
    return np.where(t < PULSE_LENGTH, peak * np.sin(np.pi * t / PULSE_LENGTH), 0.0)


def integrate(k, c, k3, duration=DURATION, dt=DT, out_dt=OUT_DT, peak=PULSE_PEAK):
    """RK4 of the oscillator under a base pulse of ``peak`` m/s²; returns t, disp, acc at ``out_dt``."""
    n = int(round(duration / dt))
    every = int(round(out_dt / dt))
    # the pulse at the start, middle and end of every step, computed once (as floats: arithmetic
    # on numpy scalars is ten times slower in the loop); the same numbers as at each call
    t = np.arange(n) * dt
    a_start, a_mid, a_end = (base_acceleration(s, peak).tolist() for s in (t, t + dt / 2, t + dt))

    def rhs(a, x, v):
        return v, -a - c * v - k * x - k3 * x**3

    x = v = 0.0
    ts, xs, accs = [0.0], [0.0], [0.0]
    for i in range(n):
        k1x, k1v = rhs(a_start[i], x, v)
        k2x, k2v = rhs(a_mid[i], x + dt / 2 * k1x, v + dt / 2 * k1v)
        k3x, k3v = rhs(a_mid[i], x + dt / 2 * k2x, v + dt / 2 * k2v)
        k4x, k4v = rhs(a_end[i], x + dt * k3x, v + dt * k3v)
        x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if (i + 1) % every == 0:
            tt = (i + 1) * dt
            ts.append(tt)
            xs.append(x)
            accs.append(-c * v - k * x - k3 * x**3)  # x'' + a_base
    return np.array(ts), np.array(xs), np.array(accs)


def simulate(params, peak: float = PULSE_PEAK, dt: float = DT, **options):
    """The ``python`` evaluator entry: ``params`` has k, c, k3; ``peak``: the base pulse's, m/s²
    (a load case); ``dt``: the RK4 step, s (a divisor of the 1 ms output step)."""
    done = instrument(params, **options)
    t, d, a = integrate(float(params["k"]), float(params["c"]), float(params["k3"]), dt=float(dt), peak=float(peak))
    return done(
        {
            "histories": {"disp": (t, d), "acc": (t, a)},
            "scalars": {"disp_max": float(np.max(d)), "acc_max": float(np.max(np.abs(a)))},
        }
    )


def write_target(path):
    t, d, a = integrate(**TRUTH)
    np.savetxt(path, np.column_stack([t, d, a]), delimiter=",", header="time,disp,acc", comments="", fmt="%.10g")


if __name__ == "__main__":  # pragma: no cover
    write_target(sys.argv[1])
