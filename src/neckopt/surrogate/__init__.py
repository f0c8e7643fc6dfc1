"""Response surfaces: polynomial (linear, elliptic, interaction, quadratic), Kriging, RBF and
neural-network ensembles, all ``fit(X, Y, region)`` / ``predict`` / ``gradient`` with
leave-one-out diagnostics; ``Y`` may hold many outputs (the samples of a history).  The seam
is :mod:`neckopt.surrogate.base`."""

from __future__ import annotations

from .base import (
    SURFACES,
    FitDiagnostics,
    Surface,
    Surfaces,
    design_terms,
    diagnostics,
    fit_surfaces,
    make_surface,
    min_points,
    one_blas_thread,
    surface_options,
)
from .polynomial import PolynomialSurface

__all__ = [
    "Surface",
    "SURFACES",
    "PolynomialSurface",
    "FitDiagnostics",
    "make_surface",
    "fit_surfaces",
    "Surfaces",
    "design_terms",
    "min_points",
    "diagnostics",
    "one_blas_thread",
    "surface_options",
]
