"""Parallel scaling of the executors on an external command that sleeps 0.5 s per run.

    python benchmarks/parallel_scaling.py [--runs 16] [--seconds 0.5]

A single-stage study of N runs through the command evaluator, run side by side with local 1 job,
local 2 jobs and Dask (LocalCluster, 2 workers).  Speed-up = wall(1 job) / wall(k); overhead per
run = (wall - N·s/k) / N, what each backend adds to a run beyond its own 0.5 s.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import yaml

import neckopt


def study(folder: Path, runs: int, seconds: float) -> Path:
    (folder / "sleep.py").write_text(
        "import sys, time\ntime.sleep(float(sys.argv[1]))\nprint(float(sys.argv[2]) ** 2)\n"
    )
    spec = {
        "name": "sleep",
        "parameters": {"x": {"lower": 0.0, "upper": 1.0}},
        "constants": {"sleep": seconds},
        "evaluator": {
            "type": "command",
            "copy": ["sleep.py"],
            "command": [sys.executable, "sleep.py", "<<sleep>>", "<<x:.17g>>"],
            "extract": {"y": {"reader": "stdout_float"}},
        },
        "responses": {"y": {"scalar": "y"}},
        "objective": {"terms": [{"type": "response", "response": "y"}]},
        "strategy": {"type": "single_stage", "design": "lhs", "points": runs - 1, "surface": "linear"},
    }
    p = folder / "sleep.yaml"
    p.write_text(yaml.safe_dump(spec))
    return p


def _time_map(study_path: Path, backend: str, jobs: int, runs: int, out: Path):
    """Wall time of running ``runs`` designs through an executor, as the strategy does (cluster
    start-up excluded: it is paid once per study)."""
    from neckopt import evaluators, execution
    from neckopt.execution import Job

    st = neckopt.load_study(study_path).with_execution(jobs=jobs, backend=backend)
    ex = execution.create(st.spec.execution, out)
    ev = evaluators.create(st)
    jobs_ = [Job({"x": (i + 0.5) / runs}, out / "runs" / str(i)) for i in range(runs)]
    try:
        if ex.remote:  # start the cluster, warm the workers
            list(ex.run(ev, [Job(j.design, j.run_dir.with_name(j.run_dir.name + "w")) for j in jobs_[:jobs]]))
        t0 = time.perf_counter()
        results = [(i, r) for i, r, _ in ex.run(ev, jobs_)]
        wall = time.perf_counter() - t0
    finally:
        ex.close()
    assert all(r.ok for _, r in results), [r.message for _, r in results if not r.ok][:3]
    return wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=0.5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        s = study(d, args.runs, args.seconds)
        t0 = time.perf_counter()
        import subprocess

        for _ in range(5):
            subprocess.run([sys.executable, "-c", "pass"], check=True)
        startup = (time.perf_counter() - t0) / 5
        print(
            f"command evaluator: a Python script sleeping {args.seconds} s, {args.runs} runs; "
            f"the interpreter's own start-up is {startup * 1e3:.0f} ms of each run"
        )
        base = None
        for label, backend, jobs in (
            ("local, 1 job", "local", 1),
            ("local, 2 jobs", "local", 2),
            ("dask, 2 workers", "dask", 2),
        ):
            wall = _time_map(s, backend, jobs, args.runs, d / f"{backend}{jobs}")
            base = base or wall
            overhead = (wall - args.runs * args.seconds / jobs) / args.runs * jobs
            print(
                f"  {label:16s} wall {wall:6.2f} s   speed-up {base / wall:5.2f}x   "
                f"overhead {overhead * 1e3:6.1f} ms per run (incl. start-up), "
                f"{(overhead - startup) * 1e3:6.1f} ms beyond it"
            )


if __name__ == "__main__":
    main()
