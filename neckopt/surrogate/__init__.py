"""Response surfaces: polynomial (linear, elliptic, interaction, quadratic), Kriging, RBF and
neural-network ensembles, all ``fit(X, Y, region)`` / ``predict`` / ``gradient`` with
leave-one-out diagnostics; ``Y`` may hold many outputs (the samples of a history)."""
from __future__ import annotations

from ..terms import TERM_SETS
from .polynomial import FitDiagnostics, PolynomialSurface

SURFACES = TERM_SETS + ("kriging", "rbf", "neural")


def make_surface(kind: str, seed=0):
    """A new, unfitted surface of one of :data:`SURFACES`."""
    if kind in TERM_SETS:
        return PolynomialSurface(kind)
    if kind == "kriging":
        from .kriging import KrigingSurface
        return KrigingSurface(seed=seed)
    if kind == "rbf":
        from .rbf import RBFSurface
        return RBFSurface()
    if kind == "neural":
        from .neural import NeuralSurface
        return NeuralSurface(seed=seed)
    raise ValueError(f"unknown surface {kind!r}; choose from {SURFACES}")


__all__ = ["PolynomialSurface", "FitDiagnostics", "make_surface", "SURFACES"]
