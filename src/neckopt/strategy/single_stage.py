"""``single_stage``: one design in the initial region, one fit, one optimisation on the surfaces,
one verification run (LS-OPT's single-stage strategy)."""

from __future__ import annotations

from .base import Outcome
from .surface import SurfaceStrategy


class SingleStage(SurfaceStrategy):
    uses = tuple(
        k
        for k in SurfaceStrategy.uses
        if k not in ("iterations", "reuse_points", "verify", "domain_reduction", "tolerance")
    )
    start_run = False

    def n_iterations(self) -> int:
        return 1

    def stop_after(self, k, within, behind, design_change, objective_change):
        return Outcome("single stage completed", k)
