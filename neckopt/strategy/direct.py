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

import numpy as np

from .context import best_record
from .srsm import Outcome, _iteration_row, changes

PENALTY = 1e3     # per unit of the scaled constraint violation (the ASA default penalty)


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
    raise ValueError(f"unknown sampler {kind!r}")


def run(ctx) -> Outcome:
    import optuna
    from optuna.distributions import FloatDistribution
    from optuna.trial import TrialState
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    st, space = ctx.spec.strategy, ctx.space
    x0 = {n: float(ctx.spec.parameters[n].start_value) for n in space.names}
    sampler = make_sampler(st.sampler, int(ctx.rng(0, 2000).integers(2 ** 31)), st.batch)
    study = optuna.create_study(sampler=sampler, direction="minimize")
    dists = {n: FloatDistribution(float(lo), float(hi)) for n, lo, hi in zip(space.names, space.lower, space.upper)}
    study.enqueue_trial(x0)
    uses_constraints = bool(ctx.spec.constraints) and st.sampler == "tpe"
    rounds = math.ceil(st.budget / st.batch)
    best, x_prev, f_prev = None, np.array(list(x0.values())), float("nan")
    for k in range(1, rounds + 1):
        ctx.progress({"event": "iteration", "iteration": k, "of": rounds})
        m = min(st.batch, st.budget - (k - 1) * st.batch)
        trials = [study.ask(dists) for _ in range(m)]
        X = np.array([[t.params[n] for n in space.names] for t in trials])
        records = ctx.evaluate(X, k, "trial")
        for t, r in zip(trials, records):
            if r.ok:
                if uses_constraints:
                    t.set_constraint("violation", r.penalty)
                study.tell(t, penalised(r))
            else:
                study.tell(t, state=TrialState.FAIL)
        best = best_record(records, best)
        x_best = best.x if best is not None else x_prev
        f_cur = best.objective if best is not None else float("nan")
        design_change, objective_change = changes(space, x_prev, x_best, f_prev, f_cur, st.tolerance.objective_floor)
        n_failed = sum(not r.ok for r in records)
        ctx.store.save_iteration(k, _iteration_row(
            ctx, k, space.full, x_best if best is not None else None, None, best, design_change, objective_change,
            n_points=len(records), n_failed=n_failed, n_extra=0, fit=None,
            note=f"optuna {st.sampler}: best of {min(k * st.batch, st.budget)} evaluations"))
        ctx.progress({"event": "iteration_done", "iteration": k, "predicted": float("nan"), "computed": f_cur,
                      "design_change": design_change, "objective_change": objective_change, "failed": n_failed})
        x_prev, f_prev = x_best, f_cur
    if best is None:
        return Outcome(f"no successful run in {st.budget} evaluations", rounds, failed=True)
    return Outcome(f"used the budget of {st.budget} evaluations ({rounds} rounds of up to {st.batch})", rounds)


def penalised(r) -> float:
    """What a black-box optimiser is told for a successful record."""
    return float(r.objective) + PENALTY * r.penalty
