"""D-optimal point selection by modified Fedorov exchange.

Maximises ``log det(XᵀX)`` over a candidate set (docs/reference/lsopt-methods.md §2).  Swapping design point
``x_i`` for candidate ``x_j`` multiplies the determinant by the Fedorov ratio
``(1 + d(x_j))(1 - d(x_i)) + d(x_i, x_j)²`` with ``d(x, y) = f(x)ᵀ M⁻¹ f(y)`` (Fedorov 1972); the
modified exchange makes the best swap for each design point in turn (Cook & Nachtsheim 1980), and
``M⁻¹`` is updated by two Sherman–Morrison rank-one updates per swap.  Earlier points can be fixed
(augmentation: ``M₀ = Σ f fᵀ`` over them).  Several seeded random starts; the best is kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field

from ..registry import Options
from ..terms import exponents, model_matrix
from .base import Design, DesignError


class DOptimalOptions(Options):
    """Options of the D-optimal design (design: d_optimal)."""

    levels: int = Field(3, ge=2, le=11, description="levels per variable of the candidate grid")
    max_candidates: int = Field(
        5000, ge=10, le=1_000_000, description="above this, a space-filling candidate set is used"
    )
    restarts: int = Field(5, ge=1, le=1000, description="exchange searches from random starts; the best is kept")


class DOptimal(Design):
    """D-optimal points chosen from a candidate grid (or a Latin hypercube for many variables)
    by modified Fedorov exchange, complementing the fixed points."""

    Options = DOptimalOptions
    options_key = "d_optimal"
    discrete_aware = True

    @classmethod
    def make(cls, n, n_points, term_set, rng, *, fixed=None, exclude=None, options=None, axes=None):
        E = exponents(term_set, n)
        n_fixed = 0 if fixed is None else len(fixed)
        levels = options.levels
        # a grid with room to choose: at least twice as many candidates as points
        while levels < 11 and levels**n < 2 * (n_points + n_fixed) and (levels + 2) ** n <= options.max_candidates:
            levels += 2
        if axes is not None:  # discrete variables: their allowed values are the grid's axes
            grid = [np.linspace(-1.0, 1.0, levels) if a is None else np.asarray(a, float) for a in axes]
            if np.prod([len(g) for g in grid], dtype=float) <= options.max_candidates:
                cand = np.array(np.meshgrid(*grid, indexing="ij")).reshape(n, -1).T
            else:
                from .base import snap_to_axes

                cand = np.unique(snap_to_axes(candidate_grid(n, levels, options.max_candidates, rng), axes), axis=0)
        else:
            cand = candidate_grid(n, levels, options.max_candidates, rng)
        res = select(cand, n_points, E, fixed=fixed, exclude=exclude, restarts=options.restarts, rng=rng)
        return cand[res.indices]


@dataclass
class DOptimalResult:
    indices: np.ndarray  # rows of the candidate set chosen
    logdet: float  # log det(XᵀX) of fixed + chosen points
    rank: int


def d_efficiency(F: np.ndarray) -> float:
    """100 · det(XᵀX)^(1/p) / N for a model matrix ``F`` (N x p), pyDOE3's definition."""
    N, p = F.shape
    sign, logdet = np.linalg.slogdet(F.T @ F)
    if sign <= 0:
        return 0.0
    return 100.0 * np.exp(logdet / p) / N


def candidate_grid(n: int, levels: int = 3, max_candidates: int = 5000, rng=None) -> np.ndarray:
    """The ``levelsⁿ`` full-factorial grid on ``[-1, 1]ⁿ``, or for many variables a Latin
    hypercube of ``max_candidates`` points plus the vertices when few.  (Not discrepancy-optimised:
    scipy's ``random-cd`` takes ~10 s on 5000 points in 10-D, and the exchange only needs the
    candidates to cover the region.)"""
    if levels**n <= max_candidates:
        axes = [np.linspace(-1.0, 1.0, levels)] * n
        return np.array(np.meshgrid(*axes, indexing="ij")).reshape(n, -1).T
    from scipy.stats import qmc

    rng = np.random.default_rng(rng)
    lhs = qmc.LatinHypercube(n, rng=rng).random(max_candidates) * 2 - 1
    if 2**n <= max_candidates // 4:
        vertices = np.array(np.meshgrid(*[[-1.0, 1.0]] * n, indexing="ij")).reshape(n, -1).T
        lhs = np.vstack([vertices, lhs])
    return lhs


def select(
    candidates: np.ndarray,
    n_points: int,
    exponents: np.ndarray,
    *,
    fixed: np.ndarray | None = None,
    exclude: np.ndarray | None = None,
    restarts: int = 5,
    rng=None,
    max_sweeps: int = 100,
) -> DOptimalResult:
    """Choose ``n_points`` rows of ``candidates`` (normalised coordinates) maximising log det(XᵀX)
    of the model with term ``exponents``, together with the ``fixed`` points."""
    rng = np.random.default_rng(rng)
    C = np.asarray(candidates, float)
    F = model_matrix(C, exponents)
    p = F.shape[1]
    fixed = np.zeros((0, C.shape[1])) if fixed is None or len(fixed) == 0 else np.atleast_2d(fixed)
    F0 = model_matrix(fixed, exponents) if len(fixed) else np.zeros((0, p))
    # no replicates of fixed points, and none of the excluded ones (e.g. points that failed)
    avoid = [a for a in (fixed, exclude) if a is not None and len(a)]
    if avoid:
        A = np.vstack([np.atleast_2d(a) for a in avoid])
        dist = np.min(np.abs(C[:, None, :] - A[None, :, :]).max(axis=2), axis=1)
        C_idx = np.flatnonzero(dist > 1e-9)
    else:
        C_idx = np.arange(len(C))
    if n_points > len(C_idx):
        raise DesignError(f"{n_points} points requested but only {len(C_idx)} distinct candidates")
    if n_points + len(fixed) < p:
        raise DesignError(f"{n_points + len(fixed)} points cannot fit a model of {p} terms")
    Fc = F[C_idx]
    M0 = F0.T @ F0
    best: DOptimalResult | None = None
    for _ in range(restarts):
        design = _start(Fc, M0, n_points, rng)
        design, logdet = _exchange(Fc, M0, design, rng, max_sweeps)
        if best is None or logdet > best.logdet + 1e-10:
            M = M0 + Fc[design].T @ Fc[design]
            best = DOptimalResult(C_idx[np.sort(design)], logdet, int(np.linalg.matrix_rank(M)))
    if best is None or best.rank < p or not np.isfinite(best.logdet):
        raise DesignError(f"no non-singular design of {n_points} points for a model of {p} terms in this region")
    return best


def _start(F, M0, n_points, rng):
    """Random points, then greedy additions of the largest prediction variance (regularised)."""
    Nc, p = F.shape
    k = max(1, n_points // 2)
    order = rng.permutation(Nc)
    design = list(order[:k])
    scale = max(1.0, float(np.mean(np.sum(F * F, axis=1))))
    M = M0 + F[design].T @ F[design] + 1e-8 * scale * np.eye(p)
    chosen = np.zeros(Nc, bool)
    chosen[design] = True
    while len(design) < n_points:
        Minv = np.linalg.inv(M)
        d = np.einsum("ij,jk,ik->i", F, Minv, F)
        d[chosen] = -np.inf
        j = int(np.argmax(d + 1e-12 * rng.random(Nc)))
        design.append(j)
        chosen[j] = True
        M += np.outer(F[j], F[j])
    return np.array(design)


def _exchange(F, M0, design, rng, max_sweeps):
    Nc, p = F.shape
    design = design.copy()
    in_design = np.zeros(Nc, bool)
    in_design[design] = True
    M = M0 + F[design].T @ F[design]
    sign, logdet = np.linalg.slogdet(M)
    if sign <= 0:
        return design, -np.inf
    for _ in range(max_sweeps):
        Minv = np.linalg.inv(M)
        improved = False
        for pos in rng.permutation(len(design)):
            i = design[pos]
            FM = F @ Minv  # (Nc x p)
            d = np.einsum("ij,ij->i", FM, F)  # d(x_j)
            dij = FM @ F[i]  # d(x_i, x_j)
            ratio = (1.0 + d) * (1.0 - d[i]) + dij**2
            ratio[in_design] = -np.inf
            j = int(np.argmax(ratio))
            if ratio[j] > 1.0 + 1e-9:
                fi, fj = F[i], F[j]
                u = Minv @ fj
                Minv = Minv - np.outer(u, u) / (1.0 + fj @ u)
                w = Minv @ fi
                Minv = Minv + np.outer(w, w) / (1.0 - fi @ w)
                M += np.outer(fj, fj) - np.outer(fi, fi)
                logdet += np.log(ratio[j])
                design[pos] = j
                in_design[i], in_design[j] = False, True
                improved = True
        sign, logdet = np.linalg.slogdet(M)  # re-anchor against round-off
        if not improved:
            break
    return design, logdet
