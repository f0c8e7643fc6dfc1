"""Bayesian calibration on the head-neck twin (issue #38): the posterior of KP, KD, TND from the
six 5.8 km/h twin curves of ``studies/headneck/twin-apf-3.yaml`` (truth 1 /rad, 0.08 s/rad, 25 ms;
2 % noise, left unknown and marginalised), sampled twice — ``mode: direct`` (every proposal of
the sampler a simulation) and ``mode: metamodel`` (the emulator refined where the posterior
lives) — and compared: each mean's and sd's difference in units of the direct posterior's sd,
the simulations each needed, their wall time, R-hat and ESS, and the linearised analysis'
identifiability beside the posterior sd as a fraction of each range.

    python benchmarks/bayes_headneck.py [--output results/bench/bayes-headneck] [--only metamodel|direct]

Each study is resumable (``--resume`` is used when its output folder exists): a killed benchmark
continues where it stopped.  Ratings (CORA, ISO/TS 18571) and the report are off: they are not
what is measured.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
TWIN = ROOT / "studies" / "headneck" / "twin-apf-3.yaml"

#: mode -> the strategy's keys (the rest as the bayes defaults)
MODES = {
    # 32 walkers: the simulator's batch kernel runs the 16 of a half-step together
    "direct": {"mode": "direct", "walkers": 32, "steps": 500, "iterations": 20, "predictive_runs": 0},
    "metamodel": {"mode": "metamodel", "walkers": 32, "iterations": 15, "predictive_runs": 0},
}


def study(mode: str, folder: Path) -> Path:
    data = yaml.safe_load(TWIN.read_text())
    for t in data["targets"].values():
        t["file"] = str((TWIN.parent / t["file"]).resolve())
    data["name"] = f"bayes-headneck-{mode}"
    data["ratings"] = []
    data["strategy"] = {"type": "bayes", **MODES[mode]}
    data["analysis"] = {"report": False}
    path = folder / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def run(mode: str, folder: Path) -> dict:
    from neckopt.api import run_study

    folder.mkdir(parents=True, exist_ok=True)
    out = folder / mode
    t0 = time.perf_counter()
    res = run_study(study(mode, folder), output=out, resume=(out / "neckopt.db").exists())
    wall = time.perf_counter() - t0
    return {
        "mode": mode,
        "runs": len(res.runs),
        "new_runs": res.new_runs,
        "wall_s": wall,
        "stop": res.stop_reason,
        "out": out,
    }


def table(mode: str, out: Path) -> pd.DataFrame:
    s = pd.read_csv(out / "posterior_summary.csv").set_index("parameter")
    s["mode"] = mode
    return s


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--output", default="results/bench/bayes-headneck")
    ap.add_argument("--only", choices=list(MODES))
    args = ap.parse_args(argv)
    folder = Path(args.output)
    done = {m: run(m, folder) for m in MODES if args.only in (None, m)}
    for d in done.values():
        print(f"{d['mode']}: {d['runs']} simulations ({d['new_runs']} new), {d['wall_s']:.0f} s wall; {d['stop']}")
    outs = {m: folder / m for m in MODES if (folder / m / "posterior_summary.csv").exists()}
    spec = yaml.safe_load(TWIN.read_text())
    ranges = {n: p["upper"] - p["lower"] for n, p in spec["parameters"].items()}
    truth = spec["benchmark"]["truth"]
    for m, out in outs.items():
        s = table(m, out)
        print(f"\n{m}: posterior (R-hat, bulk/tail ESS per parameter; truth {truth})")
        for n in ranges:
            r = s.loc[n]
            print(
                f"  {n:4s} mean {r['mean']:.5g} sd {r['sd']:.4g} ({r['sd'] / ranges[n]:.1%} of the range) "
                f"95 % [{r['q2.5']:.4g}, {r['q97.5']:.4g}]  R-hat {r['rhat']:.3f}  "
                f"ESS {r['ess_bulk']:.0f}/{r['ess_tail']:.0f}"
            )
        ident = out / "identifiability.csv"
        if ident.exists():
            t = pd.read_csv(ident).set_index("parameter")
            print(
                "  linearised 95 % interval width / range: "
                + ", ".join(
                    f"{n} {t.at[n, 'interval_width_of_range']:.3g} "
                    f"({'determined' if t.at[n, 'determined'] else 'not determined'})"
                    for n in ranges
                )
            )
    if set(outs) == set(MODES):
        d, e = table("direct", outs["direct"]), table("metamodel", outs["metamodel"])
        runs = {m: len(pd.read_csv(outs[m] / "runs.csv")) for m in MODES}
        print(
            f"\nmetamodel against direct ({runs['direct']} / {runs['metamodel']} = "
            f"{runs['direct'] / runs['metamodel']:.0f}x fewer simulations):"
        )
        for n in ranges:
            sd = d.at[n, "sd"]
            mc = np.sqrt(1 / d.at[n, "ess_bulk"] + 1 / e.at[n, "ess_bulk"])
            print(
                f"  {n:4s} |Δ mean| {abs(e.at[n, 'mean'] - d.at[n, 'mean']) / sd:.3f} sd, "
                f"|Δ sd| {abs(e.at[n, 'sd'] - sd) / sd:.3f} sd  "
                f"(Monte Carlo error of the mean difference {mc:.3f} sd)"
            )


if __name__ == "__main__":
    main()
