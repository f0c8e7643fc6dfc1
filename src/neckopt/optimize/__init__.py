"""Metamodel optimisers: ``asa``, ``lfopc`` and ``hybrid_sa`` (ASA then LFOPC, LS-OPT's Hybrid SA).
The seam is :mod:`neckopt.optimize.base` (:class:`Optimizer`, the :data:`OPTIMIZERS` registry)."""

from __future__ import annotations

from .asa import asa
from .base import OPTIMIZERS, Optimizer
from .lfopc import lfop, lfopc
from .problem import OptimizeResult, Problem


def minimize(
    problem: Problem, method: str = "hybrid_sa", *, x0=None, rng=None, options: dict | None = None
) -> OptimizeResult:
    """Minimise ``problem`` with a registered optimiser; seeded and deterministic.  ``options``:
    ``{block: options model}`` (``asa``, ``lfopc``; a block left out takes its defaults)."""
    return OPTIMIZERS.get(method).minimize(problem, x0, rng, options or {})


__all__ = ["minimize", "Problem", "OptimizeResult", "Optimizer", "OPTIMIZERS", "asa", "lfopc", "lfop"]
