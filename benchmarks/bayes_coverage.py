"""Coverage of the ``bayes`` strategy's credible intervals on the oscillator twin (issue #38): the
twin oscillator (k 1500 /s², c 20 /s, k3 8e5 /(m² s²)) calibrated on its emulator (``mode:
metamodel``) against its own curves plus white noise of 2 % of each curve's largest magnitude,
one noise seed per study (the noise unknown to the study: marginalised; ``correlation: auto``).
For 90 % credible intervals the truth should lie inside in 15–20 of 20 seeds per parameter
(binomial(20, 0.9) puts 98.9 % of its mass there); each interval's width as a fraction of the
range is printed beside it (a posterior as wide as the prior would cover without having learnt).

    python benchmarks/bayes_coverage.py [--seeds 20] [--output results/bench/bayes-coverage]

RK4 steps of 0.5 ms instead of 0.1 ms keep a study cheap (the target comes from the same
integrator, so it is still the model's own curve).  A study whose folder holds a
``posterior_summary.csv`` already is not run again.  Measured: a seed takes 36–64 runs and
20–46 s on an idle 2-core machine (seed 0 took 817 s at load 6–10; most of it the emulator's σ
quadrature, ``probabilistic.posterior.marginal_log_likelihood``); the 20 seeds' figures are in
BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
TWIN = ROOT / "studies" / "twin-oscillator.yaml"
NAMES = ["k", "c", "k3"]
#: the RK4 step of these studies, s (a divisor of the 1 ms output step)
DT = 5e-4
STRATEGY = {
    "type": "bayes",
    "mode": "metamodel",
    "walkers": 32,
    "steps": 300,
    "ess": 300,
    "initial_points": 20,
    "iterations": 12,
    "predictive_runs": 0,
}


def study(folder: Path, seed: int, peak: float = 50.0) -> Path:
    """The twin oscillator as a ``bayes`` study against the truth's curves plus 2 % white noise
    (noise seed ``seed``)."""
    from neckopt.examples.oscillator import TRUTH, integrate

    t, disp, acc = integrate(**TRUTH, dt=DT, peak=peak)
    rng = np.random.default_rng(1000 + seed)
    target = folder / f"target-{seed}.csv"
    pd.DataFrame(
        {
            "time": t,
            "disp": disp + rng.normal(0, 0.02 * np.abs(disp).max(), len(t)),
            "acc": acc + rng.normal(0, 0.02 * np.abs(acc).max(), len(t)),
        }
    ).to_csv(target, index=False)
    data = yaml.safe_load(TWIN.read_text())
    data["name"] = f"bayes-coverage-{seed}"
    data["seed"] = seed
    data["targets"]["truth"]["file"] = str(target.resolve())
    data["evaluator"]["options"] = {"dt": DT, "peak": peak}
    data["ratings"] = []
    data["strategy"] = dict(STRATEGY)
    data["analysis"] = {"report": False, "plot_files": []}
    path = folder / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def main(argv=None):
    from neckopt.api import run_study
    from neckopt.examples.oscillator import TRUTH

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--output", default="results/bench/bayes-coverage")
    args = ap.parse_args(argv)
    folder = Path(args.output)
    folder.mkdir(parents=True, exist_ok=True)
    spec = yaml.safe_load(TWIN.read_text())
    # float(): PyYAML reads 2.0e6 (no sign in the exponent) as a string; the study loader does not
    ranges = np.array([float(spec["parameters"][n]["upper"]) - float(spec["parameters"][n]["lower"]) for n in NAMES])
    truth = np.array([TRUTH[n] for n in NAMES])
    hits, rows = np.zeros(len(NAMES), int), []
    for seed in range(args.seeds):
        out = folder / f"out-{seed}"
        t0 = time.perf_counter()
        if not (out / "posterior_summary.csv").exists():
            res = run_study(study(folder, seed), output=out, resume=(out / "neckopt.db").exists())
            print(f"seed {seed}: {len(res.runs)} runs, {time.perf_counter() - t0:.0f} s; {res.stop_reason}")
        draws = pd.read_csv(out / "posterior.csv")[NAMES].to_numpy()
        lo, hi = np.quantile(draws, [0.05, 0.95], axis=0)
        inside = (lo <= truth) & (truth <= hi)
        hits += inside
        rows.append(
            {
                "seed": seed,
                **{f"{n} inside": bool(i) for n, i in zip(NAMES, inside)},
                **{f"{n} width/range": w for n, w in zip(NAMES, (hi - lo) / ranges)},
            }
        )
    print(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    print(
        f"90 % credible intervals holding the truth in {args.seeds} seeds: "
        + ", ".join(f"{n} {h}" for n, h in zip(NAMES, hits))
    )


if __name__ == "__main__":
    main()
