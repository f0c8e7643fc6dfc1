"""The strategy seam: :class:`Strategy` and the registry :data:`STRATEGIES`.

A strategy decides which points are evaluated and when the study ends: ``run()`` drives a
:class:`~neckopt.strategy.Context` (``ctx.evaluate``, ``ctx.store``, ``ctx.progress``) and returns an
:class:`Outcome`.  Its ``Options`` are keys of the study's ``strategy`` block (shared keys come
from one shared base model); ``uses`` names the keys that apply to it, so the report shows only
those; ``first_design`` is what ``neckopt run --dry-run`` prints.  Every random choice comes from
``ctx.rng(...)`` (the study's seed and a stream id), so a resumed study replays the same points.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..registry import Options, Registry


@dataclass
class Outcome:
    stop_reason: str
    iterations: int
    failed: bool = False


class Strategy(ABC):
    Options: type[Options] | None = None
    #: the keys of the ``strategy`` block that apply to this strategy
    uses: tuple[str, ...] = ("type", "iterations")
    #: it can follow several objectives (a Pareto front)
    multi_objective = False
    #: it samples the parameters' distributions (``distribution``, ``noise``)
    stochastic = False
    #: it keeps probabilistic constraints on its metamodels (reliability-based design)
    reliability_based = False
    #: it optimises on metamodels fitted to the runs' scalar responses and curves (composites
    #: are then computed from predicted scalars: one that reads a history is refused at check)
    fits_metamodels = False
    #: it rates each run's curves against a target that goes back (``monotonic: false``, a loop)
    #: on the runs themselves, fitting no surface along the target's abscissa
    rates_loops = False

    def __init__(self, ctx):
        self.ctx = ctx
        self.spec = ctx.spec
        self.st = ctx.spec.strategy
        self.space = ctx.space

    @classmethod
    def validate(cls, st) -> None:
        """Raise ``ValueError`` for options that do not go together (the message names them)."""

    @classmethod
    def check(cls, spec) -> list[tuple[tuple, str]]:
        """Problems of the strategy against the rest of the study, found before any run:
        ``[(key path, message)]``."""
        return []

    @abstractmethod
    def run(self) -> Outcome:
        """Run the study to its end."""

    def first_design(self) -> list[tuple[str, np.ndarray]]:
        """``[(what it is, points), ...]``: the first batches of runs the strategy submits, up to
        and including its first design, without running anything."""
        return [("the start point", self.start_point()[None, :])]

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        """Evaluations one iteration adds (bench's budget arithmetic)."""
        return 1

    @classmethod
    def rates_runs(cls, spec) -> bool:
        """Every run is rated (CORA, ISO/TS 18571) against the objective's targets when the study
        names no ``ratings``; a strategy of thousands of runs may say no."""
        return True

    @classmethod
    def max_iterations(cls, spec) -> int:
        """The most iterations a study of ``spec`` can run (bench's budget arithmetic)."""
        return getattr(spec.strategy, "iterations", 1)

    def start_point(self) -> np.ndarray:
        return np.array([self.spec.parameters[n].start_value for n in self.space.names])


def physical_memory() -> int:
    """Bytes of memory of this machine (16 GB where the system does not say): what a study's
    arrays are checked against before they are allocated."""
    import os
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):
        return 16 * 2 ** 30


#: ``strategy.type`` -> the Strategy class
STRATEGIES = Registry("strategy", {
    "srsm": "neckopt.strategy.srsm:SRSM",
    "single_stage": "neckopt.strategy.single_stage:SingleStage",
    "sequential": "neckopt.strategy.sequential:Sequential",
    "direct": "neckopt.strategy.direct:Direct",
    "doe": "neckopt.strategy.doe:DOE",
    "moo": "neckopt.strategy.moo:MOO",
    "monte_carlo": "neckopt.strategy.monte_carlo:MonteCarlo",
    "bayes": "neckopt.strategy.bayes:Bayes",
})


def run(ctx) -> Outcome:
    """Run the study's strategy on ``ctx``."""
    return STRATEGIES.get(ctx.spec.strategy.type)(ctx).run()
