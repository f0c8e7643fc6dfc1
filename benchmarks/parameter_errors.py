"""Per-parameter error of each method's answer in a ``neckopt bench`` folder: |x - truth| as a
fraction of the parameter's range, median (and worst) over seeds, from ``bench_runs.csv`` and
the truth and bounds in the study file.

    python benchmarks/parameter_errors.py STUDY.yaml results/bench/<case>
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from neckopt.study import load_study


def main(study_path, folder):
    spec = load_study(study_path, check_evaluator=False).spec
    truth = spec.benchmark.truth
    runs = pd.read_csv(Path(folder) / "bench_runs.csv")
    for n, v in truth.items():
        p = spec.parameters[n]
        runs[n] = (runs[n] - v).abs() / (p.upper - p.lower)
    g = runs.groupby("method", sort=False)[list(truth)]
    print(f"{folder}: median error per parameter (fraction of its range), over {runs['seed'].nunique()} seeds")
    print(g.median().to_string(float_format=lambda v: f"{v:.3f}"))
    print("worst over seeds:")
    print(g.max().to_string(float_format=lambda v: f"{v:.3f}"))


if __name__ == "__main__":
    main(*sys.argv[1:3])
