"""Optimiser overhead per SRSM iteration: 6 parameters, 12 points per iteration, 10 history
responses of 3000 samples each (10 curve-MSE terms), linear surfaces, hybrid SA — everything
neckopt does per iteration except simulating: D-optimal selection, all surface fits (history
surfaces: one least-squares solve for all 3000 samples), the metamodel optimisation, domain
reduction and the store writes; and, separately, the per-iteration views (runs.csv, summary).

    python benchmarks/srsm_overhead.py [--iterations 5]

The evaluator is an analytic function (microseconds), so the wall time is the overhead.  The
study rates no histories (``ratings: []``): CORA and ISO/TS 18571 of 10 histories cost about
0.1 s per run, a per-run cost, not the optimiser's (benchmarks/metrics_speed.py).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import textwrap
import time
from pathlib import Path

MODULE = """
import time
import numpy as np
T = np.linspace(0.0, 0.3, 3000)
SPENT = [0.0]

def curves(params, **options):
    t0 = time.perf_counter()
    x = np.array([params[f"x{i}"] for i in range(1, 7)])
    h = {}
    for j in range(10):
        w = np.cos(np.arange(1, 7) * (j + 1))
        shift = 0.02 * (x @ w) / 6
        h[f"h{j}"] = (T, (1 + 0.3 * x[j % 6]) * np.sin(2 * np.pi * (T - shift) / 0.2) * np.exp(-T / 0.15))
    SPENT[0] += time.perf_counter() - t0
    return {"scalars": {}, "histories": h}
"""


def make_study(folder: Path, iterations: int) -> Path:
    (folder / "curves6.py").write_text(MODULE)
    sys.path.insert(0, str(folder))
    import curves6

    t = curves6.T
    target = {
        f"h{j}": curves6.curves({f"x{i}": 0.3 + 0.05 * i for i in range(1, 7)})["histories"][f"h{j}"][1]
        for j in range(10)
    }
    import pandas as pd

    pd.DataFrame({"time": t, **target}).to_csv(folder / "target.csv", index=False)
    params = "\n".join(f"  x{i}: {{lower: 0.0, upper: 1.0}}" for i in range(1, 7))
    responses = "\n".join(f"  h{j}: {{history: h{j}}}" for j in range(10))
    terms = "\n".join(f"    - {{type: curve_mse, response: h{j}, target: ref.h{j}}}" for j in range(10))
    text = textwrap.dedent("""\
        name: srsm-overhead
        seed: 0
        parameters:
        {params}
        evaluator: {{type: python, function: "curves6:curves"}}
        responses:
        {responses}
        targets:
          ref: {{file: target.csv, time: time}}
        ratings: []
        objective:
          terms:
        {terms}
        strategy: {{type: srsm, iterations: {iterations}, surface: linear, points: 12, optimizer: hybrid_sa,
                   tolerance: {{design: 1.0e-12, objective: 1.0e-12}}}}
        """).format(params=params, responses=responses, terms=terms, iterations=iterations)
    path = folder / "study.yaml"
    path.write_text(text)
    return path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--iterations", type=int, default=5)
    args = ap.parse_args()
    import neckopt
    from neckopt.bench import bench

    with tempfile.TemporaryDirectory() as tmp:
        study = make_study(Path(tmp), args.iterations)
        import curves6

        res = bench(study, seeds=1, against=(), output=Path(tmp) / "bench")
        r = res.runs.iloc[0]
        print("6 parameters, 12 points per iteration, 10 history responses x 3000 samples, linear SRSM, hybrid SA")
        print(
            f"  strategy only (Context + SRSM, no views): {r['evaluations']} runs in {args.iterations} iterations, "
            f"wall {r['wall_s']:.2f} s, evaluator {r['evaluator_s']:.3f} s"
        )
        print(f"  optimiser overhead per iteration: {r['overhead_s'] / args.iterations:.3f} s (target < 1 s)")
        curves6.SPENT[0] = 0.0
        t0 = time.perf_counter()
        neckopt.run_study(study, output=Path(tmp) / "run")
        wall = time.perf_counter() - t0
        print(
            f"  neckopt run (views after every iteration, final analysis and report.html): wall {wall:.2f} s, "
            f"evaluator {curves6.SPENT[0]:.3f} s, {(wall - curves6.SPENT[0]) / args.iterations:.3f} s per iteration"
        )


if __name__ == "__main__":
    main()
