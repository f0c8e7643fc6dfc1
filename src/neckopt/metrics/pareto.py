"""Pareto fronts of several minimised objectives: which points are non-dominated, the hypervolume
they dominate (pymoo's exact indicator; Zitzler & Thiele 1998) and a reference point for it."""

from __future__ import annotations

import numpy as np


def non_dominated(F) -> np.ndarray:
    """Mask of the rows of ``F`` (points x objectives, minimised) no other row dominates (at least
    as good in every objective and better in one); of equal rows the first is kept."""
    F = np.atleast_2d(np.asarray(F, float))
    keep = np.ones(len(F), bool)
    for i in range(len(F)):
        if not keep[i]:
            continue
        better_eq = np.all(F <= F[i], axis=1)
        strictly = np.any(F < F[i], axis=1)
        if np.any(better_eq & strictly):
            keep[i] = False
            continue
        same = np.all(F == F[i], axis=1)
        same[: i + 1] = False
        keep[same] = False
    return keep


def hypervolume(F, reference) -> float:
    """The volume the points ``F`` dominate up to ``reference`` (points beyond it count nothing)."""
    from pymoo.indicators.hv import HV

    if reference is None:
        raise ValueError("a hypervolume needs a reference point")
    F = np.atleast_2d(np.asarray(F, float))
    ref = np.asarray(reference, float)
    F = F[np.all(F < ref, axis=1)]
    if not len(F):
        return 0.0
    return float(HV(ref_point=ref)(F))


def reference_point(F, margin: float = 0.1) -> np.ndarray:
    """The worst value of each objective over ``F`` plus ``margin`` of its spread (the nadir of a
    first design, pushed out): a reference every later point of a study improves on."""
    F = np.atleast_2d(np.asarray(F, float))
    worst, best = F.max(axis=0), F.min(axis=0)
    return worst + margin * np.where(worst > best, worst - best, np.maximum(np.abs(worst), 1.0))


def knee_point(F) -> int:
    """Index of the knee of a front ``F`` (points x objectives, minimised): with each objective
    scaled to [0, 1] over the front, the point farthest below the hyperplane through the extremes
    (Σ f = 1), i.e. the least sum of scaled objectives (Das 1999, Struct. Optim. 18: 107–115;
    Deb & Gupta 2011, Eng. Optim. 43: 1175–1204).  Ties: the first."""
    F = np.atleast_2d(np.asarray(F, float))
    lo, hi = F.min(axis=0), F.max(axis=0)
    scaled = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    return int(np.argmin(scaled.sum(axis=1)))
