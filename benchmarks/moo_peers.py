"""Several objectives: neckopt's metamodel MOO (strategy moo, RBF surfaces, NSGA-II on them)
against optuna's NSGA-II and MOTPE, pymoo's NSGA-II on the true functions and random search, at
the same number of evaluations, through ``neckopt bench``.

    python benchmarks/moo_peers.py                  # 5 seeds, 110 evaluations: about 15 minutes on 2 cores
    python benchmarks/moo_peers.py --seeds 2 --only zdt1
    python benchmarks/moo_peers.py --moved --budget 110 200     # the shifted and rotated variants

Problems: ZDT1, ZDT2, ZDT3 in 6 variables (the standard 30 is beyond 110 evaluations of any
method here) and DTLZ2 with 3 objectives in 6 variables, reference points (1.1, 1.1) and (1.1,
1.1, 1.1); and the head-neck twin with retraction error against rotation error
(studies/headneck/moo-twin.yaml, reference (0.1, 0.15)).  Each method gets 110 evaluations;
the peers in rounds of 10 (11 rounds), neckopt in its own: 10 space-filling points, then 5
iterations of 10 space-filling and 10 front points (6 rounds).  Printed: the median hypervolume
of each method's feasible front over the seeds (higher is better) and its rounds.

``--moved``: the shifted and rotated variants of ZDT1–3 (4 variables) and DTLZ2 (5 variables),
whose Pareto sets lie inside the box (neckopt.examples.moo: the offset, the orthogonal matrix
and the fronts, which are the classic ones), noise-free, at each ``--budget``.  Peers on the
true functions, in rounds of 10: optuna's NSGA-II with population 20 and 50 (its default),
MOTPE (constant liar), pymoo's NSGA-II (population 20, 10 offspring a generation) and random
search; optuna's GP sampler is left out when torch (which it needs) is not installed.  neckopt:
strategy ``moo`` (``--infill``: its ``front_infill``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = {"zdt1": 2, "zdt2": 2, "zdt3": 2, "dtlz2": 3}
#: the variants with the Pareto set inside the box: objectives, variables
MOVED = {
    f"{b}_{kind}": (3 if b == "dtlz2" else 2, 5 if b == "dtlz2" else 4)
    for kind in ("shifted", "rotated")
    for b in PROBLEMS
}
ROUND = 10


def analytic_study(folder: Path, name: str, n_obj: int, n_var: int = 6, **strategy) -> Path:
    spec = {
        "name": f"bench-{name}",
        "seed": 1,
        "parameters": {f"x{i}": {"lower": 0.0, "upper": 1.0} for i in range(1, n_var + 1)},
        "evaluator": {"type": "python", "function": f"neckopt.examples.moo:{name}"},
        "responses": {f"f{i}": {"scalar": f"f{i}"} for i in range(1, n_obj + 1)},
        "objectives": [
            {"name": f"obj{i}", "terms": [{"type": "response", "response": f"f{i}"}]} for i in range(1, n_obj + 1)
        ],
        "strategy": {
            "type": "moo",
            "iterations": 6,
            "points": 10,
            "surface": "rbf",
            "reference_point": [1.1] * n_obj,
            **strategy,
        },
        "analysis": {"report": False},
    }
    p = folder / f"{name}.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    return p


PEERS = ("optuna-nsga2-20", "optuna-nsga2-50", "optuna-motpe", "optuna-gp", "pymoo-nsga2-20", "random")


def available_peers():
    import importlib.util

    return [p for p in PEERS if p != "optuna-gp" or importlib.util.find_spec("torch") is not None]


def peer_objectives(method: str, f, n_var: int, n_obj: int, budget: int, seed: int) -> np.ndarray:
    """The objectives of every evaluation a peer makes on the true function ``f`` over [0, 1]ⁿ, in
    rounds of :data:`ROUND` points (asked together, told together)."""
    rng = np.random.default_rng(seed)
    if method == "random":
        return np.array([f(x) for x in rng.random((budget, n_var))])
    if method.startswith("pymoo"):
        return _pymoo_nsga2(f, n_var, n_obj, budget, seed, int(method.rsplit("-", 1)[1]))
    import warnings

    import optuna
    from optuna.distributions import FloatDistribution

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    s = optuna.samplers
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if method.startswith("optuna-nsga2"):
            sampler = s.NSGAIISampler(seed=seed, population_size=int(method.rsplit("-", 1)[1]))
        elif method == "optuna-motpe":
            sampler = s.TPESampler(seed=seed, constant_liar=True)
        else:
            sampler = s.GPSampler(seed=seed)
    study = optuna.create_study(directions=["minimize"] * n_obj, sampler=sampler)
    dists = {f"x{i}": FloatDistribution(0.0, 1.0) for i in range(n_var)}
    F = []
    while len(F) < budget:
        trials = [study.ask(dists) for _ in range(min(ROUND, budget - len(F)))]
        for t in trials:
            y = f(np.array([t.params[f"x{i}"] for i in range(n_var)]))
            study.tell(t, [float(v) for v in y])
            F.append(y)
    return np.array(F)


def _pymoo_nsga2(f, n_var, n_obj, budget, seed, pop):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.evaluator import Evaluator
    from pymoo.core.problem import Problem
    from pymoo.problems.static import StaticProblem

    problem = Problem(n_var=n_var, n_obj=n_obj, xl=0.0, xu=1.0)
    algorithm = NSGA2(pop_size=pop, n_offsprings=ROUND)
    algorithm.setup(problem, termination=("n_eval", budget), seed=seed, verbose=False)
    F = []
    while algorithm.has_next() and len(F) < budget:
        offspring = algorithm.ask()
        offspring = offspring[: budget - len(F)]
        Fk = np.array([f(x) for x in offspring.get("X")])
        F.extend(Fk)
        Evaluator().eval(StaticProblem(problem, F=Fk), offspring)
        algorithm.tell(infills=offspring)
    return np.array(F)


def front_hypervolume(F, reference) -> float:
    from neckopt.metrics.pareto import hypervolume, non_dominated

    return hypervolume(F[non_dominated(F)], reference)


def moved(args, tmp):
    """The shifted and rotated variants: neckopt's moo through ``neckopt bench``, the peers on
    the true functions; rows of (problem, budget, method, median, q1, q3, evaluations, rounds, wall)."""
    import time

    from neckopt.bench import bench
    from neckopt.examples.moo import VARIANTS

    rows = []
    strategy = {
        "surface": args.surface,
        "points": ROUND,
        **({"front_infill": args.infill} if args.infill else {}),
        **({"space_filling": args.space_filling} if args.space_filling is not None else {}),
    }
    for name in args.only or MOVED:
        n_obj, n_var = MOVED[name]
        ref = [1.1] * n_obj
        for budget in args.budget:
            study = analytic_study(tmp, name, n_obj, n_var, **strategy)
            res = bench(
                study, budget=budget, seeds=args.seeds, against=(), batch=ROUND, output=tmp / f"{name}-{budget}-bench"
            )
            r = res.summary.iloc[0]
            rows.append(
                (
                    name,
                    budget,
                    "neckopt",
                    r["best_median"],
                    r["best_q1"],
                    r["best_q3"],
                    r["evaluations"],
                    r["rounds"],
                    r["wall_s"],
                )
            )
            print(
                f"{name} {budget} neckopt {r['best_median']:.4f} {list(res.runs['best'].round(4))}",
                file=sys.stderr,
                flush=True,
            )
            for method in available_peers() if args.peers is None else args.peers:
                hv, wall = [], []
                for k in range(args.seeds):
                    t0 = time.perf_counter()
                    F = peer_objectives(method, VARIANTS[name], n_var, n_obj, budget, 1 + k)
                    wall.append(time.perf_counter() - t0)
                    hv.append(front_hypervolume(F, ref))
                q1, med, q3 = np.percentile(hv, [25, 50, 75])
                rows.append(
                    (name, budget, method, med, q1, q3, len(F), int(np.ceil(budget / ROUND)), float(np.median(wall)))
                )
                print(f"{name} {budget} {method} {med:.4f} {np.round(hv, 4).tolist()}", file=sys.stderr, flush=True)
    print(f"{args.seeds} seeds; hypervolume median [quartiles] against (1.1, 1.1) or (1.1, 1.1, 1.1), higher is better")
    print(
        f"{'problem':14s} {'evals':>5s} {'method':15s} {'hypervolume':>11s} {'q1':>7s} {'q3':>7s} "
        f"{'used':>5s} {'rounds':>6s} {'wall s':>7s}"
    )
    for name, budget, method, med, q1, q3, ev, rounds, wall in rows:
        print(
            f"{name:14s} {budget:5d} {method:15s} {med:11.4f} {q1:7.4f} {q3:7.4f} {ev:5.0f} {rounds:6.0f} {wall:7.1f}"
        )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument(
        "--budget",
        type=int,
        nargs="+",
        default=None,
        help="evaluations (default 110; --moved: several allowed, default 110 200)",
    )
    ap.add_argument("--only", nargs="*", help=f"problems: zdt1 zdt2 zdt3 dtlz2 headneck (--moved: {' '.join(MOVED)})")
    ap.add_argument("--moved", action="store_true", help="the shifted and rotated variants")
    ap.add_argument("--peers", nargs="*", help=f"--moved: the peers (default {' '.join(PEERS)})")
    ap.add_argument("--infill", help="--moved: neckopt's strategy.front_infill")
    ap.add_argument("--surface", default="rbf", help="--moved: neckopt's strategy.surface")
    ap.add_argument("--space-filling", type=int, help="--moved: neckopt's strategy.space_filling (default auto)")
    args = ap.parse_args(argv)
    if args.moved:
        args.budget = args.budget or [110, 200]
        with tempfile.TemporaryDirectory() as d:
            moved(args, Path(d))
        return
    args.budget = (args.budget or [110])[0]
    from neckopt.bench import bench

    names = args.only or [*PROBLEMS, "headneck"]
    rows = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for name in names:
            study = (
                ROOT / "studies" / "headneck" / "moo-twin.yaml"
                if name == "headneck"
                else analytic_study(tmp, name, PROBLEMS[name])
            )
            res = bench(
                study,
                budget=args.budget,
                seeds=args.seeds,
                batch=10,
                output=tmp / f"{name}-bench",
                progress=lambda msg: print(msg, file=sys.stderr, flush=True),
            )
            for _, r in res.summary.iterrows():
                rows.append(
                    (
                        name,
                        r["method"],
                        r["best_median"],
                        r["best_q1"],
                        r["best_q3"],
                        r["evaluations"],
                        r["rounds"],
                        r["wall_s"],
                    )
                )
            print(f"{name}: done", file=sys.stderr, flush=True)
    print(f"{args.seeds} seeds, {args.budget} evaluations; hypervolume median [quartiles], higher is better")
    print(
        f"{'problem':9s} {'method':13s} {'hypervolume':>12s} {'q1':>8s} {'q3':>8s} "
        f"{'evals':>6s} {'rounds':>6s} {'wall s':>7s}"
    )
    for name, method, med, q1, q3, ev, rounds, wall in rows:
        print(f"{name:9s} {method:13s} {med:12.4f} {q1:8.4f} {q3:8.4f} {ev:6.0f} {rounds:6.0f} {wall:7.1f}")


if __name__ == "__main__":
    main()
