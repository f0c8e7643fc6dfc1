"""SRSM with each iteration's verification run batched with the next design (``verify: batched``,
the default) against the two-round loop (``verify: alone``): rounds of runs, evaluations and the
median best, on the twins and the analytic problems of lsopt-methods.md §7.2, side by side in one run.

    python benchmarks/srsm_rounds.py [--seeds 5] [--only twin-oscillator,headneck-twin-apf-3,booth,...]

Every study runs 10 SRSM iterations through ``neckopt bench`` (no peers), without an end-game,
once per mode and seed; the study files go to results/bench/rounds/ (a study whose folder holds
a finished bench is read, not run again: move the folder away for new figures).  A study that
runs to its iteration limit evaluates the same points in both modes (the next region needs only
where the optimum is), so
its best is the same and only the rounds differ; one that converges earlier completes, batched,
the iteration whose design ran beside the converged verification (one more iteration's runs).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd
import yaml

from neckopt.bench import bench
from neckopt.examples.analytic import KNOWN_MINIMA

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from analytic_suite import PROBLEMS, scalar_objective, study_text, truss_study  # noqa: E402

TWINS = {
    "twin-oscillator": ROOT / "studies" / "twin-oscillator.yaml",
    "headneck-twin-apf-3": ROOT / "studies" / "headneck" / "twin-apf-3.yaml",
}


def study_data(name: str, surface: str) -> dict:
    """The study of ``name`` (a twin or an analytic problem) as a dict, its target files absolute."""
    if name in TWINS:
        src = TWINS[name]
        data = yaml.safe_load(src.read_text())
        for t in data.get("targets", {}).values():
            t["file"] = str((src.parent / t["file"]).resolve())
        return data
    if name == "two_bar_truss":
        return yaml.safe_load(truss_study(surface))
    function, lo, hi = PROBLEMS[name]
    return yaml.safe_load(
        study_text(name, function, lo, hi, surface, KNOWN_MINIMA[function][0], extra=scalar_objective())
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--only", default=",".join([*TWINS, *PROBLEMS, "two_bar_truss"]))
    args = ap.parse_args()
    folder = ROOT / "results" / "bench" / "rounds"
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in args.only.split(","):
        for surface in ["linear"] if name in TWINS else ["linear", "quadratic"]:
            for mode in ("batched", "alone"):
                data = study_data(name, surface)
                data["strategy"].update(verify=mode, iterations=10)
                data["strategy"].pop("end_game", None)  # the 10 iterations alone (the twin ships one)
                data["name"] = f"{name}-{surface}-{mode}"
                data.setdefault("analysis", {})["report"] = False
                path = folder / f"{data['name']}.yaml"
                path.write_text(yaml.safe_dump(data, sort_keys=False))
                out = folder / data["name"]
                print(
                    f"$ neckopt bench {path.relative_to(ROOT)} --seeds {args.seeds} --against '' "
                    f"--output {out.relative_to(ROOT)}",
                    flush=True,
                )
                if (out / "bench.csv").exists():  # done by an earlier (interrupted) call
                    summary = pd.read_csv(out / "bench.csv")
                else:
                    summary = bench(path, seeds=args.seeds, against=[], output=out).summary
                r = summary.iloc[0]
                rows.append(
                    {
                        "study": name,
                        "surface": surface,
                        "verify": mode,
                        "best_median": r["best_median"],
                        "evaluations": r["evaluations"],
                        "rounds": r["rounds"],
                    }
                )
    df = pd.DataFrame(rows)
    wide = df.pivot_table(
        index=["study", "surface"], columns="verify", values=["best_median", "evaluations", "rounds"], sort=False
    )
    wide.columns = [f"{v} {m}" for v, m in wide.columns]
    cols = [f"{v} {m}" for v in ("best_median", "evaluations", "rounds") for m in ("batched", "alone")]
    with pd.option_context("display.width", 250, "display.max_columns", 30, "display.max_rows", 500):
        print(f"\nmedians over {args.seeds} seeds, 10 SRSM iterations:")
        print(wide[cols].to_string(float_format=lambda v: f"{v:.6g}"))
    b, a = wide["best_median batched"], wide["best_median alone"]
    tol = 1e-9 * (1 + a.abs())
    print(
        f"\nbatched best median better on {int((b < a - tol).sum())}, equal on {int(((b - a).abs() <= tol).sum())}, "
        f"worse on {int((b > a + tol).sum())} of {len(wide)}; rounds median "
        f"{wide['rounds batched'].median():g} against {wide['rounds alone'].median():g}"
    )


if __name__ == "__main__":
    main()
