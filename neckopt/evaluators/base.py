"""The evaluator protocol (DESIGN.md §5): a batch of parameter dicts in, one RunResult per design out."""
from __future__ import annotations

import hashlib
import re
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

STATUSES = ("ok", "failed", "timeout")
UNSUCCESSFUL = STATUSES[1:]      # the statuses of a run without results (retried, counted as failed)
_PLACEHOLDER = re.compile(r"^\{([A-Za-z_][A-Za-z0-9_]*)\}$")


@dataclass
class RunResult:
    """What one run returns: status, a reason, scalars, histories ``{name: (t, y)}`` (SI), wall time."""

    status: str
    message: str = ""
    scalars: dict = field(default_factory=dict)
    histories: dict = field(default_factory=dict)
    wall_time: float = 0.0
    worker_lost: bool = False     # the run never finished because its worker died (re-submitted)

    @property
    def ok(self) -> bool:
        return self.status == "ok"


class Evaluator(ABC):
    """One backend.  ``vectorised`` backends get the whole batch in one ``evaluate`` call; others
    get one design per call, so the executor can run them concurrently."""

    vectorised: bool = False
    uses_run_dirs: bool = False      # True: evaluate() gets a run folder per design

    def __init__(self, settings, base_dir, constants=None, timeout=None):
        self.settings = settings
        self.base_dir = base_dir
        self.constants = dict(constants or {})
        self.timeout = timeout

    @classmethod
    def check(cls, settings, base_dir, names=()) -> list[tuple[tuple, str]]:
        """Problems with the settings found before any run: ``[(key path, message)]``;
        ``names`` are the parameters and constants a placeholder may use."""
        return []

    @classmethod
    def inputs(cls, settings, base_dir) -> dict[str, str]:
        """What besides the settings decides a run's result, as ``{what: digest}``: the files the
        backend reads and the code it runs.  ``--resume`` refuses to reuse stored runs when one
        of them changed."""
        return {}

    @abstractmethod
    def evaluate(self, designs: list[dict], run_dirs=None) -> list[RunResult]:
        """Evaluate every design (in its run folder when ``uses_run_dirs``); never raise for a
        failing design (return ``failed``)."""


def digest(*paths) -> str:
    """SHA-256 (16 hex digits) of the contents of the files ``paths`` in order; "missing" for a
    file that is not there."""
    h = hashlib.sha256()
    for p in paths:
        try:
            h.update(Path(p).read_bytes())
        except OSError:
            return "missing"
        h.update(b"\0")
    return h.hexdigest()[:16]


def substitute(obj, values: dict):
    """Replace string values ``"{NAME}"`` (anywhere inside ``obj``) by ``values[NAME]``."""
    if isinstance(obj, str):
        m = _PLACEHOLDER.match(obj)
        return values[m.group(1)] if m else obj
    if isinstance(obj, dict):
        return {k: substitute(v, values) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(substitute(v, values) for v in obj)
    return obj


def as_history(value):
    """``(t, y)`` as two 1-D float arrays of equal length, or raise ValueError."""
    if isinstance(value, dict) and {"t", "y"} <= set(value):
        t, y = value["t"], value["y"]
    else:
        t, y = value
    t, y = np.asarray(t, float).ravel(), np.asarray(y, float).ravel()
    if len(t) != len(y) or len(t) < 2:
        raise ValueError(f"a history needs matching t and y of at least 2 samples (got {len(t)} and {len(y)})")
    return t, y
