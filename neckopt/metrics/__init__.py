"""Metrics: pure functions of arrays — signal conditioning (CFC filter), injury criteria (NIC,
NDC-style relative motion, IV-NIC), curve ratings (CORA, ISO/TS 18571) and curve matching (MSE,
Fréchet, partial curve mapping)."""
from .cora import cora
from .curves import area_between, curve_mse, dtw, frechet, partial_curve_mapping
from .injury import iv_nic, nic, relative_displacement
from .iso18571 import iso18571
from .signals import cfc_coefficients, cfc_filter, common_grid, resample

__all__ = ["cfc_filter", "cfc_coefficients", "resample", "common_grid", "nic", "relative_displacement", "iv_nic",
           "cora", "iso18571", "curve_mse", "frechet", "partial_curve_mapping", "area_between", "dtw"]
