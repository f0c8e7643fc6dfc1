"""Multi-objective benchmark problems with known Pareto fronts (Zitzler, Deb & Thiele 2000, ZDT;
Deb, Thiele, Laumanns & Zitzler 2002, DTLZ), as ``python`` evaluators over ``x1 ... xn`` in
[0, 1]: ``zdt1``, ``zdt2``, ``zdt3`` return the scalars ``f1``, ``f2``; ``dtlz2`` returns ``f1``,
``f2``, ``f3``.  Their fronts: ZDT1 f2 = 1 - √f1; ZDT2 f2 = 1 - f1²; ZDT3 f2 = 1 - √f1 -
f1 sin(10π f1) on five pieces; DTLZ2 the unit sphere's positive octant."""
from __future__ import annotations

import numpy as np

from . import instrument


def _x(params):
    return np.array([params[k] for k in sorted(params, key=lambda k: int(k[1:])) if k.startswith("x")], float)


def zdt1_f(x):
    g = 1 + 9 * np.mean(x[1:])
    return np.array([x[0], g * (1 - np.sqrt(x[0] / g))])


def zdt2_f(x):
    g = 1 + 9 * np.mean(x[1:])
    return np.array([x[0], g * (1 - (x[0] / g) ** 2)])


def zdt3_f(x):
    g = 1 + 9 * np.mean(x[1:])
    return np.array([x[0], g * (1 - np.sqrt(x[0] / g) - x[0] / g * np.sin(10 * np.pi * x[0]))])


def dtlz2_f(x, n_obj=3):
    g = np.sum((x[n_obj - 1:] - 0.5) ** 2)
    c, s = np.cos(0.5 * np.pi * x[:n_obj - 1]), np.sin(0.5 * np.pi * x[:n_obj - 1])
    f = [(1 + g) * np.prod(c)]
    for m in range(1, n_obj):
        f.append((1 + g) * np.prod(c[:n_obj - 1 - m]) * s[n_obj - 1 - m])
    return np.array(f)


def _study(f):
    def evaluate(params, **options):
        done = instrument(params, **options)
        return done({"scalars": {f"f{i + 1}": float(v) for i, v in enumerate(f(_x(params)))}})
    evaluate.__name__ = f.__name__[:-2]
    return evaluate


zdt1, zdt2, zdt3, dtlz2 = _study(zdt1_f), _study(zdt2_f), _study(zdt3_f), _study(dtlz2_f)


def true_front(name: str, n: int = 200) -> np.ndarray:
    """Points of the problem's Pareto front (minimised objectives)."""
    if name == "dtlz2":
        u, v = np.meshgrid(np.linspace(0, 1, int(np.sqrt(n))), np.linspace(0, 1, int(np.sqrt(n))))
        a, b = 0.5 * np.pi * u.ravel(), 0.5 * np.pi * v.ravel()
        return np.column_stack([np.cos(a) * np.cos(b), np.cos(a) * np.sin(b), np.sin(a)])
    f1 = np.linspace(0, 1, n)
    x = np.zeros((n, 2))
    x[:, 0] = f1
    F = np.array([{"zdt1": zdt1_f, "zdt2": zdt2_f, "zdt3": zdt3_f}[name](xi) for xi in x])
    from ..metrics.pareto import non_dominated
    return F[non_dominated(F)]
