"""The analytic problems of lsopt-methods.md §7.2 through ``neckopt bench``: neckopt's linear
SRSM (LS-OPT's default recipe) and quadratic SRSM against optuna TPE / CMA-ES, random search and
scipy's dual_annealing at 10 SRSM iterations' worth of evaluations, 5 seeds each.

    python benchmarks/analytic_suite.py [--seeds 5] [--only booth,branin,...]

Per problem it prints the command-equivalent, the median best objective of each method and the
median evaluations to get within 1 % / 10 % of the known optimum (of |f*|, or absolute 0.01 / 0.1
where f* = 0).  The study files are written to results/bench/analytic/<problem>.yaml; a problem whose folder holds
a finished benchmark is read back, not rerun (delete the folder to rerun it).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from scipy.optimize import minimize

from neckopt.bench import bench
from neckopt.examples.analytic import KNOWN_MINIMA, two_bar_truss_f, two_bar_truss_g
from neckopt.study import load_study

ROOT = Path(__file__).resolve().parent.parent
PEERS = ["optuna-tpe", "optuna-cmaes", "random", "scipy-dual-annealing"]
PROBLEMS = {  # name: (function, lower, upper)
    "booth": ("booth", [-10, -10], [10, 10]),
    "branin": ("branin", [-5, 0], [10, 15]),
    "six_hump_camel": ("six_hump_camel", [-3, -2], [3, 2]),
    "goldstein_price": ("goldstein_price", [-2, -2], [2, 2]),
    "rosenbrock": ("rosenbrock", [-2, -2], [2, 2]),
    "hartmann3": ("hartmann3", [0] * 3, [1] * 3),
    "hartmann6": ("hartmann6", [0] * 6, [1] * 6),
    "sphere2": ("shifted_sphere", [-5] * 2, [5] * 2),
    "sphere5": ("shifted_sphere", [-5] * 5, [5] * 5),
    "sphere10": ("shifted_sphere", [-5] * 10, [5] * 10),
}


def study_text(name, function, lower, upper, surface, optimum, start=None, extra=""):
    params = "\n".join(
        f"  x{i + 1}: {{lower: {lo}, upper: {hi}{'' if start is None else f', start: {start[i]}'}}}"
        for i, (lo, hi) in enumerate(zip(lower, upper))
    )
    return (
        f"name: {name}-{surface}\nseed: 0\nparameters:\n{params}\n"
        f'evaluator: {{type: python, function: "neckopt.examples.analytic:{function}"}}\n{extra}'
        f"strategy: {{type: srsm, iterations: 10, surface: {surface}}}\nbenchmark: {{optimum: {optimum!r}}}\n"
    )


def scalar_objective():
    return "responses: {f: {scalar: f}}\nobjective: {terms: [{type: response, response: f}]}\n"


def truss_study(surface):
    ref = minimize(
        two_bar_truss_f,
        [2, 1],
        method="SLSQP",
        bounds=[(0.2, 4), (0.1, 1.6)],
        constraints={"type": "ineq", "fun": lambda x: 1 - two_bar_truss_g(x)},
    )
    extra = (
        "responses: {weight: {scalar: weight}, stress1: {scalar: stress1}, stress2: {scalar: stress2}}\n"
        "objective: {terms: [{type: response, response: weight}]}\n"
        "constraints: [{response: stress1, upper: 1.0}, {response: stress2, upper: 1.0}]\n"
    )
    return study_text(
        "two_bar_truss", "two_bar_truss", [0.2, 0.1], [4.0, 1.6], surface, float(ref.fun), start=[2.0, 1.0], extra=extra
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--only", default=",".join([*PROBLEMS, "two_bar_truss"]))
    args = ap.parse_args()
    folder = ROOT / "results" / "bench" / "analytic"
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in args.only.split(","):
        for surface in ("linear", "quadratic"):
            if name == "two_bar_truss":
                text = truss_study(surface)
            else:
                function, lo, hi = PROBLEMS[name]
                fstar = KNOWN_MINIMA[function][0]
                text = study_text(name, function, lo, hi, surface, fstar, extra=scalar_objective())
            path = folder / f"{name}-{surface}.yaml"
            path.write_text(text)
            against = PEERS if surface == "linear" else []  # peers once per problem
            out = folder / f"{name}-{surface}"
            print(
                f"$ neckopt bench {path.relative_to(ROOT)} --seeds {args.seeds} "
                f"--against {','.join(against) or chr(39) * 2} --output {out.relative_to(ROOT)}",
                flush=True,
            )
            if (out / "bench.csv").exists():  # done by an earlier (interrupted) call
                summary = pd.read_csv(out / "bench.csv")
                reference = load_study(path, check_evaluator=False).spec.benchmark.optimum
            else:
                res = bench(path, seeds=args.seeds, against=against, output=out)
                summary, reference = res.summary, res.reference
            for _, r in summary.iterrows():
                method = f"neckopt-{surface}" if r["method"] == "neckopt" else r["method"]
                rows.append(
                    {
                        "problem": name,
                        "f*": reference,
                        "method": method,
                        "best_median": r["best_median"],
                        "evals_to_1pct": r.get("evals_to_1pct"),
                        "evals_to_10pct": r.get("evals_to_10pct"),
                        "evaluations": r["evaluations"],
                        "rounds": r["rounds"],
                        "overhead_s": r["overhead_s"],
                    }
                )
    df = pd.DataFrame(rows)
    with pd.option_context("display.width", 250, "display.max_columns", 30, "display.max_rows", 500):
        print(df.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print("\nmedian evaluations to within 1 % (inf: not reached), problems x methods:")
    table = df.pivot(index="problem", columns="method", values="evals_to_1pct")
    print(table.to_string(float_format=lambda v: f"{v:.0f}"))


if __name__ == "__main__":
    main()
