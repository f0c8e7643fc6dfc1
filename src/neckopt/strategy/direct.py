"""``direct``: optuna's samplers (TPE, CMA-ES, random, quasi-random) propose the points and see
the computed objective of each run — no metamodel of ours — through optuna's ask/tell interface
(optuna docs, "Ask-and-Tell Interface").  The runs go through the same evaluator, store, resume
and report as SRSM: a round is one batch of ``batch`` asked trials, written as an iteration
whose "optimum" is the best run so far.

Resume replays the sampler: seeded samplers propose the same points given the same told values,
and the store hands back every run it already has, so nothing is run twice.  The study's start
point is the first trial (enqueued), as it is SRSM's first run.  A failed run is told as failed;
an infeasible one is told ``objective + PENALTY · violation`` (and the violation as the trial's
constraint for TPE, optuna's ``Trial.set_constraint``).
"""

from __future__ import annotations

import math
import warnings
from typing import Literal

import numpy as np
from pydantic import Field

from ..objectives import best_record
from ..registry import Options
from .base import IterationRecord, Outcome, Strategy, conclude_iteration
from .surface import changes

PENALTY = 1e3  # per unit of the scaled constraint violation (the ASA default penalty)


class DirectOptions(Options):
    """The ``strategy`` keys of ``direct``."""

    sampler: Literal["tpe", "cmaes", "random", "qmc", "nsga2"] = Field(
        "tpe",
        description="direct: the optuna sampler that proposes the points (no metamodel of ours); "
        "with several objectives tpe (MOTPE), nsga2, random or qmc",
    )
    budget: int | None = Field(None, ge=1, le=10_000_000, description="direct: number of evaluations")
    batch: int = Field(
        1,
        ge=1,
        le=100_000,
        description="direct: points asked per round (one batch of runs); for cmaes also the population size when > 1",
    )


def make_sampler(kind: str, seed: int, batch: int = 1):
    """The optuna sampler of ``kind`` with its documented defaults, seeded; ``batch`` > 1 turns
    on TPE's constant liar (optuna's advice for parallel trials) and sets CMA-ES's population."""
    import optuna

    s = optuna.samplers
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if kind == "tpe":
            return s.TPESampler(seed=seed, constant_liar=batch > 1)
        if kind == "cmaes":
            return s.CmaEsSampler(seed=seed, popsize=batch if batch > 1 else None)
        if kind == "random":
            return s.RandomSampler(seed=seed)
        if kind == "qmc":
            return s.QMCSampler(qmc_type="sobol", scramble=True, seed=seed)
        if kind == "nsga2":
            return s.NSGAIISampler(seed=seed, population_size=batch if batch > 1 else 50)
    raise ValueError(f"unknown sampler {kind!r}")


class Direct(Strategy):
    Options = DirectOptions
    uses = ("type", "sampler", "budget", "batch", "tolerance", "reference_point")
    multi_objective = True
    rates_loops = True

    @classmethod
    def validate(cls, st):
        if st.budget is None:
            raise ValueError("strategy 'direct' needs 'budget' (the number of evaluations)")

    @classmethod
    def check(cls, spec):
        if spec.strategy.sampler != "cmaes":
            return []
        import importlib.util

        problems = []
        if spec.multi_objective:
            problems.append(
                (
                    ("strategy", "sampler"),
                    "cmaes follows one objective; with several use tpe (MOTPE), nsga2, random or qmc",
                )
            )
        if importlib.util.find_spec("cmaes") is None:
            problems.append(
                (("strategy", "sampler"), "the cmaes sampler needs the cmaes package: pip install 'neckopt[bench]'")
            )
        return problems

    @classmethod
    def runs_per_iteration(cls, spec) -> int:
        return spec.strategy.batch

    def _study(self):
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        st, space = self.st, self.space
        sampler = make_sampler(st.sampler, int(self.ctx.rng(0, 2000).integers(2**31)), st.batch)
        n_obj = len(self.ctx.composite.groups) or 1
        study = optuna.create_study(sampler=sampler, directions=["minimize"] * n_obj)
        dists = {n: distribution(self.spec.parameters[n]) for n in space.names}
        study.enqueue_trial(space.as_dict(self.start_point()))
        return study, dists

    def _ask(self, study, dists, k):
        st = self.st
        m = min(st.batch, st.budget - (k - 1) * st.batch)
        trials = [study.ask(dists) for _ in range(m)]
        return trials, np.array([self.space.from_dict(t.params) for t in trials])

    def first_design(self):
        study, dists = self._study()
        _, X = self._ask(study, dists, 1)
        return [(f"round 1: {len(X)} {self.st.sampler} trials (the start point first)", X)]

    def run(self) -> Outcome:
        from optuna.trial import TrialState

        ctx, st, space = self.ctx, self.st, self.space
        study, dists = self._study()
        uses_constraints = bool(ctx.spec.constraints) and st.sampler in ("tpe", "nsga2")
        rounds = math.ceil(st.budget / st.batch)
        best, x_prev, f_prev, seen = None, self.start_point(), float("nan"), []
        reference = st.reference_point
        for k in range(1, rounds + 1):
            ctx.progress({"event": "iteration", "iteration": k, "of": rounds})
            trials, X = self._ask(study, dists, k)
            records = ctx.evaluate(X, k, "trial")
            for t, r in zip(trials, records):
                if r.ok:
                    if uses_constraints:
                        t.set_constraint("violation", r.penalty)
                    if self.ctx.composite.groups:  # each objective minimised, an infeasible run pushed back
                        study.tell(t, [v + PENALTY * r.penalty for v in self.ctx.composite.objectives(r.terms)])
                    else:
                        study.tell(t, penalised(r))
                else:
                    study.tell(t, state=TrialState.FAIL)
            best = best_record(records, best)
            x_best = best.x if best is not None else x_prev
            f_cur = best.objective if best is not None else float("nan")
            design_change, objective_change = changes(
                space, x_prev, x_best, f_prev, f_cur, st.tolerance.objective_floor
            )
            front = {}
            if ctx.composite.groups:
                seen += [r for r in records if r.ok]
                front = front_hypervolume(ctx, seen, reference)
                reference = front.get("reference_point", reference)  # fixed once the first front is known
            conclude_iteration(
                ctx,
                IterationRecord(
                    k,
                    space.full,
                    len(records),
                    sum(not r.ok for r in records),
                    f"optuna {st.sampler}: best of {min(k * st.batch, st.budget)} evaluations",
                    x_opt=x_best if best is not None else None,
                    verify=best,
                    design_change=design_change,
                    objective_change=objective_change,
                    columns=front,
                ),
            )
            x_prev, f_prev = x_best, f_cur
        if best is None:
            return Outcome(f"no successful run in {st.budget} evaluations", rounds, failed=True)
        return Outcome(f"used the budget of {st.budget} evaluations ({rounds} rounds of up to {st.batch})", rounds)


def front_hypervolume(ctx, records, reference=None) -> dict:
    """The hypervolume and size of the computed front of ``records`` (several objectives), and the
    reference point it was measured against: ``reference``, else one made from these runs."""
    from ..metrics.pareto import hypervolume, non_dominated, reference_point

    F = np.array([ctx.composite.objectives(r.terms) for r in records if r.feasible])
    if not len(F):
        return {"hypervolume": 0.0, "front_size": 0}
    if reference is None:
        reference = reference_point(F)
    front = F[non_dominated(F)]
    return {
        "hypervolume": hypervolume(front, reference),
        "front_size": int(len(front)),
        "reference_point": [float(v) for v in reference],
    }


def distribution(p):
    """The optuna distribution of a parameter: a float range, an int range, or the listed values
    or choices."""
    from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

    if p.type == "integer":
        return IntDistribution(int(p.lower), int(p.upper))
    if p.type == "discrete":
        return CategoricalDistribution(list(p.values))
    if p.type == "categorical":
        return CategoricalDistribution(list(p.choices))
    return FloatDistribution(float(p.lower), float(p.upper))


def penalised(r) -> float:
    """What a black-box optimiser is told for a successful record."""
    return float(r.objective) + PENALTY * r.penalty
