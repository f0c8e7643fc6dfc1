"""The six-parameter head-neck twin (studies/headneck/twin-apf-6.yaml, linear SRSM) against the
same study with Kriging surfaces and the sequential strategy (twin-apf-6-kriging.yaml), at the
same budget (the SRSM study's: its global phase, 10 iterations and end-game, 261 runs), over a
few seeds: objective, worst parameter error (fraction of its range), per-parameter error,
evaluations and wall time.  Outputs in ``results/bench/twin6-linear``, ``…-kriging`` (new folders).

    python benchmarks/kriging_vs_srsm.py [--seeds 3]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from neckopt.bench import bench
from neckopt.bench.methods import default_budget
from neckopt.study import load_study

ROOT = Path(__file__).resolve().parent.parent
STUDIES = {
    "linear SRSM": "studies/headneck/twin-apf-6.yaml",
    "kriging sequential": "studies/headneck/twin-apf-6-kriging.yaml",
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    rows = []
    budget = default_budget(load_study(ROOT / STUDIES["linear SRSM"]))  # what bench gives the SRSM study
    for label, study in STUDIES.items():
        spec = load_study(ROOT / study, check_evaluator=False).spec  # truth and bounds
        truth = spec.benchmark.truth
        width = {n: spec.parameters[n].upper - spec.parameters[n].lower for n in truth}
        out = ROOT / "results" / "bench" / ("twin6-" + label.split()[0])
        print(
            f"$ neckopt bench {study} --seeds {args.seeds} --budget {budget} --against '' "
            f"--output {out.relative_to(ROOT)}",
            flush=True,
        )
        res = bench(ROOT / study, budget=budget, seeds=args.seeds, against=(), output=out)
        for _, r in res.runs.iterrows():
            row = {"strategy": label, "seed": r["seed"], "objective": r["best"], "worst_error": r["param_error"]}
            row.update({f"err_{n}": abs(r[n] - v) / width[n] for n, v in truth.items()})
            row.update({"evaluations": r["evaluations"], "wall_s": r["wall_s"]})
            rows.append(row)
    df = pd.DataFrame(rows)
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(df.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        print("\nmedian over seeds:")
        print(
            df.groupby("strategy", sort=False)
            .median(numeric_only=True)
            .drop(columns="seed")
            .to_string(float_format=lambda v: f"{v:.4g}")
        )
    print("(objective at the truth: the target's noise floor; see results/bench/*/bench.csv)")


if __name__ == "__main__":
    main()
