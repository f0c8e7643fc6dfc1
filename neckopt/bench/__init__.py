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

import contextlib
import dataclasses
import hashlib
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import NeckoptError
from ..store import Store, point_key, write_atomic

PEERS = ("optuna-tpe", "optuna-cmaes", "random", "qmc", "scipy-dual-annealing", "bayes-opt-sdr")
METHODS = ("neckopt",) + PEERS
DEFAULT_AGAINST = ("optuna-tpe", "optuna-cmaes", "random", "scipy-dual-annealing", "bayes-opt-sdr")
_SAMPLERS = {"optuna-tpe": "tpe", "optuna-cmaes": "cmaes", "random": "random", "qmc": "qmc"}
_SEQUENTIAL = ("scipy-dual-annealing", "bayes-opt-sdr")          # one run per round
NOISE = "bench_noise"


@dataclasses.dataclass
class BenchResult:
    runs: pd.DataFrame         # one row per (method, seed)
    summary: pd.DataFrame      # one row per method
    curves: pd.DataFrame       # best-so-far per method, seed and evaluation
    output: Path
    reference: float | None    # the known (or at-the-truth) optimum


def bench(study_path, budget: int | None = None, seeds: int = 10, against=DEFAULT_AGAINST, noise: float = 0.0,
          batch: int | None = None, output=None, progress=None) -> BenchResult:
    from ..study import load_study
    study = load_study(study_path)
    unknown = [m for m in against if m not in PEERS]
    if unknown:
        raise NeckoptError(f"unknown method(s) {', '.join(unknown)}; choose from {', '.join(PEERS)}")
    _check_installed(("neckopt", *against))
    out = Path(output) if output is not None else Path("results") / f"{study.spec.name}-bench"
    if (out / "bench.csv").exists():
        raise NeckoptError(f"{out}: holds a benchmark already; give another --output")
    per_iteration = _srsm_runs_per_iteration(study)
    st = study.spec.strategy
    budget = budget or (st.budget if st.type == "direct" else 1 + st.iterations * per_iteration)
    batch = batch or per_iteration
    say = progress or (lambda msg: None)
    reference, ref_note = _reference(study, out)
    rows, curves = [], []
    for method in ("neckopt", *against):
        for k in range(seeds):
            say(f"{method} seed {k}")
            row, curve = _run_method(study, method, k, budget, batch, noise, out / method / f"seed-{k}")
            rows.append(row)
            curves.append(curve.assign(method=method, seed=k))
    runs = pd.DataFrame(rows)
    curves = pd.concat(curves, ignore_index=True)
    summary = _summarise(runs, curves, reference)
    write_atomic(out / "bench_runs.csv", runs.to_csv(index=False))
    write_atomic(out / "best_so_far.csv", curves.to_csv(index=False))
    write_atomic(out / "bench.csv", summary.to_csv(index=False))
    _write_report(out, study, summary, curves, reference, ref_note,
                  dict(budget=budget, seeds=seeds, batch=batch, noise=noise))
    return BenchResult(runs, summary, curves, out, reference)


def _check_installed(methods):
    import importlib.util
    need = {"optuna-cmaes": "cmaes", "bayes-opt-sdr": "bayes_opt"}
    missing = sorted({need[m] for m in methods if m in need and importlib.util.find_spec(need[m]) is None})
    if missing:
        raise NeckoptError(f"{', '.join(missing)} not installed: pip install 'neckopt[bench]'")


# --------------------------------------------------------------------------- one method, one seed
def _variant(study, **spec_updates):
    spec = study.spec.model_copy(update=spec_updates)
    return dataclasses.replace(study, spec=spec)


def _with_noise(study, noise):
    """The study with the noise response added to its objective (weight 1)."""
    from ..study.spec import Objective, Response
    s = study.spec
    responses = {**s.responses, NOISE: Response.model_validate({"scalar": NOISE})}
    terms = [t.model_dump(by_alias=True, exclude_none=True) for t in s.objective.terms]
    terms.append({"type": "response", "response": NOISE, "goal": "min", "name": NOISE})
    objective = Objective.model_validate({**s.objective.model_dump(by_alias=True, exclude_none=True), "terms": terms})
    return _variant(study, responses=responses, objective=objective)


def _run_method(study, method, k, budget, batch, noise, folder):
    from .. import strategy
    seed = study.spec.seed + k
    st = study.spec.strategy
    if method == "neckopt" and st.type == "direct":
        new_st = st.model_copy(update={"budget": budget})
    elif method == "neckopt":                 # the iterations that fit in the budget
        its = max(1, (budget - 1) // _srsm_runs_per_iteration(study))
        new_st = st.model_copy(update={"iterations": min(its, 1000)})
    elif method in _SAMPLERS:
        new_st = st.model_validate({"type": "direct", "sampler": _SAMPLERS[method], "budget": budget, "batch": batch})
    else:
        new_st = st
    variant = _variant(study, seed=seed, strategy=new_st)
    if noise > 0:
        variant = _with_noise(variant, noise)
    wrap = (lambda ev: NoisyEvaluator(ev, noise, seed, list(study.spec.parameters))) if noise > 0 else None
    with _context(variant, folder, wrap) as ctx:
        timer = _Timed(ctx)
        t0 = time.perf_counter()
        ctx.store.set_meta(study_hash=variant.evaluation_hash(), seed=seed, name=variant.spec.name, state="running")
        if method == "neckopt" or method in _SAMPLERS:
            strategy.run(ctx)
        elif method == "scipy-dual-annealing":
            _dual_annealing(ctx, budget, seed)
        else:
            _bayes_opt_sdr(ctx, budget, seed)
        wall = time.perf_counter() - t0
        ctx.store.set_meta(state="finished")
        records = [ctx.record(row) for row in ctx.store.runs()]
    return _score(study, method, k, records, wall, timer)


@contextlib.contextmanager
def _context(study, folder, wrap_evaluator=None):
    """A Context on a store in ``folder`` with the study's evaluator (optionally wrapped) and
    executor, closed afterwards."""
    from .. import evaluators, execution
    from ..strategy import Context
    folder.mkdir(parents=True, exist_ok=True)
    store = Store(folder)
    evaluator = evaluators.create(study)
    executor = execution.create(study.spec.execution, folder=folder)
    try:
        yield Context(study, store, wrap_evaluator(evaluator) if wrap_evaluator else evaluator, executor)
    finally:
        executor.close()
        store.close()


class _Timed:
    """Wraps the evaluator's ``evaluate`` to add up the wall time during which at least one run
    is being simulated (concurrent runs count once); the store writes and response extraction
    around it are the method's overhead, like its own proposals."""

    def __init__(self, ctx):
        import threading
        self.seconds, self._active, self._since, lock = 0.0, 0, 0.0, threading.Lock()
        inner = ctx.evaluator.evaluate

        def evaluate(*args, **kwargs):
            with lock:
                if self._active == 0:
                    self._since = time.perf_counter()
                self._active += 1
            try:
                return inner(*args, **kwargs)
            finally:
                with lock:
                    self._active -= 1
                    if self._active == 0:
                        self.seconds += time.perf_counter() - self._since
        ctx.evaluator.evaluate = evaluate


class NoisyEvaluator:
    """An evaluator whose runs carry the scalar ``bench_noise`` = sd · z(point), z ~ N(0, 1)
    drawn from (seed, hash of the point): the same point always gets the same noise."""

    def __init__(self, inner, sd, seed, names):
        self.inner, self.sd, self.seed, self.names = inner, sd, seed, names
        self.vectorised, self.uses_run_dirs = inner.vectorised, inner.uses_run_dirs

    def evaluate(self, designs, run_dirs=None):
        results = self.inner.evaluate(designs, run_dirs) if run_dirs is not None else self.inner.evaluate(designs)
        for d, r in zip(designs, results):
            key = point_key(self.names, np.array([d[n] for n in self.names], float))
            h = int(hashlib.sha256(key.encode()).hexdigest()[:15], 16)
            r.scalars[NOISE] = self.sd * float(np.random.default_rng([self.seed, h]).standard_normal())
        return results


def _penalised(r) -> float:
    """What the methods are told (direct.penalised), +inf for a failed run."""
    from ..strategy.direct import penalised
    return penalised(r) if r.ok else math.inf


def _score(study, method, k, records, wall, timer):
    """The run each method saw as best, scored noise-free; best-so-far curves by evaluation and round."""
    names = list(study.spec.parameters)
    records = sorted(records, key=lambda r: r.id)
    seen = [_penalised(r) for r in records]
    clean = [s - r.terms.get(NOISE, 0.0) if np.isfinite(s) else s for s, r in zip(seen, records)]
    rounds, last = [], None
    for r in records:                       # a new round where the batch (iteration, role) changes
        batch_id = r.id if method in _SEQUENTIAL else (r.iteration, r.role)
        if batch_id != last:
            rounds.append(1 + (rounds[-1] if rounds else 0))
            last = batch_id
        else:
            rounds.append(rounds[-1])
    best_i, curve = None, []
    for i, s in enumerate(seen):
        if np.isfinite(s) and (best_i is None or s < seen[best_i]):
            best_i = i
        curve.append({"evaluation": i + 1, "round": rounds[i],
                      "best": clean[best_i] if best_i is not None else np.nan})
    row = {"method": method, "seed": k, "evaluations": len(records), "rounds": rounds[-1] if rounds else 0,
           "failed": sum(not r.ok for r in records),
           "best": clean[best_i] if best_i is not None else np.nan,
           "wall_s": wall, "evaluator_s": timer.seconds, "overhead_s": wall - timer.seconds}
    truth = study.spec.benchmark.truth if study.spec.benchmark else {}
    if best_i is not None:
        x = records[best_i].x
        row.update({n: float(v) for n, v in zip(names, x)})
        if truth:
            lo = np.array([study.spec.parameters[n].lower for n in truth])
            hi = np.array([study.spec.parameters[n].upper for n in truth])
            xt = np.array([x[names.index(n)] for n in truth])
            err = np.abs(xt - np.array(list(truth.values()))) / (hi - lo)
            row["param_error"] = float(err.max())         # worst parameter, fraction of its range
    return row, pd.DataFrame(curve)


# --------------------------------------------------------------------------- sequential peers
class _BudgetSpent(Exception):
    pass


def _objective(ctx, budget):
    """f(x) for a sequential peer: one stored run per call, failures as the worst value seen."""
    lo, hi = ctx.space.lower, ctx.space.upper
    state = {"n": 0, "worst": None}

    def f(x):
        if state["n"] >= budget:
            raise _BudgetSpent
        state["n"] += 1
        r = ctx.evaluate(np.clip(np.asarray(x, float), lo, hi)[None, :], state["n"], "trial")[0]
        v = _penalised(r)
        if np.isfinite(v):
            state["worst"] = v if state["worst"] is None else max(state["worst"], v)
            return v
        return 1e6 if state["worst"] is None else state["worst"] + abs(state["worst"])
    return f


def _start(ctx):
    return np.array([ctx.spec.parameters[n].start_value for n in ctx.space.names], float)


def _dual_annealing(ctx, budget, seed):
    from scipy.optimize import dual_annealing
    f = _objective(ctx, budget)
    try:
        dual_annealing(f, list(zip(ctx.space.lower, ctx.space.upper)), maxfun=budget, rng=seed, x0=_start(ctx))
    except _BudgetSpent:
        pass


def _bayes_opt_sdr(ctx, budget, seed):
    from bayes_opt import BayesianOptimization, SequentialDomainReductionTransformer
    names = ctx.space.names
    f = _objective(ctx, budget)
    opt = BayesianOptimization(f=lambda **p: -f([p[n] for n in names]),
                               pbounds={n: (float(a), float(b)) for n, a, b in zip(names, ctx.space.lower, ctx.space.upper)},
                               random_state=seed, verbose=0, allow_duplicate_points=True,
                               bounds_transformer=SequentialDomainReductionTransformer())
    opt.probe(dict(zip(names, _start(ctx))), lazy=True)
    init = min(5, budget - 1)
    try:
        opt.maximize(init_points=init, n_iter=max(budget - 1 - init, 0))
    except _BudgetSpent:
        pass


# --------------------------------------------------------------------------- budget, reference, tables
def _srsm_runs_per_iteration(study) -> int:
    """Runs one iteration adds: SRSM's design less the reused optimum plus the verification run
    (= the design size); the full design plus the verification for the other strategies."""
    from ..strategy.srsm import points_per_iteration
    st = study.spec.strategy
    n = points_per_iteration(st.points, st.surface, len(study.spec.parameters))
    return n if st.type == "srsm" and st.reuse_points == "optimum" else n + 1


def _reference(study, out):
    """The known optimum, else the objective at the twin's truth (one noise-free run), else None."""
    b = study.spec.benchmark
    if b is None:
        return None, "no known optimum"
    if b.optimum is not None:
        return float(b.optimum), "known optimum (study file)"
    if not b.truth or set(b.truth) != set(study.spec.parameters):
        return None, "no known optimum"
    with _context(study, out / "truth") as ctx:
        r = ctx.evaluate(np.array([[b.truth[n] for n in ctx.space.names]]), 0, "truth")[0]
    return (float(r.objective) if r.ok else None), "objective at the truth (the target's noise floor)"


def _summarise(runs, curves, reference):
    rows = []
    for method, g in runs.groupby("method", sort=False):
        q1, med, q3 = np.nanpercentile(g["best"], [25, 50, 75])
        row = {"method": method, "best_median": med, "best_q1": q1, "best_q3": q3,
               "evaluations": float(g["evaluations"].median()), "rounds": float(g["rounds"].median())}
        if "param_error" in g:
            row["param_error_median"] = float(np.nanmedian(g["param_error"]))
        if reference is not None:
            c = curves[curves["method"] == method]
            for p in (0.01, 0.10):
                hit = []
                for _, cs in c.groupby("seed"):
                    ok = cs[cs["best"] <= reference + p * (abs(reference) if reference != 0 else 1.0)]
                    hit.append(ok["evaluation"].iloc[0] if len(ok) else np.inf)
                row[f"evals_to_{int(p * 100)}pct"] = float(np.median(hit))
        row.update({"wall_s": float(g["wall_s"].median()), "evaluator_s": float(g["evaluator_s"].median()),
                    "overhead_s": float(g["overhead_s"].median())})
        rows.append(row)
    return pd.DataFrame(rows)


def _write_report(out, study, summary, curves, reference, ref_note, settings):
    import html

    from ..report import embed_png, plots
    pdir = out / "plots"
    pdir.mkdir(parents=True, exist_ok=True)
    imgs = "".join(embed_png(plots.best_so_far(curves, x, reference, pdir / f"best_so_far_{x}"))
                   for x in ("evaluation", "round"))
    ref = "unknown" if reference is None else f"{reference:.6g} ({ref_note})"
    doc = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(study.spec.name)} — neckopt bench</title>"
           "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}table{border-collapse:collapse;font-size:12px}"
           "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}img{max-width:100%}</style></head><body>"
           f"<h1>{html.escape(study.spec.name)}: benchmark</h1><p>{html.escape(str(settings))}; reference {html.escape(ref)}</p>"
           f"<h2>Best so far (median over seeds, noise-free)</h2>{imgs}<h2>Per method</h2>"
           f"{summary.to_html(index=False, float_format=lambda v: f'{v:.4g}', border=0)}</body></html>")
    write_atomic(out / "report.html", doc)


__all__ = ["bench", "BenchResult", "METHODS", "PEERS", "DEFAULT_AGAINST", "NoisyEvaluator"]
