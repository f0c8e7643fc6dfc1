"""Multi-objective benchmark problems with known Pareto fronts (Zitzler, Deb & Thiele 2000, ZDT;
Deb, Thiele, Laumanns & Zitzler 2002, DTLZ), as ``python`` evaluators over ``x1 ... xn`` in
[0, 1]: ``zdt1``, ``zdt2``, ``zdt3`` return the scalars ``f1``, ``f2``; ``dtlz2`` returns ``f1``,
``f2``, ``f3``.  Their fronts: ZDT1 f2 = 1 - √f1; ZDT2 f2 = 1 - f1²; ZDT3 f2 = 1 - √f1 -
f1 sin(10π f1) on five pieces; DTLZ2 the unit sphere's positive octant.

Their Pareto sets lie on the box's boundary (ZDT: x₂…xₙ = 0) or at its centre (DTLZ2: 0.5), where
space-filling designs put points by construction.  The ``_shifted`` and ``_rotated`` variants
(``zdt1_shifted`` … ``dtlz2_rotated``) keep the fronts and move the Pareto set: u = Q (x − c), the
position variables p = ½ + u_pos / (2a) (clipped to [0, 1], the excess added to g) and the
distance variables z = u_dist, with g = 1 + 9 mean z² (ZDT; smooth at its minimum, as a
calibration's errors are) or Σ z² (DTLZ2).  Shifted: Q = I, a = ½, c = (½ for the positions,
:data:`SHIFT` for the distances); rotated: Q = :func:`rotation` (every variable mixed with every
other), a = :data:`ROTATED_HALF_RANGE`, c = :data:`ROTATED_CENTRE`, so the Pareto set is a
segment (DTLZ2: a parallelogram) inside the box along no axis — rotated problems in the manner
of the CEC 2007 suite (Huang et al. 2007, "Problem definitions for performance assessment of
multi-objective optimization algorithms").  :func:`pareto_set` gives points of the Pareto set
(tests/test_moo.py checks that the rotated ones lie inside the box and reach the classic front)."""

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
    g = np.sum((x[n_obj - 1 :] - 0.5) ** 2)
    c, s = np.cos(0.5 * np.pi * x[: n_obj - 1]), np.sin(0.5 * np.pi * x[: n_obj - 1])
    f = [(1 + g) * np.prod(c)]
    for m in range(1, n_obj):
        f.append((1 + g) * np.prod(c[: n_obj - 1 - m]) * s[n_obj - 1 - m])
    return np.array(f)


#: the distance variables' optimum in the shifted variants (x₂, x₃, … ; DTLZ2 x₃, …)
SHIFT = np.array([0.3, 0.65, 0.45, 0.7, 0.35, 0.6, 0.4, 0.55])
#: the rotated variants: the Pareto set's centre (x₁, x₂, …) and the half-length of a position
#: variable's range along its rotated axis
ROTATED_CENTRE = np.array([0.45, 0.58, 0.4, 0.55, 0.62, 0.42, 0.52, 0.48])
ROTATED_HALF_RANGE = 0.25
#: the plane rotations of :func:`rotation`: angle (rad) of the plane (i, i + 1)
ROTATION_ANGLE = np.pi / 5


def rotation(n: int) -> np.ndarray:
    """A fixed n × n orthogonal matrix: plane rotations by :data:`ROTATION_ANGLE` in the planes
    (0, 1), (1, 2), …, (n − 2, n − 1), then (0, n − 1) — each variable mixed with every other."""
    Q = np.eye(n)
    planes = [(i, i + 1) for i in range(n - 1)] + ([(0, n - 1)] if n > 2 else [])
    for i, j in planes:
        G = np.eye(n)
        c, s = np.cos(ROTATION_ANGLE), np.sin(ROTATION_ANGLE)
        G[i, i], G[i, j], G[j, i], G[j, j] = c, -s, s, c
        Q = G @ Q
    return Q


def _moved(x, m, rotated):
    """``(p, z, excess)`` of a variant: the position variables p (m of them) in [0, 1], the
    distance variables z (0 on the Pareto set) and how far p had to be clipped."""
    n = len(x)
    if rotated:
        a, c, Q = ROTATED_HALF_RANGE, ROTATED_CENTRE[:n], rotation(n)
    else:
        a, c, Q = 0.5, np.r_[np.full(m, 0.5), SHIFT[: n - m]], None
    if n - m > len(SHIFT):
        raise ValueError(f"the shifted and rotated variants have at most {len(SHIFT) + m} variables")
    u = x - c if Q is None else Q @ (x - c)
    p = 0.5 + u[:m] / (2 * a)
    clipped = np.clip(p, 0.0, 1.0)
    return clipped, u[m:], float(np.sum(np.abs(p - clipped)) * 2 * a)


def pareto_set(name: str, n: int, t) -> np.ndarray:
    """Points of a variant's Pareto set: positions ``t`` (k x m, in [0, 1]), distances 0."""
    t = np.atleast_2d(np.asarray(t, float))
    m = t.shape[1]
    if name.endswith("_rotated"):
        u = np.column_stack([(t - 0.5) * 2 * ROTATED_HALF_RANGE, np.zeros((len(t), n - m))])
        return ROTATED_CENTRE[:n] + u @ rotation(n)  # x = c + Qᵀ u
    return np.column_stack([t, np.tile(SHIFT[: n - m], (len(t), 1))])


def _zdt_variant(base, rotated):
    def f(x):
        p, z, excess = _moved(np.asarray(x, float), 1, rotated)
        g = 1 + 9 * np.mean(z**2) + 9 * excess
        return base(p[0], g)

    return f


def _dtlz2_variant(rotated, n_obj=3):
    def f(x):
        p, z, excess = _moved(np.asarray(x, float), n_obj - 1, rotated)
        return _dtlz2(p, np.sum(z**2) + excess, n_obj)

    return f


def _dtlz2(p, g, n_obj):
    c, s = np.cos(0.5 * np.pi * p), np.sin(0.5 * np.pi * p)
    f = [(1 + g) * np.prod(c)]
    for m in range(1, n_obj):
        f.append((1 + g) * np.prod(c[: n_obj - 1 - m]) * s[n_obj - 1 - m])
    return np.array(f)


_ZDT = {
    "zdt1": lambda f1, g: np.array([f1, g * (1 - np.sqrt(f1 / g))]),
    "zdt2": lambda f1, g: np.array([f1, g * (1 - (f1 / g) ** 2)]),
    "zdt3": lambda f1, g: np.array([f1, g * (1 - np.sqrt(f1 / g) - f1 / g * np.sin(10 * np.pi * f1))]),
}
VARIANTS = {
    f"{b}_{kind}": (_zdt_variant(_ZDT[b], kind == "rotated") if b != "dtlz2" else _dtlz2_variant(kind == "rotated"))
    for b in ("zdt1", "zdt2", "zdt3", "dtlz2")
    for kind in ("shifted", "rotated")
}


def _study(f):
    def evaluate(params, **options):
        done = instrument(params, **options)
        return done({"scalars": {f"f{i + 1}": float(v) for i, v in enumerate(f(_x(params)))}})

    evaluate.__name__ = f.__name__[:-2]
    return evaluate


zdt1, zdt2, zdt3, dtlz2 = _study(zdt1_f), _study(zdt2_f), _study(zdt3_f), _study(dtlz2_f)
for _name, _f in VARIANTS.items():
    _f.__name__ = f"{_name}_f"
zdt1_shifted, zdt2_shifted = _study(VARIANTS["zdt1_shifted"]), _study(VARIANTS["zdt2_shifted"])
zdt3_shifted, dtlz2_shifted = _study(VARIANTS["zdt3_shifted"]), _study(VARIANTS["dtlz2_shifted"])
zdt1_rotated, zdt2_rotated = _study(VARIANTS["zdt1_rotated"]), _study(VARIANTS["zdt2_rotated"])
zdt3_rotated, dtlz2_rotated = _study(VARIANTS["zdt3_rotated"]), _study(VARIANTS["dtlz2_rotated"])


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
