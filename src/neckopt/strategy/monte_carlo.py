"""``monte_carlo``: how the responses scatter when the variables scatter by their declared
distributions (LS-OPT's Monte Carlo analysis; Dakota's sampling method).

- ``mode: direct``: every sample is a run (resumable like any study), then, with ``reliability``,
  FORM and importance sampling of every constraint bound through the evaluator (each FORM step
  and each sampling block one round of runs).
- ``mode: metamodel``: a design over the box holding all but ``box_probability`` of each
  distribution, surfaces fitted to it, and the samples (10⁵ by default), FORM and importance
  sampling drawn on the surfaces by the analysis (no run more).

Every parameter carries a ``distribution`` (a design variable scatters around its start value,
a ``noise`` variable around its own mean); samples come from ``ctx.rng`` so a seed gives the same
samples whatever the number of workers."""

from __future__ import annotations

from functools import cached_property
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ..doe import DesignError, make_design
from ..probabilistic import box, form, form_failure, importance_sampling, sample
from ..probabilistic.problem import (
    DEFAULT_IMPORTANCE_SAMPLES,
    DEFAULT_SAMPLES,
    limit_bounds,
    marginals,
    reliability_row,
)
from ..registry import Options
from ..space import Region
from ..surrogate import design_terms
from .base import IterationRecord, Outcome, conclude_iteration
from .context import response_values
from .surface import SurfaceOptions, SurfaceStrategy, design_options, fit_diagnostics


class SamplingMode(Options):
    """The ``mode`` key the sampling strategies share (``monte_carlo``, ``bayes``): one key, one
    meaning — the samples drawn on surfaces fitted to runs, or every sample a run."""

    mode: Literal["metamodel", "direct"] = Field(
        "metamodel",
        description="monte_carlo, bayes: sample metamodels fitted to runs (monte_carlo: one design; "
        "bayes: history surfaces over a design refined where the posterior lives) or run "
        "every sample through the evaluator",
    )


class MonteCarloOptions(SurfaceOptions, SamplingMode):
    samples: Annotated[int, Field(ge=10, le=100_000_000)] | None = Field(
        None, description="monte_carlo: samples of the distributions (default 100000 on the metamodel, 1000 direct)"
    )
    sampling: Literal["random", "lhs"] = Field(
        "random", description="monte_carlo: plain random samples or a Latin hypercube in probability space"
    )
    reliability: bool = Field(True, description="monte_carlo: FORM and importance sampling for every constraint bound")
    importance_samples: Annotated[int, Field(ge=10, le=100_000_000)] | None = Field(
        None,
        description="monte_carlo: importance samples around each FORM design point (default 20000 on the "
        "metamodel, 200 direct)",
    )
    box_probability: float = Field(
        1e-3,
        gt=0,
        lt=0.5,
        description="monte_carlo on the metamodel: the probability "
        "outside the box the design covers (half in each tail of each variable)",
    )


class MonteCarlo(SurfaceStrategy):
    Options = MonteCarloOptions
    start_run = False
    multi_objective = True  # nothing is optimised
    stochastic = True
    uses = (
        "type",
        "samples",
        "mode",
        "sampling",
        "reliability",
        "importance_samples",
        "box_probability",
        "points",
        "design",
        "surface",
        "d_optimal",
        "full_factorial",
        "kriging",
    )

    @classmethod
    def check(cls, spec):
        problems = [
            (
                ("parameters", n),
                "strategy monte_carlo samples every variable: give it a 'distribution' (or make it a constant)",
            )
            for n, p in spec.parameters.items()
            if p.distribution is None
        ]
        if spec.strategy.mode == "metamodel":
            problems += super().check(spec)
        return problems + cls._memory_check(spec)

    @classmethod
    def _memory_check(cls, spec) -> list:
        """The samples are refused before they are drawn when they would not fit in memory: per
        sample on the metamodel its coordinates (twice: drawn and as OpenTURNS returns them), the
        surfaces' model row (a Kriging or RBF surface: one value per design point) and the
        predictions, each 8 bytes, three times over for numpy's temporaries (measured: 380 bytes a
        sample of 3 variables on quadratic surfaces); through the evaluator about 4 kB a run (its
        records and store rows, measured)."""
        from ..surrogate import SURFACES
        from ..surrogate.polynomial import PolynomialSurface
        from ..terms import n_terms
        from .base import physical_memory

        st, n = spec.strategy, len(spec.parameters)
        direct = st.mode == "direct"
        samples = max(st.samples or DEFAULT_SAMPLES[st.mode], st.importance_samples or 0)
        if direct:
            per = 4096
        else:
            row = n_terms(design_terms(st.surface), n)
            if not issubclass(SURFACES.get(st.surface), PolynomialSurface):
                row = max(row, cls.runs_per_iteration(spec))
            per = 24 * (2 * n + row + len(spec.responses) + len(spec.composites))
        need, have = samples * per, physical_memory()
        if need <= have:
            return []
        key = "samples" if samples == (st.samples or 0) else "importance_samples"
        how = "through the evaluator" if direct else "on the metamodel"
        return [
            (
                ("strategy", key),
                f"{samples:,} samples {how} would take about {need / 1e9:.3g} GB "
                f"({per:,} bytes each), more than this machine's {have / 1e9:.3g} GB of "
                f"memory; at most about {have // per:,} fit",
            )
        ]

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        st = spec.strategy
        return (st.samples or DEFAULT_SAMPLES["direct"]) if st.mode == "direct" else super().runs_per_iteration(spec)

    @classmethod
    def max_iterations(cls, spec) -> int:
        return 2

    @cached_property
    def fitting_box(self) -> Region:
        """Where the metamodel is fitted: all but ``box_probability`` of each distribution."""
        lo, hi = box(marginals(self.spec), self.st.box_probability)
        return Region(lo, hi)

    def _samples(self) -> np.ndarray:
        st = self.st
        return sample(marginals(self.spec), st.samples or DEFAULT_SAMPLES["direct"], self.ctx.rng(1, 0), st.sampling)

    def _design(self) -> np.ndarray:
        st = self.st
        return make_design(
            st.design,
            self.fitting_box,
            self.N,
            design_terms(st.surface),
            self.ctx.rng(1, 0),
            options=design_options(st, st.design),
        )

    def first_design(self):
        if self.st.mode == "direct":
            X = self._samples()
            return [(f"{len(X)} samples of the distributions", X)]
        X = self._design()
        return [(f"{len(X)} points of a {self.st.design} design over the distributions' box", X)]

    def run(self) -> Outcome:
        ctx, st = self.ctx, self.st
        direct = st.mode == "direct"
        try:
            X = self._samples() if direct else self._design()
        except DesignError as exc:
            return Outcome(f"no design: {exc}", 0, failed=True)
        ctx.progress({"event": "iteration", "iteration": 1, "of": 2 if direct and st.reliability else 1})
        recs = ctx.evaluate(X, 1, "sample" if direct else "doe")
        n_failed = sum(not r.ok for r in recs)
        fit = surfaces = None
        if not direct:
            surfaces = self._try_fit(recs, self.fitting_box, self.spec.seed * 1000 + 1)
            fit = (
                {name: fit_diagnostics(s) for name, s in {**surfaces.scalars, **surfaces.curves}.items()}
                if surfaces
                else None
            )
        region = Region(X.min(axis=0), X.max(axis=0)) if direct else self.fitting_box
        self._record(
            1,
            region,
            f"monte carlo: {len(recs)} samples" if direct else "design for the metamodel",
            len(recs),
            n_failed,
            fit=fit,
            analysed=True,
        )
        ok = len(recs) - n_failed
        what = f"{ok} of {len(recs)} samples succeeded" if direct else f"{ok} of {len(recs)} design runs succeeded"
        if ok == 0:
            return Outcome(f"monte carlo: {what}", 1, failed=True)
        if not direct and surfaces is None:
            return Outcome(f"monte carlo: {what}, too few for {st.surface} surfaces: nothing to sample", 1, failed=True)
        if direct and st.reliability and self.spec.constraints:
            ctx.progress({"event": "iteration", "iteration": 2, "of": 2})
            results = [self._reliability_direct(j, *b[:4]) for j, b in enumerate(limit_bounds(self.spec))]
            self._record(
                2,
                region,
                "FORM and importance sampling through the evaluator",
                sum(r.get("evaluations", 0) for r in results),
                0,
                reliability=results,
            )
            return Outcome(f"monte carlo: {what}; FORM and importance sampling for {len(results)} bounds", 2)
        return Outcome(f"monte carlo: {what}", 1)

    def _record(self, k, region, note, n_points, n_failed, fit=None, analysed=False, **extra):
        """Iteration ``k``'s row (nothing optimised: no optimum, no objective) and its progress event."""
        conclude_iteration(
            self.ctx,
            IterationRecord(
                k,
                region,
                n_points,
                n_failed,
                note,
                fit=fit,
                analysed=analysed,
                columns=extra,
                event={"samples_note": note},
            ),
        )

    def _reliability_direct(self, j, name, response, threshold, side) -> dict:
        """FORM and importance sampling of bound ``j``, every evaluation a run (role ``form`` / ``importance``)."""
        ctx, st = self.ctx, self.st
        role = ["form"]

        def g(X):
            return response_values(ctx.evaluate(X, 2, role[0]), response)

        out = {"constraint": name, "response": response, "threshold": threshold, "side": side}
        seed = int(ctx.rng(2, j).integers(2**31))
        try:
            r = form(g, marginals(self.spec), threshold, side, seed=seed)
            role[0] = "importance"
            n_is = st.importance_samples or DEFAULT_IMPORTANCE_SAMPLES["direct"]
            s = importance_sampling(r, n_is, block=n_is, seed=seed, level=self.spec.analysis.confidence)
        except Exception as exc:  # a failed run in the search, or OpenTURNS gives up
            return {**out, "error": form_failure(exc)}
        return {**out, **reliability_row(r, s, self.space.names)}
