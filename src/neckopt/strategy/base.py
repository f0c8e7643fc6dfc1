"""The strategy seam: :class:`Strategy` and the registry :data:`STRATEGIES`.

A strategy decides which points are evaluated and when the study ends: ``run()`` drives a
:class:`~neckopt.strategy.Context` (``ctx.evaluate``, ``ctx.store``, ``ctx.progress``) and returns an
:class:`Outcome`.  Its ``Options`` are keys of the study's ``strategy`` block (shared keys come
from one shared base model); ``uses`` names the keys that apply to it, so the report shows only
those; ``first_design`` is what ``neckopt run --dry-run`` prints.  Every random choice comes from
``ctx.rng(...)`` (the study's seed and a stream id), so a resumed study replays the same points.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from ..registry import Options, Registry


@dataclass
class Outcome:
    stop_reason: str
    iterations: int
    failed: bool = False


@dataclass
class IterationRecord:
    """One iteration as the store keeps it (its row of ``iterations.csv``) and as its
    ``iteration_done`` event tells it: its region and runs, the optimum it found and the run that
    verified it (if any), the convergence measures (docs/reference/lsopt-methods.md §1)."""

    k: int
    region: object  # its region of interest (a Region)
    n_points: int  # the runs its surfaces were fitted to (or it made)
    n_failed: int = 0
    note: str = ""
    x_opt: np.ndarray | None = None  # its optimum (or its best point)
    predicted: float | None = None  # the objective there on the metamodels
    verify: object = None  # the run at ``x_opt`` (a Record): the computed objective
    design_change: float = math.nan
    objective_change: float = math.nan
    n_extra: int = 0  # points drawn after too many runs failed
    fit: dict | None = None  # the fit diagnostics of each surface
    predicted_terms: dict | None = None
    analysed: bool | None = None  # the final analysis uses its points and region (default: it
    #                                     fitted surfaces and found an optimum on them)
    columns: dict = field(default_factory=dict)  # the strategy's own further columns of the row
    event: dict = field(default_factory=dict)  # further keys of its event

    @property
    def computed(self) -> float:
        """The verification run's objective (NaN without a successful one)."""
        return self.verify.objective if self.verify is not None and self.verify.ok else math.nan

    def row(self, space) -> dict:
        """Its row of ``iterations.csv`` (``space``: the study's, for the parameters' names)."""
        v, ok = self.verify, self.verify is not None and self.verify.ok
        row = {"iteration": self.k}
        row.update({f"lower_{n}": float(x) for n, x in zip(space.names, self.region.lower)})
        row.update({f"upper_{n}": float(x) for n, x in zip(space.names, self.region.upper)})
        if self.x_opt is not None:
            row.update(space.as_dict(self.x_opt))
        row.update(
            {
                "predicted_objective": float(self.predicted) if self.predicted is not None else None,
                "computed_objective": float(v.objective) if ok else None,
                "design_change": self.design_change,
                "objective_change": self.objective_change,
                "verify_run": v.id if v is not None else None,
                "verify_status": v.status if v is not None else None,
                "n_points": self.n_points,
                "n_failed": self.n_failed,
                "n_extra": self.n_extra,
                "predicted_terms": self.predicted_terms or {},
                "computed_terms": v.terms if ok else {},
                "fit": self.fit or {},
                "note": self.note,
                "analysed": bool(self.fit) and self.predicted is not None if self.analysed is None else self.analysed,
            }
        )
        return {**row, **self.columns}

    def announcement(self) -> dict:
        """Its ``iteration_done`` progress event."""
        return {
            "event": "iteration_done",
            "iteration": self.k,
            "predicted": self.predicted if self.predicted is not None else math.nan,
            "computed": self.computed,
            "design_change": self.design_change,
            "objective_change": self.objective_change,
            "failed": self.n_failed,
            **self.event,
        }


def conclude_iteration(ctx, record: IterationRecord, *, announce: bool = True) -> dict:
    """Store the iteration ``record`` (``ctx.store``) and, with ``announce``, send its
    ``iteration_done`` event (``ctx.progress``); its row."""
    row = record.row(ctx.space)
    ctx.store.save_iteration(record.k, row)
    if announce:
        ctx.progress(record.announcement())
    return row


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
        return 16 * 2**30


#: ``strategy.type`` -> the Strategy class
STRATEGIES = Registry(
    "strategy",
    {
        "srsm": "neckopt.strategy.srsm:SRSM",
        "single_stage": "neckopt.strategy.single_stage:SingleStage",
        "sequential": "neckopt.strategy.sequential:Sequential",
        "direct": "neckopt.strategy.direct:Direct",
        "doe": "neckopt.strategy.doe:DOE",
        "moo": "neckopt.strategy.moo:MOO",
        "monte_carlo": "neckopt.strategy.monte_carlo:MonteCarlo",
        "bayes": "neckopt.strategy.bayes:Bayes",
    },
)


def run(ctx) -> Outcome:
    """Run the study's strategy on ``ctx``."""
    return STRATEGIES.get(ctx.spec.strategy.type)(ctx).run()
