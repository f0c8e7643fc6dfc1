"""Reliability-based design on Youn & Choi's two-variable, three-constraint problem (β_t = 3,
x_i ~ N(d_i, 0.3); examples.reliability.youn_choi) and on the closed-form linear one
(examples.reliability.linear_capacity), side by side in one run:

- neckopt: SRSM with SORA on quadratic surfaces (``strategy.reliability_samples: 0``: the
  evaluations are the design's), for several seeds;
- the nested double loop: SLSQP over d, each constraint's β-percentile by SLSQP on ‖u‖ = β
  (exact functions; the evaluations are counted);
- the true probability of each constraint at each design: 10⁶ samples of the exact functions
  (what FORM-based design leaves: G1's 0.0014–0.0015 against the target 0.00135).

    python benchmarks/rbdo.py [--seeds 5]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from scipy.optimize import minimize
from scipy.stats import norm

import neckopt
from neckopt.examples.reliability import youn_choi

BETA, SIGMA = 3.0, 0.3
P = float(norm.sf(BETA))


def g(i, x):
    return youn_choi({"x1": x[0], "x2": x[1]})["scalars"][f"g{i}"]


def nested_double_loop():
    calls = [0]

    def counted(i, x):
        calls[0] += 1
        return g(i, x)

    def percentile(i, d):
        starts = [np.array(v, float) / np.linalg.norm(v) * BETA for v in ([-1, -1], [1, -1], [-1, 1], [1, 1])]
        return min(
            minimize(
                lambda u: counted(i, d + SIGMA * u),
                u0,
                method="SLSQP",
                options={"ftol": 1e-14},
                constraints={"type": "eq", "fun": lambda u: u @ u - BETA**2},
            ).fun
            for u0 in starts
        )

    t = time.perf_counter()
    res = minimize(
        lambda d: d[0] + d[1],
        [3.5, 3.5],
        method="SLSQP",
        bounds=[(0, 10)] * 2,
        options={"ftol": 1e-12},
        constraints=[{"type": "ineq", "fun": (lambda d, i=i: percentile(i, d))} for i in (1, 2, 3)],
    )
    return res.x, res.fun, calls[0], time.perf_counter() - t


def true_probabilities(d, n=1_000_000, seed=0):
    X = np.asarray(d, float) + SIGMA * np.random.default_rng(seed).standard_normal((n, 2))
    x1, x2 = X[:, 0], X[:, 1]
    G = [x1**2 * x2 / 20 - 1, (x1 + x2 - 5) ** 2 / 30 + (x1 - x2 - 12) ** 2 / 120 - 1, 80 / (x1**2 + 8 * x2 + 5) - 1]
    return [float(np.mean(gi < 0)) for gi in G]


def srsm(seed, folder):
    normal = {"type": "normal", "std": SIGMA}
    data = {
        "name": f"rbdo-yc-{seed}",
        "seed": seed,
        "parameters": {n: {"lower": 0.0, "upper": 10.0, "start": 5.0, "distribution": normal} for n in ("x1", "x2")},
        "evaluator": {"type": "python", "function": "neckopt.examples.reliability:youn_choi"},
        "responses": {r: {"scalar": r} for r in ("cost", "g1", "g2", "g3")},
        "objective": {"terms": [{"type": "response", "response": "cost"}]},
        "constraints": [{"response": r, "lower": 0.0, "probability": P} for r in ("g1", "g2", "g3")],
        "strategy": {"type": "srsm", "iterations": 12, "surface": "quadratic", "reliability_samples": 0},
        "analysis": {"report": False, "plot_files": []},
    }
    path = Path(folder) / f"yc-{seed}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    t = time.perf_counter()
    res = neckopt.run_study(path, output=Path(folder) / f"out-{seed}")
    best = res.summary["best"]
    return (
        [best["parameters"]["x1"], best["parameters"]["x2"]],
        best["objective"],
        res.summary["evaluations"],
        res.summary["rounds"],
        time.perf_counter() - t,
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args(argv)
    rows = []
    d, f, calls, sec = nested_double_loop()
    rows.append(
        {
            "method": "nested double loop (exact functions)",
            "seed": "",
            "x1": d[0],
            "x2": d[1],
            "cost": f,
            "evaluations": calls,
            "rounds": calls,
            "seconds": sec,
            **_probs(d),
        }
    )
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            d, f, n, rounds, sec = srsm(seed, tmp)
            rows.append(
                {
                    "method": "neckopt SRSM + SORA (quadratic)",
                    "seed": seed,
                    "x1": d[0],
                    "x2": d[1],
                    "cost": f,
                    "evaluations": n,
                    "rounds": rounds,
                    "seconds": sec,
                    **_probs(d),
                }
            )
    df = pd.DataFrame(rows)
    pd.set_option("display.width", 200)
    print(df.to_string(index=False, float_format=lambda v: f"{v:.5g}"))
    ref = rows[0]["cost"]
    s = df[df["method"].str.startswith("neckopt")]
    print(
        f"\nneckopt: cost {s['cost'].median():.5g} median "
        f"({100 * (s['cost'].median() / ref - 1):+.3f} % of the double "
        f"loop's {ref:.5g}), {s['evaluations'].median():.0f} evaluations in {s['rounds'].median():.0f} rounds "
        f"against {rows[0]['evaluations']} sequential ones; target P {P:.3g}"
    )
    return 0


def _probs(d):
    return {f"P(G{i} < 0)": p for i, p in enumerate(true_probabilities(d), start=1)}


if __name__ == "__main__":
    raise SystemExit(main())
