"""The methods ``neckopt bench`` runs: the study's own strategy, optuna's samplers through the
``direct`` strategy, and the sequential peers (scipy's dual annealing, bayes_opt with domain
reduction), each on a :class:`~neckopt.strategy.Context` in its own folder; and the reference
optimum (a noise-free run at a twin's truth)."""

from __future__ import annotations

import contextlib
import hashlib
import logging
import time

import numpy as np

from ..errors import NeckoptError
from ..fileio import point_key
from ..store import Store
from .scoring import NOISE, EvaluatorTime, penalised_or_inf, score, score_moo

PEERS = (
    "optuna-tpe",
    "optuna-cmaes",
    "random",
    "qmc",
    "scipy-dual-annealing",
    "bayes-opt-sdr",
    "optuna-nsga2",
    "pymoo-nsga2",
)
METHODS = ("neckopt",) + PEERS
DEFAULT_AGAINST = ("optuna-tpe", "optuna-cmaes", "random", "scipy-dual-annealing", "bayes-opt-sdr")
#: the peers of a study with several objectives (optuna-tpe is MOTPE there)
DEFAULT_AGAINST_MOO = ("optuna-nsga2", "pymoo-nsga2", "optuna-tpe", "random")
MULTI_OBJECTIVE = ("optuna-nsga2", "pymoo-nsga2", "optuna-tpe", "random", "qmc")
_SAMPLERS = {"optuna-tpe": "tpe", "optuna-cmaes": "cmaes", "random": "random", "qmc": "qmc", "optuna-nsga2": "nsga2"}
log = logging.getLogger("neckopt")


def check_installed(methods):
    import importlib.util

    need = {"optuna-cmaes": "cmaes", "bayes-opt-sdr": "bayes_opt"}
    missing = sorted({need[m] for m in methods if m in need and importlib.util.find_spec(need[m]) is None})
    if missing:
        raise NeckoptError(f"{', '.join(missing)} not installed: pip install 'neckopt[bench]'")


def runs_per_iteration(study) -> int:
    """Runs one iteration of the study's strategy adds (the strategy's own count)."""
    from ..strategy import STRATEGIES

    return STRATEGIES.get(study.spec.strategy.type).runs_per_iteration(study.spec)


def max_iterations(study) -> int:
    """The most iterations the study's strategy can run (an SRSM end-game's included)."""
    from ..strategy import STRATEGIES

    return STRATEGIES.get(study.spec.strategy.type).max_iterations(study.spec)


def default_budget(study) -> int:
    """The evaluations ``neckopt bench`` gives every method when no budget is named: a direct
    study's own budget, else the start run and the most iterations the strategy can run."""
    st = study.spec.strategy
    return st.budget if st.type == "direct" else 1 + max_iterations(study) * runs_per_iteration(study)


def iterations_within(study, budget: int) -> int:
    """The iterations of the study's strategy that fit in ``budget`` evaluations (the start run
    first; for ``moo``, the first iteration's design alone; an end-game's iterations kept out of
    them); says so when they use fewer than the budget."""
    per = runs_per_iteration(study)
    beyond = max_iterations(study) - study.spec.strategy.iterations
    if study.spec.strategy.type == "moo":
        from ..strategy.surface import design_size

        first = design_size(study.spec.strategy, len(study.spec.parameters))
        its = min(max(1, 1 + (budget - first) // per), 1000)
        used = first + (its - 1) * per
    else:
        its = min(max(1, (budget - 1) // per), 1000)
        used = 1 + its * per
    if used != budget:
        log.warning(
            "bench: the study's %s strategy runs %d points per iteration, so %d iterations use %d of "
            "the budget of %d evaluations",
            study.spec.strategy.type,
            per,
            its,
            used,
            budget,
        )
    return max(1, its - beyond)


# --------------------------------------------------------------------------- one method, one seed
def _variant(study, **spec_updates):
    return study.with_spec(**spec_updates)


def _with_noise(study, noise):
    """The study with the noise response added to its objective (weight 1)."""
    from ..study.spec import Objective, Response

    s = study.spec
    responses = {**s.responses, NOISE: Response.model_validate({"scalar": NOISE})}
    terms = [t.model_dump(by_alias=True, exclude_none=True) for t in s.objective.terms]
    terms.append({"type": "response", "response": NOISE, "goal": "min", "name": NOISE})
    objective = Objective.model_validate({**s.objective.model_dump(by_alias=True, exclude_none=True), "terms": terms})
    return _variant(study, responses=responses, objective=objective)


def run_method(study, method, k, budget, batch, noise, folder):
    from .. import strategy

    seed = study.spec.seed + k
    st = study.spec.strategy
    if method == "neckopt" and st.type == "direct":
        new_st = st.model_copy(update={"budget": budget})
    elif method == "neckopt":  # the iterations that fit in the budget
        new_st = st.model_copy(update={"iterations": iterations_within(study, budget)})
    elif method in _SAMPLERS:
        new_st = st.model_validate({"type": "direct", "sampler": _SAMPLERS[method], "budget": budget, "batch": batch})
    else:
        new_st = st
    variant = _variant(study, seed=seed, strategy=new_st)
    if noise > 0:
        variant = _with_noise(variant, noise)
    wrap = (lambda ev: NoisyEvaluator(ev, noise, seed, list(study.spec.parameters))) if noise > 0 else None
    timer = EvaluatorTime()
    with _context(variant, folder, wrap, progress=timer) as ctx:
        t0 = time.perf_counter()
        ctx.store.set_meta(study_hash=variant.evaluation_hash(), seed=seed, name=variant.spec.name, state="running")
        if method == "neckopt" or method in _SAMPLERS:
            strategy.run(ctx)
        elif method == "scipy-dual-annealing":
            _dual_annealing(ctx, budget, seed)
        elif method == "pymoo-nsga2":
            _pymoo_nsga2(ctx, budget, batch, seed)
        else:
            _bayes_opt_sdr(ctx, budget, seed)
        wall = time.perf_counter() - t0
        ctx.store.set_meta(state="finished")
        records = [ctx.record(row) for row in ctx.store.runs()]
        rounds = ctx.store.run_rounds()
    if study.spec.multi_objective:
        return score_moo(ctx, method, k, records, wall, timer.seconds, study.spec.strategy.reference_point, rounds)
    return score(study, method, k, records, wall, timer.seconds, rounds)


@contextlib.contextmanager
def _context(study, folder, wrap_evaluator=None, progress=None):
    """A Context on a store in ``folder`` with the study's evaluator (optionally wrapped) and
    executor, closed afterwards."""
    from ..strategy import Context
    from ..strategy.context import close_workers, workers

    folder.mkdir(parents=True, exist_ok=True)
    store = Store(folder)
    evs, exs = workers(study, folder)
    try:
        shown = {c: wrap_evaluator(ev) for c, ev in evs.items()} if wrap_evaluator else evs
        yield Context(study, store, shown, exs, progress=progress)
    finally:
        close_workers(evs, exs)
        store.close()


def reference_optimum(study, out):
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


class NoisyEvaluator:
    """An evaluator whose runs carry the scalar ``bench_noise`` = sd · z(point), z ~ N(0, 1)
    drawn from (seed, hash of the point): the same point always gets the same noise.  Picklable
    (it travels to worker processes, Dask and Slurm with the evaluator it wraps)."""

    def __init__(self, inner, sd, seed, names):
        self.inner, self.sd, self.seed, self.names = inner, sd, seed, names
        self.vectorised, self.uses_run_dirs, self.timeout = inner.vectorised, inner.uses_run_dirs, inner.timeout

    def evaluate(self, designs, run_dirs=None):
        results = self.inner.evaluate(designs, run_dirs) if run_dirs is not None else self.inner.evaluate(designs)
        for d, r in zip(designs, results):
            key = point_key(self.names, np.array([d[n] for n in self.names], float))
            h = int(hashlib.sha256(key.encode()).hexdigest()[:15], 16)
            r.scalars[NOISE] = self.sd * float(np.random.default_rng([self.seed, h]).standard_normal())
        return results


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
        v = penalised_or_inf(r)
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
    opt = BayesianOptimization(
        f=lambda **p: -f([p[n] for n in names]),
        pbounds={n: (float(a), float(b)) for n, a, b in zip(names, ctx.space.lower, ctx.space.upper)},
        random_state=seed,
        verbose=0,
        allow_duplicate_points=True,
        bounds_transformer=SequentialDomainReductionTransformer(),
    )
    opt.probe(dict(zip(names, _start(ctx))), lazy=True)
    init = min(5, budget - 1)
    try:
        opt.maximize(init_points=init, n_iter=max(budget - 1 - init, 0))
    except _BudgetSpent:
        pass


def _pymoo_nsga2(ctx, budget, batch, seed):
    """pymoo's NSGA-II on the evaluator itself (ask and tell, pymoo docs): a generation of
    ``batch`` points is one round of runs; failed runs count as the worst seen."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.evaluator import Evaluator
    from pymoo.core.problem import Problem
    from pymoo.problems.static import StaticProblem

    space, groups = ctx.space, ctx.composite.groups
    problem = Problem(
        n_var=space.n, n_obj=len(groups), n_ieq_constr=1 if ctx.spec.constraints else 0, xl=space.lower, xu=space.upper
    )
    algorithm = NSGA2(pop_size=max(batch, 4))
    algorithm.setup(problem, termination=("n_eval", budget), seed=seed, verbose=False)
    k, used = 0, 0
    while algorithm.has_next() and used < budget:
        k += 1
        pop = algorithm.ask()
        X = np.clip(pop.get("X"), space.lower, space.upper)[: budget - used]
        pop = pop[: len(X)]
        records = ctx.evaluate(space.snap(X) if space.discrete else X, k, "trial")
        used += len(X)
        F = np.array([ctx.composite.objectives(r.terms) if r.ok else [np.inf] * len(groups) for r in records])
        worst = (
            np.nanmax(np.where(np.isfinite(F), F, np.nan), axis=0) if np.isfinite(F).any() else np.zeros(len(groups))
        )
        F = np.where(np.isfinite(F), F, worst + np.abs(worst) + 1.0)
        out = {"F": F}
        if ctx.spec.constraints:
            out["G"] = np.array([[r.penalty if r.ok else 1.0] for r in records])
        Evaluator().eval(StaticProblem(problem, **out), pop)
        algorithm.tell(infills=pop)
