"""The evaluator protocol: a batch of parameter dicts in, one RunResult per design out
(docs/architecture.md)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from ..errors import NeckoptError

STATUSES = ("ok", "failed", "timeout")
UNSUCCESSFUL = STATUSES[1:]  # the statuses of a run without results (retried, counted as failed)


class SettingsError(NeckoptError):
    """An evaluator cannot be made from its settings (``key``: the path under ``evaluator``)."""

    def __init__(self, key: tuple, message: str):
        super().__init__(message)
        self.key = key


@dataclass
class RunResult:
    """What one run returns: status, a reason, scalars, histories ``{name: (t, y)}`` (SI), wall time."""

    status: str
    message: str = ""
    scalars: dict = field(default_factory=dict)
    histories: dict = field(default_factory=dict)
    wall_time: float = 0.0
    worker_lost: bool = False  # the run never finished because its worker died (re-submitted)
    interval: tuple | None = None  # (start, end) epoch s of the evaluator call (not stored)

    @property
    def ok(self) -> bool:
        return self.status == "ok"


class Evaluator(ABC):
    """One backend.  ``vectorised`` backends get the whole batch in one ``evaluate`` call; others
    get one design per call, so the executor can run them concurrently."""

    vectorised: bool = False
    uses_run_dirs: bool = False  # True: evaluate() gets a run folder per design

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

    def abort(self):
        """Stop what runs in this process now (an interrupted study); a no-op where nothing can."""

    @abstractmethod
    def evaluate(self, designs: list[dict], run_dirs=None) -> list[RunResult]:
        """Evaluate every design (in its run folder when ``uses_run_dirs``); never raise for a
        failing design (return ``failed``)."""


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
