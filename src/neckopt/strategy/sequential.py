"""``sequential`` (LS-OPT's sequential strategy): each iteration adds space-filling points over
the whole design space, the surfaces are fitted to every point so far, and the region never
shrinks (no domain reduction)."""

from __future__ import annotations

from .surface import SurfaceStrategy, design_size


class Sequential(SurfaceStrategy):
    uses = tuple(k for k in SurfaceStrategy.uses if k not in ("reuse_points", "domain_reduction"))

    def first_region(self):
        return self.space.full

    def reuse(self, k: int) -> str:
        return "region"

    def design_kind(self, k: int = 1) -> str:
        kind = "space_filling" if self.st.design == "d_optimal" else self.st.design
        return "d_optimal" if kind == "user" else kind

    def n_new(self, fixed, k: int) -> int:
        return self.N

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        return design_size(spec.strategy, len(spec.parameters)) + 1
