"""Strategies: ``srsm`` (domain reduction), ``single_stage``, ``sequential`` and ``direct`` (optuna's
samplers); ``run(ctx)`` returns an Outcome."""
from . import direct, srsm
from .context import Context, Record
from .domain_reduction import contraction, next_region

STRATEGIES = {"srsm": srsm.run, "single_stage": srsm.run, "sequential": srsm.run, "direct": direct.run, "doe": srsm.run}


def run(ctx):
    return STRATEGIES[ctx.spec.strategy.type](ctx)


__all__ = ["Context", "Record", "run", "contraction", "next_region", "srsm"]
