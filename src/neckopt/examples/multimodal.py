"""Multimodal test functions relabelled so that no method was developed on them (issue #41): the
classic functions with their coordinates permuted and reflected, or rotated and shifted, each
on the unit cube with its known global minimum moved with it.

Base functions (Virtual Library of Simulation Experiments, https://www.sfu.ca/~ssurjano/):
Hartmann-3/6, Shekel-5/10 (Shekel 1971), Branin rescaled to the unit square (Picheny, Wagner &
Ginsbourger 2013, "A benchmark of kriging-based infill criteria for noisy optimization", §4),
Levy, Ackley and Michalewicz (m = 10).  A variant maps ``u`` in ``[0, 1]^d`` to the base
function's domain by ``p = u[perm]``, ``p -> 1 - p`` where ``reflect``, ``z = lower + (upper -
lower) p``, ``z -> c + R (z - c)`` (c the domain's centre, R a fixed rotation), ``z -> z -
shift``: a permutation, reflection or shift keeps every value; a rotation is used only where the
base function's minimum over all of R^d is the one over its domain (Branin, Levy, Ackley), so
the minimum stays the published one.  :func:`minimiser` is the known minimiser carried back
through the map; tests/test_global_phase.py checks the value there.

The study form: ``evaluator: {type: python, function: "neckopt.examples.multimodal:evaluate",
options: {function: hartmann6_pr}}`` with parameters ``x1 .. xd`` on [0, 1]."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import instrument
from .analytic import hartmann3_f, hartmann6_f

_SHEKEL_A = np.array(
    [
        [4, 4, 4, 4],
        [1, 1, 1, 1],
        [8, 8, 8, 8],
        [6, 6, 6, 6],
        [3, 7, 3, 7],
        [2, 9, 2, 9],
        [5, 5, 3, 3],
        [8, 1, 8, 1],
        [6, 2, 6, 2],
        [7, 3.6, 7, 3.6],
    ],
    float,
)
_SHEKEL_C = 0.1 * np.array([1, 2, 2, 4, 4, 6, 3, 7, 5, 5], float)


def shekel_f(x, m):
    """Shekel's foxholes, m of them: -Σ 1 / (|x - a_i|² + c_i) on [0, 10]^4."""
    x = np.asarray(x, float)
    return float(-np.sum(1.0 / (np.sum((x - _SHEKEL_A[:m]) ** 2, axis=1) + _SHEKEL_C[:m])))


def branin_scaled_f(x):
    """Branin on [0, 1]², rescaled to mean 0 and variance 1 (Picheny et al. 2013, §4)."""
    a, b = 15.0 * x[0] - 5.0, 15.0 * x[1]
    return float(
        ((b - 5.1 * a**2 / (4 * np.pi**2) + 5 * a / np.pi - 6) ** 2 + (10 - 10 / (8 * np.pi)) * np.cos(a) - 44.81)
        / 51.95
    )


def levy_f(x):
    """Levy's function, minimum 0 at (1, ..., 1)."""
    w = 1.0 + (np.asarray(x, float) - 1.0) / 4.0
    inner = np.sum((w[:-1] - 1) ** 2 * (1 + 10 * np.sin(np.pi * w[:-1] + 1) ** 2))
    return float(np.sin(np.pi * w[0]) ** 2 + inner + (w[-1] - 1) ** 2 * (1 + np.sin(2 * np.pi * w[-1]) ** 2))


def ackley_f(x):
    """Ackley's function (a = 20, b = 0.2, c = 2π), minimum 0 at the origin."""
    x = np.asarray(x, float)
    return float(-20 * np.exp(-0.2 * np.sqrt(np.mean(x**2))) - np.exp(np.mean(np.cos(2 * np.pi * x))) + 20 + np.e)


def michalewicz_f(x, m=10):
    """Michalewicz's function -Σ sin(x_i) sin^{2m}(i x_i² / π) on [0, π]^d."""
    x = np.asarray(x, float)
    i = np.arange(1, len(x) + 1)
    return float(-np.sum(np.sin(x) * np.sin(i * x**2 / np.pi) ** (2 * m)))


@dataclass(frozen=True)
class Variant:
    """A base function on its domain, relabelled (see the module docstring)."""

    base: object  # f(x) -> float, x in the base domain
    lower: np.ndarray
    upper: np.ndarray
    optimum: float  # the published global minimum
    x_opt: np.ndarray  # a global minimiser in the base domain
    perm: np.ndarray | None = None
    reflect: np.ndarray | None = None
    rotation: np.ndarray | None = None
    shift: np.ndarray | None = field(default=None)

    @property
    def d(self) -> int:
        return len(self.lower)

    def to_base(self, u):
        p = np.asarray(u, float)
        if self.perm is not None:
            p = p[self.perm]
        if self.reflect is not None:
            p = np.where(self.reflect, 1.0 - p, p)
        z = self.lower + (self.upper - self.lower) * p
        if self.rotation is not None:
            c = 0.5 * (self.lower + self.upper)
            z = c + self.rotation @ (z - c)
        return z - self.shift if self.shift is not None else z

    def __call__(self, u) -> float:
        return self.base(self.to_base(u))


def minimiser(v: Variant) -> np.ndarray:
    """The known minimiser ``v.x_opt`` carried back to the unit cube (the inverse of the map)."""
    z = np.asarray(v.x_opt, float) + (v.shift if v.shift is not None else 0.0)
    if v.rotation is not None:
        c = 0.5 * (v.lower + v.upper)
        z = c + v.rotation.T @ (z - c)
    p = (z - v.lower) / (v.upper - v.lower)
    if v.reflect is not None:
        p = np.where(v.reflect, 1.0 - p, p)
    u = np.empty_like(p)
    if v.perm is not None:
        u[v.perm] = p
    else:
        u = p
    return u


def _rotation(d, seed):
    """A fixed random rotation (QR of a Gaussian matrix, the signs fixed: Mezzadri 2007)."""
    q, r = np.linalg.qr(np.random.default_rng(seed).standard_normal((d, d)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _pr(d, seed):
    """A fixed permutation and reflection mask (half the coordinates, at least one)."""
    rng = np.random.default_rng(seed)
    perm = rng.permutation(d)
    reflect = rng.random(d) < 0.5
    reflect[int(rng.integers(d))] = True
    return perm, reflect


def _ones(d):
    return np.zeros(d), np.ones(d)


#: minimisers in the base domains, by a local search from the published ones (Shekel's and
#: Michalewicz's published ones have 4-6 digits)
_SHEKEL5_X = np.array([4.00003715, 4.00013328, 4.00003715, 4.00013328])
_SHEKEL10_X = np.array([4.00074653, 4.00059294, 3.99966340, 3.99950980])
_MICHALEWICZ5_X = np.array([2.20290552, 1.57079633, 1.28499157, 1.92305847, 1.72046978])

VARIANTS: dict[str, Variant] = {
    "hartmann3_pr": Variant(hartmann3_f, *_ones(3), -3.86278, np.array([0.114614, 0.555649, 0.852547]), *_pr(3, 41)),
    "hartmann6_pr": Variant(
        hartmann6_f,
        *_ones(6),
        -3.32237,
        np.array([0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573]),
        *_pr(6, 42),
    ),
    "shekel5_pr": Variant(lambda x: shekel_f(x, 5), np.zeros(4), 10 * np.ones(4), -10.1532, _SHEKEL5_X, *_pr(4, 43)),
    "shekel10_pr": Variant(lambda x: shekel_f(x, 10), np.zeros(4), 10 * np.ones(4), -10.5364, _SHEKEL10_X, *_pr(4, 44)),
    "branin_rot": Variant(
        branin_scaled_f, *_ones(2), -1.047394, np.array([(np.pi + 5) / 15, 2.275 / 15]), rotation=_rotation(2, 45)
    ),
    "levy5_rot": Variant(
        levy_f,
        -10 * np.ones(5),
        10 * np.ones(5),
        0.0,
        np.ones(5),
        rotation=_rotation(5, 46),
        shift=np.array([3.0, -4.0, 2.5, 1.5, -3.5]),
    ),
    "ackley6_rot": Variant(
        ackley_f,
        -32.768 * np.ones(6),
        32.768 * np.ones(6),
        0.0,
        np.zeros(6),
        rotation=_rotation(6, 47),
        shift=np.array([-9.0, 12.0, 6.5, -14.0, 10.0, -5.5]),
    ),
    "michalewicz5_pr": Variant(michalewicz_f, np.zeros(5), np.pi * np.ones(5), -4.687658, _MICHALEWICZ5_X, *_pr(5, 48)),
}


def evaluate(params, function: str, **options):
    """Study form: ``function`` names a :data:`VARIANTS` entry; parameters ``x1 .. xd``."""
    done = instrument(params, **options)
    v = VARIANTS[function]
    u = np.array([params[f"x{i + 1}"] for i in range(v.d)], float)
    return done({"scalars": {"f": v(u)}})
