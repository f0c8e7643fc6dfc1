"""Several objectives: neckopt's metamodel MOO (strategy moo, RBF surfaces, NSGA-II on them)
against optuna's NSGA-II and MOTPE, pymoo's NSGA-II on the true functions and random search, at
the same number of evaluations, through ``neckopt bench``.

    python benchmarks/moo_peers.py                  # 5 seeds, 110 evaluations: about 15 minutes on 2 cores
    python benchmarks/moo_peers.py --seeds 2 --only zdt1

Problems: ZDT1, ZDT2, ZDT3 in 6 variables (the standard 30 is beyond 110 evaluations of any
method here) and DTLZ2 with 3 objectives in 6 variables, reference points (1.1, 1.1) and (1.1,
1.1, 1.1); and the head-neck twin with retraction error against rotation error
(studies/headneck/moo-twin.yaml, reference (0.1, 0.15)).  Each method gets 110 evaluations;
the peers in rounds of 10 (11 rounds), neckopt in its own: 10 space-filling points, then 5
iterations of 10 space-filling and 10 front points (6 rounds).  Printed: the median hypervolume
of each method's feasible front over the seeds (higher is better) and its rounds.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = {"zdt1": 2, "zdt2": 2, "zdt3": 2, "dtlz2": 3}


def analytic_study(folder: Path, name: str, n_obj: int, n_var: int = 6) -> Path:
    spec = {"name": f"bench-{name}", "seed": 1,
            "parameters": {f"x{i}": {"lower": 0.0, "upper": 1.0} for i in range(1, n_var + 1)},
            "evaluator": {"type": "python", "function": f"neckopt.examples.moo:{name}"},
            "responses": {f"f{i}": {"scalar": f"f{i}"} for i in range(1, n_obj + 1)},
            "objectives": [{"name": f"obj{i}", "terms": [{"type": "response", "response": f"f{i}"}]}
                           for i in range(1, n_obj + 1)],
            "strategy": {"type": "moo", "iterations": 6, "points": 10, "surface": "rbf",
                         "reference_point": [1.1] * n_obj},
            "analysis": {"report": False}}
    p = folder / f"{name}.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    return p


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--budget", type=int, default=110)
    ap.add_argument("--only", nargs="*", help="problems: zdt1 zdt2 zdt3 dtlz2 headneck")
    args = ap.parse_args(argv)
    from neckopt.bench import bench
    names = args.only or [*PROBLEMS, "headneck"]
    rows = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for name in names:
            study = ROOT / "studies" / "headneck" / "moo-twin.yaml" if name == "headneck" else \
                analytic_study(tmp, name, PROBLEMS[name])
            res = bench(study, budget=args.budget, seeds=args.seeds, batch=10, output=tmp / f"{name}-bench",
                        progress=lambda msg: print(msg, file=sys.stderr, flush=True))
            for _, r in res.summary.iterrows():
                rows.append((name, r["method"], r["best_median"], r["best_q1"], r["best_q3"], r["evaluations"],
                             r["rounds"], r["wall_s"]))
            print(f"{name}: done", file=sys.stderr, flush=True)
    print(f"{args.seeds} seeds, {args.budget} evaluations; hypervolume median [quartiles], higher is better")
    print(f"{'problem':9s} {'method':13s} {'hypervolume':>12s} {'q1':>8s} {'q3':>8s} "
          f"{'evals':>6s} {'rounds':>6s} {'wall s':>7s}")
    for name, method, med, q1, q3, ev, rounds, wall in rows:
        print(f"{name:9s} {method:13s} {med:12.4f} {q1:8.4f} {q3:8.4f} {ev:6.0f} {rounds:6.0f} {wall:7.1f}")


if __name__ == "__main__":
    main()
