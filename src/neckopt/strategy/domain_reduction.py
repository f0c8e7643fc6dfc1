"""SRSM domain reduction (Stander & Craig 2002), per variable (docs/reference/lsopt-methods.md §1.2).

``d = 2 (x_k - x_{k-1}) / r_{k-1}``, ``c = d_k d_{k-1}``, ``ĉ = sign(c) sqrt|c|``,
``γ = ½[γ_pan (1 + ĉ) + γ_osc (1 - ĉ)]``, ``λ = η + |d| (γ - η)``, ``r_k = λ r_{k-1}``; the new
region is centred on ``x_k`` and kept inside the bounds (shifted, or trimmed), never narrower than
the minimum range.

:func:`end_game_range` is the end-game's variant (neckopt's, E): zoom by η, but grow by 1/η in
a parameter whose optimum is on the region's edge (trust-region expansion after a step to the
bound: Conn, Gould & Toint 2000, §6.1) and keep the range of one on the weak direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..space import Region, Space


@dataclass(frozen=True)
class Move:
    d: np.ndarray  # normalised move of this iteration
    c_hat: np.ndarray
    gamma: np.ndarray
    contraction: np.ndarray  # λ
    range: np.ndarray  # r_k


def contraction(x_prev, x_cur, r_prev, d_prev, *, gamma_pan=1.0, gamma_osc=0.6, eta=0.6) -> Move:
    """One update of the Stander–Craig rule; ``r_prev`` is the range in which ``x_cur`` was found."""
    x_prev, x_cur, r_prev, d_prev = (np.asarray(a, float) for a in (x_prev, x_cur, r_prev, d_prev))
    d = 2.0 * (x_cur - x_prev) / r_prev
    c = d * d_prev
    c_hat = np.sign(c) * np.sqrt(np.abs(c))
    gamma = 0.5 * (gamma_pan * (1.0 + c_hat) + gamma_osc * (1.0 - c_hat))
    lam = eta + np.abs(d) * (gamma - eta)
    return Move(d, c_hat, gamma, lam, lam * r_prev)


def next_region(
    space: Space,
    x_prev,
    x_cur,
    r_prev,
    d_prev,
    *,
    gamma_pan=1.0,
    gamma_osc=0.6,
    eta=0.6,
    min_range=0.01,
    boundary="shift",
) -> tuple[Region, Move]:
    """The region of the next iteration and the move that made it."""
    mv = contraction(x_prev, x_cur, r_prev, d_prev, gamma_pan=gamma_pan, gamma_osc=gamma_osc, eta=eta)
    full = space.upper - space.lower
    r = np.clip(mv.range, min_range * full, full)
    mv = Move(mv.d, mv.c_hat, mv.gamma, mv.contraction, r)
    return space.region_around(x_cur, r, boundary), mv


#: within this fraction of the region's width of an edge, an optimum is on the edge (E)
EDGE = 0.01


def end_game_range(space: Space, region: Region, x_cur, r_prev, *, eta=0.6, min_range=0.01, keep=None) -> np.ndarray:
    """The end-game's next range: ``η r_prev``, except ``r_prev / η`` where ``x_cur`` is on (within
    :data:`EDGE` of its width) an edge of ``region`` that is not a bound of the space, and at least
    ``r_prev`` where ``keep`` (a boolean mask: the parameters on the weakest direction of
    ill-conditioned surfaces)."""
    full = space.upper - space.lower
    x_cur, r_prev = np.asarray(x_cur, float), np.asarray(r_prev, float)
    near = EDGE * (region.upper - region.lower)  # an optimiser stops a hair inside a bound
    tiny = 1e-9 * full
    edge = ((x_cur <= region.lower + near) & (region.lower > space.lower + tiny)) | (
        (x_cur >= region.upper - near) & (region.upper < space.upper - tiny)
    )
    r = np.where(edge, r_prev / eta, r_prev * eta)
    if keep is not None:
        r = np.where(keep, np.maximum(r, r_prev), r)
    return np.clip(r, min_range * full, full)
