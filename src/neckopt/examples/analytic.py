"""Analytic benchmark functions with known optima (Virtual Library of Simulation Experiments,
https://www.sfu.ca/~ssurjano/; docs/reference/lsopt-methods.md §7.2).  Plain ``f(x)`` versions take arrays;
the study versions take a parameter dict ``{x1, x2, ...}`` and return ``{"scalars": {"f": ...}}``."""

from __future__ import annotations

import numpy as np

from . import instrument

_H3_A = np.array([[3.0, 10, 30], [0.1, 10, 35], [3.0, 10, 30], [0.1, 10, 35]])
_H3_P = 1e-4 * np.array([[3689, 1170, 2673], [4699, 4387, 7470], [1091, 8732, 5547], [381, 5743, 8828]])
_H6_A = np.array(
    [[10, 3, 17, 3.5, 1.7, 8], [0.05, 10, 17, 0.1, 8, 14], [3, 3.5, 1.7, 10, 17, 8], [17, 8, 0.05, 10, 0.1, 14]], float
)
_H6_P = 1e-4 * np.array(
    [
        [1312, 1696, 5569, 124, 8283, 5886],
        [2329, 4135, 8307, 3736, 1004, 9991],
        [2348, 1451, 3522, 2883, 3047, 6650],
        [4047, 8828, 8732, 5743, 1091, 381],
    ]
)
_ALPHA = np.array([1.0, 1.2, 3.0, 3.2])

#: known global minima: name -> (f*, one minimiser)
KNOWN_MINIMA = {
    "hartmann3": (-3.86278, (0.114614, 0.555649, 0.852547)),
    "hartmann6": (-3.32237, (0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573)),
    "branin": (0.397887, (np.pi, 2.275)),
    "six_hump_camel": (-1.0316284535, (0.0898420131, -0.7126564030)),
    "rosenbrock": (0.0, (1.0, 1.0)),
    "booth": (0.0, (1.0, 3.0)),
    "goldstein_price": (3.0, (0.0, -1.0)),
    "shifted_sphere": (0.0, None),  # at sphere_centre(n)
}


def hartmann3_f(x):
    x = np.asarray(x, float)
    return float(-np.sum(_ALPHA * np.exp(-np.sum(_H3_A * (x - _H3_P) ** 2, axis=1))))


def hartmann6_f(x):
    x = np.asarray(x, float)
    return float(-np.sum(_ALPHA * np.exp(-np.sum(_H6_A * (x - _H6_P) ** 2, axis=1))))


def branin_f(x):
    a, b, c, r, s, t = 1.0, 5.1 / (4 * np.pi**2), 5 / np.pi, 6.0, 10.0, 1 / (8 * np.pi)
    return float(a * (x[1] - b * x[0] ** 2 + c * x[0] - r) ** 2 + s * (1 - t) * np.cos(x[0]) + s)


def six_hump_camel_f(x):
    x1, x2 = x
    return float((4 - 2.1 * x1**2 + x1**4 / 3) * x1**2 + x1 * x2 + (-4 + 4 * x2**2) * x2**2)


def rosenbrock_f(x):
    x = np.asarray(x, float)
    return float(np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))


def booth_f(x):
    return float((x[0] + 2 * x[1] - 7) ** 2 + (2 * x[0] + x[1] - 5) ** 2)


def goldstein_price_f(x):
    x1, x2 = x
    a = 1 + (x1 + x2 + 1) ** 2 * (19 - 14 * x1 + 3 * x1**2 - 14 * x2 + 6 * x1 * x2 + 3 * x2**2)
    b = 30 + (2 * x1 - 3 * x2) ** 2 * (18 - 32 * x1 + 12 * x1**2 + 48 * x2 - 36 * x1 * x2 + 27 * x2**2)
    return float(a * b)


def sphere_centre(n: int) -> np.ndarray:
    """The shifted sphere's centre: n values evenly from -2.5 to 3.5 (inside the domain [-5, 5])."""
    return np.linspace(-2.5, 3.5, n) if n > 1 else np.array([1.5])


def shifted_sphere_f(x):
    """Σ (x_i − c_i)², minimum 0 at c = :func:`sphere_centre` (docs/reference/lsopt-methods.md §7.2)."""
    x = np.asarray(x, float)
    return float(np.sum((x - sphere_centre(len(x))) ** 2))


def two_bar_truss_f(x):
    """Weight of the two-bar truss (LS-OPT manual example; Haftka & Gürdal) [R]."""
    return float(x[0] * np.sqrt(1 + x[1] ** 2))


def two_bar_truss_g(x):
    """Normalised member stresses σ1, σ2 (each must stay <= 1) [R]."""
    s = np.sqrt(1 + x[1] ** 2)
    return np.array([0.124 * s * (8 / x[0] + 1 / (x[0] * x[1])), 0.124 * s * (8 / x[0] - 1 / (x[0] * x[1]))])


def _vector(params, n=None):
    keys = sorted((k for k in params if k.startswith("x") and k[1:].isdigit()), key=lambda k: int(k[1:]))
    return np.array([params[k] for k in keys], float)


def _study(f):
    def evaluate(params, shift=0.0, **options):
        done = instrument(params, **options)
        return done({"scalars": {"f": f(_vector(params) - shift)}})

    evaluate.__name__ = f.__name__[:-2]
    evaluate.__doc__ = f"Study form of :func:`{f.__name__}` (optional ``shift`` of the arguments)."
    return evaluate


hartmann3 = _study(hartmann3_f)
hartmann6 = _study(hartmann6_f)
branin = _study(branin_f)
six_hump_camel = _study(six_hump_camel_f)
rosenbrock = _study(rosenbrock_f)
booth = _study(booth_f)
goldstein_price = _study(goldstein_price_f)
shifted_sphere = _study(shifted_sphere_f)


def rosenbrock_residuals(params, **options):
    """Rosenbrock's function as least squares (Moré, Garbow & Hillstrom 1981, problem 1): the
    history ``residual`` at t = 0, 1 s is (10 (x2 − x1²), 1 − x1); against a zero target with
    scale 1, its ``curve_mse`` is f/2, 0 at (1, 1) at the end of the curved valley x2 = x1²."""
    done = instrument(params, **options)
    x1, x2 = _vector(params)
    return done({"histories": {"residual": (np.array([0.0, 1.0]), np.array([10.0 * (x2 - x1**2), 1.0 - x1]))}})


def two_bar_truss(params, **options):
    done = instrument(params, **options)
    x = _vector(params)
    s1, s2 = two_bar_truss_g(x)
    return done({"scalars": {"weight": two_bar_truss_f(x), "stress1": float(s1), "stress2": float(s2)}})
