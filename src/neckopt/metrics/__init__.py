"""Metrics: pure functions of arrays — signal conditioning (CFC filter), injury criteria (NIC,
NDC-style relative motion, IV-NIC), curve ratings (CORA, ISO/TS 18571), curve matching (MSE,
Fréchet, partial curve mapping, DTW) and Pareto fronts.  Each function is imported from its module
on first use (``neckopt check`` need not load numba or scipy.integrate)."""

from __future__ import annotations

import importlib
import sys
import types

_WHERE = {
    "cora": "cora",
    "area_between": "curves",
    "curve_mse": "curves",
    "dtw": "curves",
    "frechet": "curves",
    "partial_curve_mapping": "curves",
    "iv_nic": "injury",
    "nic": "injury",
    "relative_displacement": "injury",
    "iso18571": "iso18571",
    "cfc_coefficients": "signals",
    "cfc_filter": "signals",
    "common_grid": "signals",
    "resample": "signals",
}


def __getattr__(name):
    if name in _WHERE:
        value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Package(types.ModuleType):
    def __setattr__(self, name, value):
        """The import system binds a submodule to this package's attribute of its name when it
        loads it; ``cora`` and ``iso18571`` are also their functions' names, which keep it (else
        ``metrics.cora`` would be the module after ``from neckopt.metrics.cora import ...``)."""
        if isinstance(value, types.ModuleType) and _WHERE.get(name) == name:
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

__all__ = sorted(_WHERE)
