"""Response surfaces: polynomial surfaces for scalars and history surfaces for curves.

A history surface is a :class:`PolynomialSurface` whose outputs are the samples of a curve on a
common time grid (LS-OPT's behaviour: curve objectives are computed from predicted curves).
"""
from .polynomial import FitDiagnostics, PolynomialSurface

__all__ = ["PolynomialSurface", "FitDiagnostics"]
