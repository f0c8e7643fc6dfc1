"""``neckopt bench``: the study's own strategy and the peers a user would pick instead, on the
study's evaluator and objective, with the same evaluation budget and seeds.

Every method runs through a :class:`~neckopt.strategy.Context` in its own folder
(``<output>/<method>/seed-<k>/``), so each evaluation is stored like a study run and timed:
evaluator time is the time inside the evaluator, overhead the rest (proposals, surface fits,
store writes).  Methods:

* ``neckopt`` — the study's strategy (SRSM, sequential, ...), its iterations cut to the budget;
* ``optuna-tpe``, ``optuna-cmaes``, ``random``, ``qmc`` — neckopt's ``direct`` strategy (optuna's
  samplers, ask/tell) asking ``batch`` trials per round (default: SRSM's runs per iteration);
* ``scipy-dual-annealing`` — ``scipy.optimize.dual_annealing`` from the start point, one run at a time;
* ``bayes-opt-sdr`` — ``bayes_opt`` with its ``SequentialDomainReductionTransformer`` (the same
  Stander–Craig domain reduction SRSM uses, on a GP), one run at a time.

"Within p of the optimum" means ``f <= f* + p |f*|`` (``f <= p`` where f* = 0); for a twin,
f* is the objective at the truth (the target's noise floor).

``noise`` > 0 adds ``noise · z(x)`` to the objective every method sees (``z`` a standard normal
fixed per point, from the seed: a scalar response the surfaces model like any other), and each
method's answer — the run it saw as best — is scored on the noise-free objective.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pandas as pd

from ..errors import NeckoptError
from ..fileio import write_atomic
from .methods import (
    DEFAULT_AGAINST,
    DEFAULT_AGAINST_MOO,
    METHODS,
    MULTI_OBJECTIVE,
    PEERS,
    NoisyEvaluator,
    check_installed,
    default_budget,
    reference_optimum,
    run_method,
    runs_per_iteration,
)
from .report import write_report
from .scoring import summarise


@dataclasses.dataclass
class BenchResult:
    runs: pd.DataFrame  # one row per (method, seed)
    summary: pd.DataFrame  # one row per method
    curves: pd.DataFrame  # best-so-far per method, seed and evaluation
    output: Path
    reference: float | None  # the known (or at-the-truth) optimum


def bench(
    study_path,
    budget: int | None = None,
    seeds: int = 10,
    against=None,
    noise: float = 0.0,
    batch: int | None = None,
    output=None,
    progress=None,
) -> BenchResult:
    """``against``: the peers (default: those of a single or of a multi-objective study).  On a
    study with several objectives every method is scored by the hypervolume of its front (the
    ``best`` columns; higher is better) against the study's ``strategy.reference_point``."""
    from ..study import load_study

    study = load_study(study_path)
    moo = study.spec.multi_objective
    against = tuple(against) if against is not None else (DEFAULT_AGAINST_MOO if moo else DEFAULT_AGAINST)
    unknown = [m for m in against if m not in PEERS]
    if unknown:
        raise NeckoptError(f"unknown method(s) {', '.join(unknown)}; choose from {', '.join(PEERS)}")
    if moo:
        single = [m for m in against if m not in MULTI_OBJECTIVE]
        if single:
            raise NeckoptError(f"{', '.join(single)} follow one objective; with several: {', '.join(MULTI_OBJECTIVE)}")
        if study.spec.strategy.reference_point is None:
            raise NeckoptError(
                "benchmarking several objectives compares hypervolumes: give the study a strategy.reference_point"
            )
        if noise:
            raise NeckoptError("--noise perturbs one objective; a study with several is benchmarked without it")
    check_installed(("neckopt", *against))
    out = Path(output) if output is not None else Path("results") / f"{study.spec.name}-bench"
    if (out / "bench.csv").exists():
        raise NeckoptError(f"{out}: holds a benchmark already; give another --output")
    per_iteration = runs_per_iteration(study)
    budget = budget or default_budget(study)
    batch = batch or per_iteration
    say = progress or (lambda msg: None)
    reference, ref_note = reference_optimum(study, out)
    rows, curves = [], []
    for method in ("neckopt", *against):
        for k in range(seeds):
            say(f"{method} seed {k}")
            row, curve = run_method(study, method, k, budget, batch, noise, out / method / f"seed-{k}")
            rows.append(row)
            curves.append(curve.assign(method=method, seed=k))
    runs = pd.DataFrame(rows)
    curves = pd.concat(curves, ignore_index=True)
    summary = summarise(runs, curves, reference)
    write_atomic(out / "bench_runs.csv", runs.to_csv(index=False))
    write_atomic(out / "best_so_far.csv", curves.to_csv(index=False))
    write_atomic(out / "bench.csv", summary.to_csv(index=False))
    write_report(
        out, study, summary, curves, reference, ref_note, dict(budget=budget, seeds=seeds, batch=batch, noise=noise)
    )
    return BenchResult(runs, summary, curves, out, reference)


__all__ = ["bench", "BenchResult", "METHODS", "PEERS", "DEFAULT_AGAINST", "NoisyEvaluator"]
