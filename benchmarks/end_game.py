"""SRSM's end-game (issue #21 item 2) on the head-neck twins: the shipped studies
(studies/headneck/twin-apf-3.yaml and twin-apf-6.yaml, ``end_game: {iterations: 10}``) against
the same studies without it (``end_game: {iterations: 0}``, the SRSM of LS-OPT), and with the
global phase the shipped twin6 adds (``global_iterations: 2``), 10 seeds each.
Per study and variant: on how many seeds the best objective is at or below the objective at the
truth (the noise floor of the target), the median objective, evaluations and rounds; and, from
each seed's final analysis (``identifiability.csv``), the worst error of a parameter the data
determine (interval under 10 % of its range) and how many determined parameters are more than
5 % of their range from the truth.

    python benchmarks/end_game.py [--seeds 10] [--only twin3,twin6] [--variants without,end-game,global+end-game]
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import pandas as pd

from neckopt.api import rebuild_report, study_as_run
from neckopt.bench import bench
from neckopt.fileio import write_atomic
from neckopt.study import load_study

ROOT = Path(__file__).resolve().parent.parent
STUDIES = {"twin3": "studies/headneck/twin-apf-3.yaml", "twin6": "studies/headneck/twin-apf-6.yaml"}


def _identified(study, folder, seed):
    """The seed's final identifiability table (its report rebuilt on its store)."""
    write_atomic(folder / "study.yaml", study_as_run(study.with_spec(seed=seed)))
    rebuild_report(folder)
    return pd.read_csv(folder / "identifiability.csv")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--only", default=",".join(STUDIES))
    ap.add_argument("--variants", default="", help="comma-separated: without, end-game, global+end-game (default all)")
    args = ap.parse_args()
    rows = []
    for key in args.only.split(","):
        shipped = load_study(ROOT / STUDIES[key])
        spec = shipped.spec
        truth = spec.benchmark.truth
        width = {n: spec.parameters[n].upper - spec.parameters[n].lower for n in truth}
        E, G = spec.strategy.end_game.iterations, spec.strategy.global_iterations
        variants = [("without", 0, 0), ("end-game", E, 0)] + ([("global+end-game", E, G)] if G else [])
        for label, e, g in variants:
            if args.variants and label not in args.variants.split(","):
                continue
            st = spec.strategy.model_copy(
                update={"global_iterations": g, "end_game": spec.strategy.end_game.model_copy(update={"iterations": e})}
            )
            study = shipped.with_spec(strategy=st)
            src = ROOT / "results" / "bench" / "end_game" / f"{key}-{label}.yaml"
            src.parent.mkdir(parents=True, exist_ok=True)
            write_atomic(src, study_as_run(study))
            out = src.with_suffix("")
            shutil.rmtree(out, ignore_errors=True)
            print(
                f"$ neckopt bench {src.relative_to(ROOT)} --seeds {args.seeds} --against , "
                f"--output {out.relative_to(ROOT)}",
                flush=True,
            )
            res = bench(src, seeds=args.seeds, against=(), output=out)
            for _, r in res.runs.iterrows():
                ident = _identified(study, out / "neckopt" / f"seed-{int(r['seed'])}", spec.seed + int(r["seed"]))
                err = {p: abs(r[p] - truth[p]) / width[p] for p in truth}
                det = ident[ident["determined"]]["parameter"].tolist()
                rows.append(
                    {
                        "study": key,
                        "variant": label,
                        "seed": r["seed"],
                        "best": r["best"],
                        "at_or_below_truth": r["best"] <= res.reference,
                        "evaluations": r["evaluations"],
                        "rounds": r["rounds"],
                        "determined": len(det),
                        "worst_determined_error": max((err[p] for p in det), default=float("nan")),
                        "determined_over_5pct": sum(err[p] > 0.05 for p in det),
                    }
                )
            print(f"{key}: objective at the truth {res.reference:.6g}", flush=True)
    df = pd.DataFrame(rows)
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(df.to_string(index=False, float_format=lambda v: f"{v:.6g}"))
        g = df.groupby(["study", "variant"], sort=False)
        summary = pd.DataFrame(
            {
                "seeds at/below truth": g["at_or_below_truth"].sum().astype(int).astype(str) + f" of {args.seeds}",
                "best median": g["best"].median(),
                "best max": g["best"].max(),
                "evaluations median": g["evaluations"].median(),
                "rounds median": g["rounds"].median(),
                "determined parameters (median)": g["determined"].median(),
                "worst determined error (max)": g["worst_determined_error"].max(),
                "determined > 5 % off (seeds)": g["determined_over_5pct"].apply(lambda s: int((s > 0).sum())),
            }
        )
        print("\n" + summary.to_string(float_format=lambda v: f"{v:.6g}"))


if __name__ == "__main__":
    main()
