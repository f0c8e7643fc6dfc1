"""Classical designs in normalised coordinates ``[-1, 1]ⁿ``: Latin hypercube, space filling,
full factorial (pyDOE3), Koshal."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from ..registry import Options
from ..terms import n_terms
from .base import Design


def lhs(n: int, n_points: int, rng) -> np.ndarray:
    """Plain Latin hypercube (scipy.stats.qmc)."""
    from scipy.stats import qmc

    return qmc.LatinHypercube(n, rng=np.random.default_rng(rng)).random(n_points) * 2 - 1


def space_filling(n: int, n_points: int, rng) -> np.ndarray:
    """Latin hypercube optimised for low centred discrepancy (scipy ``random-cd``;
    python-ecosystem.md §3.3: min distance 0.38 vs 0.12 for plain LHS, 5-D/30 points)."""
    from scipy.stats import qmc

    return qmc.LatinHypercube(n, optimization="random-cd", rng=np.random.default_rng(rng)).random(n_points) * 2 - 1


def maximin_augment(n: int, n_points: int, fixed, rng, oversample: int = 20) -> np.ndarray:
    """``n_points`` new points that keep away from ``fixed`` and from each other: greedy maximin
    selection from a space-filling candidate set (``oversample`` candidates per point)."""
    cand = space_filling(n, max(oversample * n_points, 2 * n_points), rng)
    chosen = []
    pts = np.atleast_2d(fixed)
    dmin = np.min(np.linalg.norm(cand[:, None, :] - pts[None, :, :], axis=2), axis=1)
    for _ in range(n_points):
        j = int(np.argmax(dmin))
        chosen.append(cand[j])
        dmin = np.minimum(dmin, np.linalg.norm(cand - cand[j], axis=1))
        dmin[j] = -np.inf
    return np.array(chosen)


def full_factorial(n: int, levels: int = 3) -> np.ndarray:
    """All ``levelsⁿ`` grid points (pyDOE3 ``fullfact`` gives level indices 0..L-1)."""
    import pyDOE3

    idx = pyDOE3.fullfact([levels] * n)
    return -1.0 + 2.0 * idx / (levels - 1)


def koshal(n: int, order: str = "linear") -> np.ndarray:
    """Koshal designs: the centre and one point per variable at +1 (linear, n+1 points); for a
    quadratic model also -1 per variable and +1/+1 per pair ((n+1)(n+2)/2 points)."""
    eye = np.eye(n)
    pts = [np.zeros(n)] + list(eye)
    if order in ("elliptic", "quadratic"):
        pts += list(-eye)
    if order in ("interaction", "quadratic"):
        pts += [eye[i] + eye[j] for i in range(n) for j in range(i + 1, n)]
    return np.array(pts)


class LatinHypercube(Design):
    @classmethod
    def make(cls, n, n_points, term_set, rng, *, fixed=None, exclude=None, options=None):
        return lhs(n, n_points, rng)


class SpaceFilling(Design):
    """A discrepancy-optimised Latin hypercube; with fixed points, a maximin augmentation."""

    @classmethod
    def make(cls, n, n_points, term_set, rng, *, fixed=None, exclude=None, options=None):
        return space_filling(n, n_points, rng) if fixed is None else maximin_augment(n, n_points, fixed, rng)


class FullFactorialOptions(Options):
    """Options of the full factorial design (design: full_factorial)."""

    levels: int = Field(3, ge=2, le=11, description="levels per variable")


class FullFactorial(Design):
    Options = FullFactorialOptions
    options_key = "full_factorial"

    @classmethod
    def fixed_count(cls, n, term_set, options):
        return options.levels**n

    @classmethod
    def make(cls, n, n_points, term_set, rng, *, fixed=None, exclude=None, options=None):
        return full_factorial(n, options.levels)


class Koshal(Design):
    @classmethod
    def fixed_count(cls, n, term_set, options):
        return n_terms(term_set, n)

    @classmethod
    def make(cls, n, n_points, term_set, rng, *, fixed=None, exclude=None, options=None):
        return koshal(n, term_set)
