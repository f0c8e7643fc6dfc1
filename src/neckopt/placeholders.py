"""Placeholders in a study's evaluator settings: a string value ``"{NAME}"`` (the whole value)
stands for the parameter or constant ``NAME`` of each run (docs/architecture.md)."""

from __future__ import annotations

import re

PLACEHOLDER = re.compile(r"^\{([A-Za-z_][A-Za-z0-9_]*)\}$")


def substitute(obj, values: dict):
    """Replace string values ``"{NAME}"`` (anywhere inside ``obj``) by ``values[NAME]``."""
    if isinstance(obj, str):
        m = PLACEHOLDER.match(obj)
        return values[m.group(1)] if m else obj
    if isinstance(obj, dict):
        return {k: substitute(v, values) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(substitute(v, values) for v in obj)
    return obj
