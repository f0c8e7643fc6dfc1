"""Metrics: pure functions of arrays (curve matching; CFC, NIC, CORA, ISO/TS 18571 to come)."""
from .curves import curve_mse, resample

__all__ = ["curve_mse", "resample"]
