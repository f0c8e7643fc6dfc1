"""Strategies: ``srsm`` (domain reduction), ``single_stage``, ``sequential``, ``doe`` (the surface
loop of :mod:`.surface`) and ``direct`` (optuna's samplers); ``run(ctx)`` returns an Outcome.
The seam is :mod:`neckopt.strategy.base` (:class:`Strategy`, the :data:`STRATEGIES` registry)."""

from .base import STRATEGIES, Outcome, Strategy, run
from .context import Context, Record
from .domain_reduction import contraction, next_region

__all__ = ["Context", "Record", "Strategy", "STRATEGIES", "Outcome", "run", "contraction", "next_region"]
