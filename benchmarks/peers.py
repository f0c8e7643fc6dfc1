"""neckopt's SRSM against the peers a user would pick instead (optuna TPE and CMA-ES, random
search, scipy's dual_annealing, bayes_opt with domain reduction), same budget and seeds, through
``neckopt bench``: the 3- and 6-parameter head-neck twins at 10 SRSM iterations' worth of runs,
Hartmann-6 at 240 evaluations (quadratic SRSM, and SRSM with a global phase), Hartmann-6 again
with noise on the objective, and the CalculiX
beam twin (E and damping of a real FE model).

    python benchmarks/peers.py [--seeds 10]
        [--only twin3,twin6,hartmann6,hartmann6-noise,hartmann6-global,hartmann6-global-noise,calculix]

Each case is the command printed above its table (``neckopt bench ...``); results go to
``results/bench/<case>/`` (bench.csv, bench_runs.csv, best_so_far.csv, report.html).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

from neckopt.bench import bench

ROOT = Path(__file__).resolve().parent.parent
# bayes_opt's GP proposals cost ~1 s each by 70 evaluations (its acquisition optimisation), so
# it runs on the 3-parameter twin only: 10 seeds of 121 or 240 evaluations would take hours
FAST = "optuna-tpe,optuna-cmaes,random,scipy-dual-annealing"
CASES = {  # name: (study, options)
    "twin3": ("studies/headneck/twin-apf-3.yaml", {"against": FAST + ",bayes-opt-sdr"}),
    "twin6": ("studies/headneck/twin-apf-6.yaml", {"against": FAST}),
    "hartmann6": ("studies/hartmann6.yaml", {"budget": 240, "against": FAST}),
    "hartmann6-noise": ("studies/hartmann6.yaml", {"budget": 240, "noise": 0.05, "against": FAST}),
    # SRSM with a global phase (expected-improvement infill over the whole space, then domain reduction)
    "hartmann6-global": ("studies/hartmann6-global.yaml", {"budget": 240, "against": FAST}),
    "hartmann6-global-noise": ("studies/hartmann6-global.yaml", {"budget": 240, "noise": 0.05, "against": FAST}),
    # CalculiX runs take ~1 s each: 3 seeds (python benchmarks/peers.py --only calculix --seeds 3)
    "calculix": (
        "studies/calculix/beam-identification.yaml",
        {"against": "optuna-tpe,optuna-cmaes,scipy-dual-annealing"},
    ),
}
DEFAULT = ["twin3", "twin6", "hartmann6", "hartmann6-noise", "hartmann6-global", "hartmann6-global-noise"]
COLUMNS = [
    "method",
    "best_median",
    "best_q1",
    "best_q3",
    "param_error_median",
    "evals_to_1pct",
    "evals_to_10pct",
    "evaluations",
    "rounds",
    "wall_s",
    "evaluator_s",
    "overhead_s",
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--only", default=",".join(DEFAULT), help=f"cases among {', '.join(CASES)}")
    args = ap.parse_args()
    for name in args.only.split(","):
        study, opts = CASES[name]
        out = ROOT / "results" / "bench" / name
        flags = " ".join(f"--{k} {v}" for k, v in opts.items())
        print(
            f"\n## {name}\n$ neckopt bench {study} --seeds {args.seeds} {flags} --output {out.relative_to(ROOT)}",
            flush=True,
        )
        t0 = time.perf_counter()
        kw = {**opts, "against": opts["against"].split(",")}
        res = bench(ROOT / study, seeds=args.seeds, output=out, **kw)
        cols = [c for c in COLUMNS if c in res.summary]
        with pd.option_context("display.width", 250, "display.max_columns", 30):
            print(res.summary[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        ref = "unknown" if res.reference is None else f"{res.reference:.6g}"
        print(f"reference optimum {ref}; {time.perf_counter() - t0:.0f} s for the case", flush=True)


if __name__ == "__main__":
    main()
