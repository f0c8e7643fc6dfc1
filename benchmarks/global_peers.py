"""A global phase on functions it was not developed on (issue #41): the relabelled multimodal set
of :mod:`neckopt.examples.multimodal` (Hartmann-3/6, Shekel-5/10 permuted and reflected;
rescaled Branin, Levy-5 and Ackley-6 rotated and shifted; Michalewicz-5 permuted and
reflected), each method with the same budget in rounds of 12 and the same seeds.

    python benchmarks/global_peers.py [--functions hartmann6_pr,...] [--seeds 10 | --seeds 0,3]
        [--budget 240] [--methods neckopt,neckopt-g15,srsm,optuna-tpe,...]

Methods: ``neckopt`` — SRSM with ``global_iterations: auto`` (expected-improvement infill on
Kriging, the study a user writes without tuning); ``neckopt-g15`` — the settings of
studies/hartmann6-global.yaml (15 global iterations, then 4 of domain reduction); ``srsm`` —
plain quadratic SRSM; these through ``neckopt bench``'s runner, with its store.  The peers run
on the function in process (:func:`run_peer`): optuna TPE and CMA-ES asking 12 trials a round,
``cmaes-ipop`` (optuna's CMA-ES with IPOP restarts, population 12 doubled at each restart; Auger
& Hansen 2005), random; scipy's dual_annealing, optuna's GP sampler (``optuna-gp``; it needs PyTorch, which
neckopt does not install, and has no constant liar, so a batch of asks would repeat one point) and
bayes_opt (``bayes-opt``: its default GP and UCB, 5 random points after the centre) one run a
round, for reference; ``bayes-opt-sdr`` (``neckopt bench``'s, with its store) only if asked.

A seed is "within 1 %" when its best f satisfies ``f - f* <= 0.01 (f_med - f*)``, f* the known
minimum and f_med the median of f over the unit cube (2^14 Sobol points, seed 0): 1 % of the
function's typical range (for Hartmann-6 0.032, about 1 % of |f*|; defined also where f* = 0).
Every (function, method, seed) is kept in ``results/bench/global/b<budget>/<function>/<method>/``
(``seed-<k>.json``); a later call reuses what is there.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd

from neckopt.examples.multimodal import VARIANTS
from neckopt.fileio import write_atomic

ROOT = Path(__file__).resolve().parent.parent
BATCH = 12
#: the surface optimiser's cost limit (hybrid SA: ASA then a local search) of every neckopt method: at
#: the default 1000 acceptances ASA's one-at-a-time predictions of a 200-point Kriging surface took
#: most of a seed's time on this shared machine (py-spy); the points of ``global_iterations: auto``
#: do not come from it, only each iteration's verification point does
ASA = {"limit_acceptances": 200}
NECKOPT = {  # method: the study's strategy (iterations are cut to the budget by neckopt bench's rule)
    "neckopt": {
        "type": "srsm",
        "iterations": 19,
        "global_iterations": "auto",
        "surface": "kriging",
        "design": "space_filling",
        "points": 11,
        "asa": ASA,
    },
    "neckopt-g15": {
        "type": "srsm",
        "iterations": 19,
        "global_iterations": 15,
        "infill": "expected_improvement",
        "surface": "kriging",
        "design": "space_filling",
        "points": 11,
        "asa": ASA,
    },
    "srsm": {"type": "srsm", "iterations": 100, "surface": "quadratic", "asa": ASA},
}
BENCH_PEERS = ("optuna-tpe", "optuna-cmaes", "random", "scipy-dual-annealing", "bayes-opt-sdr")
DEFAULT_METHODS = (
    "neckopt",
    "neckopt-g15",
    "srsm",
    "optuna-tpe",
    "optuna-cmaes",
    "cmaes-ipop",
    "random",
    "scipy-dual-annealing",
    "optuna-gp",
    "bayes-opt",
)
#: the peers that run one evaluation a round (sequential by design): their rounds are their evaluations
SEQUENTIAL = ("scipy-dual-annealing", "optuna-gp", "bayes-opt")
LABELS = {
    "neckopt": "neckopt (global_iterations: auto)",
    "neckopt-g15": "neckopt (15 global iterations, #21)",
    "srsm": "plain SRSM (quadratic)",
    "optuna-tpe": "optuna TPE",
    "optuna-cmaes": "optuna CMA-ES",
    "cmaes-ipop": "optuna CMA-ES, IPOP restarts",
    "random": "random",
    "scipy-dual-annealing": "scipy dual_annealing (1 run a round)",
    "bayes-opt-sdr": "bayes_opt + SDR",
    "optuna-gp": "optuna GP (1 run a round)",
    "bayes-opt": "bayes_opt (1 run a round)",
}


def median_value(name) -> float:
    from scipy.stats import qmc

    v = VARIANTS[name]
    U = qmc.Sobol(v.d, seed=0).random(2**14)
    return float(np.median([v(u) for u in U]))


def study_yaml(name, strategy) -> str:
    v = VARIANTS[name]
    params = "\n".join(f"  x{i + 1}: {{lower: 0.0, upper: 1.0}}" for i in range(v.d))
    return (
        f"name: {name}\nseed: 1\nparameters:\n{params}\n"
        'evaluator:\n  type: python\n  function: "neckopt.examples.multimodal:evaluate"\n'
        f"  options: {{function: {name}}}\n"
        "responses:\n  f: {scalar: f}\n"
        "objective:\n  terms:\n    - {type: response, response: f, goal: min}\n"
        f"strategy: {json.dumps(strategy)}\nanalysis: {{plot_files: [], report: false}}\n"
        f"benchmark:\n  optimum: {v.optimum!r}\n"
    )


def run_bench_method(name, method, k, budget, folder):
    """One seed of a method through ``neckopt bench``'s runner: (best, evaluations, rounds, wall s)."""
    from neckopt.bench.methods import run_method
    from neckopt.study import load_study

    strategy = NECKOPT.get(method, NECKOPT["srsm"])
    src = folder.parent / f"{method}.yaml"
    src.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(src, study_yaml(name, strategy))
    study = load_study(src)
    if method in NECKOPT:
        from neckopt.bench.methods import iterations_within

        st = study.spec.strategy
        its = iterations_within(study, budget)
        study = study.with_spec(strategy=st.model_copy(update={"iterations": its}))
    shutil.rmtree(folder, ignore_errors=True)  # an unfinished seed starts again
    row, _ = run_method(study, "neckopt" if method in NECKOPT else method, k, budget, BATCH, 0.0, folder)
    return row["best"], row["evaluations"], row["rounds"], row["wall_s"]


class _Spent(Exception):
    """The budget is spent (stops a peer that would go on)."""


def run_peer(name, method, k, budget):
    """A peer on the function itself, in process: optuna's samplers asked 12 trials a round (ask
    and tell; the centre, SRSM's start, the first trial, as ``neckopt bench`` enqueues it; TPE
    with its constant liar, CMA-ES with population 12, IPOP doubling it at each restart), random
    points, or scipy's dual_annealing one run a round from the centre.  The same samplers and
    settings as ``neckopt bench`` (:func:`neckopt.strategy.direct.make_sampler`) without its
    store, whose per-round cost on this shared machine made 10 seeds of 8 functions take hours."""
    import warnings

    import optuna
    from scipy.optimize import dual_annealing

    from neckopt.strategy.direct import make_sampler

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    v, seed = VARIANTS[name], 1 + k  # neckopt bench's seed: the study's (1) + k
    t0, seen = time.perf_counter(), []

    def f(u):  # the value each peer sees; the budget's end stops dual_annealing
        if len(seen) >= budget:
            raise _Spent
        seen.append(v(np.clip(u, 0.0, 1.0)))
        return seen[-1]

    if method == "scipy-dual-annealing":
        try:
            dual_annealing(f, [(0.0, 1.0)] * v.d, maxfun=budget, rng=seed, x0=np.full(v.d, 0.5))
        except _Spent:
            pass
        return min(seen), len(seen), len(seen), time.perf_counter() - t0
    if method == "bayes-opt":
        from bayes_opt import BayesianOptimization

        names = [f"x{i + 1}" for i in range(v.d)]
        opt = BayesianOptimization(
            f=lambda **p: -f(np.array([p[n] for n in names])),
            pbounds={n: (0.0, 1.0) for n in names},
            random_state=seed,
            verbose=0,
            allow_duplicate_points=True,
        )
        opt.probe({n: 0.5 for n in names}, lazy=True)
        try:
            opt.maximize(init_points=5, n_iter=budget)
        except _Spent:
            pass
        return min(seen), len(seen), len(seen), time.perf_counter() - t0
    if method == "random":
        f(np.full(v.d, 0.5))
        for u in np.random.default_rng(seed).random((budget - 1, v.d)):
            f(u)
        return min(seen), len(seen), math.ceil(len(seen) / BATCH), time.perf_counter() - t0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if method == "optuna-gp":  # needs PyTorch (not a neckopt dependency)
            sampler = optuna.samplers.GPSampler(seed=seed, deterministic_objective=True)
        elif method == "cmaes-ipop":
            sampler = optuna.samplers.CmaEsSampler(seed=seed, restart_strategy="ipop", popsize=BATCH, inc_popsize=2)
        else:
            sampler = make_sampler({"optuna-tpe": "tpe", "optuna-cmaes": "cmaes"}[method], seed, BATCH)
        study = optuna.create_study(sampler=sampler)
        names = [f"x{i + 1}" for i in range(v.d)]
        study.enqueue_trial({n: 0.5 for n in names})
        dists = {n: optuna.distributions.FloatDistribution(0.0, 1.0) for n in names}
        per = 1 if method in SEQUENTIAL else BATCH  # GPSampler has no constant liar: a batch would repeat
        while len(seen) < budget:
            trials = [study.ask(dists) for _ in range(min(per, budget - len(seen)))]
            values = [f(np.array([t.params[n] for n in names])) for t in trials]
            for t, y in zip(trials, values):
                study.tell(t, y)
    return min(seen), len(seen), math.ceil(len(seen) / per), time.perf_counter() - t0


def default_methods() -> tuple:
    """Every method, but optuna's GP sampler where PyTorch (not a neckopt dependency) is missing."""
    import importlib.util

    return tuple(m for m in DEFAULT_METHODS if m != "optuna-gp" or importlib.util.find_spec("torch") is not None)


def seeds_of(text) -> list[int]:
    """``10``: seeds 0 .. 9; ``0,3`` (or ``2,``): those."""
    return list(range(int(text))) if "," not in text else [int(s) for s in text.split(",") if s != ""]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--functions", default=",".join(VARIANTS), help=f"among {', '.join(VARIANTS)}")
    ap.add_argument("--seeds", default="10", help="a count (0 .. N-1) or a comma-separated list")
    ap.add_argument("--budget", type=int, default=240)
    ap.add_argument(
        "--methods",
        default=",".join(default_methods()),
        help="default: all; optuna-gp only where PyTorch is installed (optuna's GP sampler needs it)",
    )
    ap.add_argument("--report", action="store_true", help="only tabulate the seeds already run")
    args = ap.parse_args()
    seeds, methods = seeds_of(args.seeds), args.methods.split(",")
    unknown = [m for m in methods if m not in LABELS]
    if unknown:
        raise SystemExit(f"unknown method(s) {unknown}; choose from {', '.join(LABELS)}")
    base = ROOT / "results" / "bench" / "global" / f"b{args.budget}"
    print(
        f"$ python benchmarks/global_peers.py --functions {args.functions} --seeds {args.seeds} "
        f"--budget {args.budget} --methods {args.methods}",
        flush=True,
    )
    rows = []
    for name in args.functions.split(","):
        v, f_med = VARIANTS[name], median_value(name)
        tol = 0.01 * (f_med - v.optimum)
        for method in methods:
            for k in seeds:
                out = base / name / method / f"seed-{k}.json"
                if out.exists():
                    r = json.loads(out.read_text())
                elif args.report:
                    continue
                else:
                    t0 = time.perf_counter()
                    if method in NECKOPT or method == "bayes-opt-sdr":
                        best, n, rounds, wall = run_bench_method(name, method, k, args.budget, out.with_suffix(""))
                    else:
                        best, n, rounds, wall = run_peer(name, method, k, args.budget)
                    r = {"best": float(best), "evaluations": int(n), "rounds": int(rounds), "wall_s": float(wall)}
                    out.parent.mkdir(parents=True, exist_ok=True)
                    write_atomic(out, json.dumps(r))
                    print(
                        f"{name} {method} seed {k}: {best:.6g} in {rounds} rounds ({time.perf_counter() - t0:.0f} s)",
                        flush=True,
                    )
                rows.append(
                    {"function": name, "method": method, "seed": k, **r, "hit": bool(r["best"] - v.optimum <= tol)}
                )
    df = pd.DataFrame(rows)
    write_atomic(base / "runs.csv", df.to_csv(index=False))
    print(table(df, methods))


def table(df, methods) -> str:
    """Per function and method: seeds within 1 %, median best, median rounds; then the share over all."""
    lines = ["| function (f*) | " + " | ".join(LABELS[m] for m in methods) + " |", "|---|" + "---|" * len(methods)]
    for name, g in df.groupby("function", sort=False):
        cells = []
        for m in methods:
            h = g[g["method"] == m]
            cells.append(
                f"{int(h['hit'].sum())}/{len(h)}, {h['best'].median():.4g}, {h['rounds'].median():.0f} r"
                if len(h)
                else "–"
            )
        lines.append(f"| {name} ({VARIANTS[name].optimum:.6g}) | " + " | ".join(cells) + " |")
    share = [df[df["method"] == m]["hit"].mean() for m in methods]
    lines.append("| **share within 1 %** | " + " | ".join(f"**{s:.0%}**" for s in share) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
