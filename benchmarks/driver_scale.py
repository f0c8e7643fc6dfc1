"""The driver at scale: thousands of runs of a sleeping evaluator through ``neckopt.run_study``.

    python benchmarks/driver_scale.py              # 10 000 runs of 0.1 s: about 5 minutes of CPU
    python benchmarks/driver_scale.py --quick      # 500 runs of 0.02 s: about a minute

A ``doe`` study (an LHS design of N points over 3 variables: one round of N runs) whose Python
evaluator (``sleeper:sleep``, written beside the study) sleeps a fixed time and returns a
scalar, run with the local thread executor and with Dask (a LocalCluster of 4 worker processes
with jobs/4 threads each, its address given to the study), at 64 and 256 concurrent runs
(``execution.jobs``; the cluster's threads for Dask).  Each study runs in a fresh process,
without the HTML report.  Per study:

- wall of ``run_study``, and of it the time to the first result (study, design, store) and
  after the last (final analysis, views); ideal = ceil(N / jobs) waves of the sleep;
- Dask alone: the same N sleeps through the same cluster in one graph, without neckopt;
- overhead per run = (wall - ideal) / N: all the driver adds, its fixed costs included;
- driver CPU per run: the driver process's CPU time / N;
- store: ``neckopt.db`` bytes, and the time spent in its write transactions (their number);
- peak RSS of the driver process (``wait4``'s rusage of that process alone);
- ``neckopt run --resume`` on the finished store, as a user types it (interpreter start-up
  included): every run found, none run again (the store's finish times are unchanged).

``neckopt report`` is timed once, on the first store (every store holds the same runs).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

DASK_PROCESSES = 4  # worker processes of the benchmark's LocalCluster; jobs/4 threads each
SLEEPER = '''"""The benchmark's evaluator: sleeps, returns the sum of the parameters."""
import time


def sleep(params, seconds):
    time.sleep(seconds)
    return {"scalars": {"f": float(sum(params.values()))}}
'''


def study_file(folder: Path, runs: int, jobs: int, sleep: float, address: str | None) -> Path:
    """A DOE of ``runs`` points whose evaluator sleeps ``sleep`` s; Dask at ``address`` if given."""
    (folder / "sleeper.py").write_text(SLEEPER)
    execution = {"jobs": jobs}
    if address:
        execution.update(backend="dask", address=address)
    spec = {
        "name": "driver-scale",
        "seed": 1,
        "parameters": {f"x{i}": {"lower": -1.0, "upper": 1.0} for i in (1, 2, 3)},
        "evaluator": {"type": "python", "function": "sleeper:sleep", "options": {"seconds": sleep}},
        "responses": {"f": {"scalar": "f"}},
        "objective": {"terms": [{"type": "response", "response": "f"}]},
        "strategy": {"type": "doe", "design": "lhs", "points": runs, "surface": "linear"},
        "execution": execution,
        "analysis": {"report": False},
    }
    path = folder / "study.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def child(study: str, output: str):
    """In a fresh process: run the study, print wall, CPU, store write time and runs as JSON."""
    import neckopt
    from neckopt.store import Store

    spent = [0.0, 0]
    original = Store._write

    @contextlib.contextmanager
    def timed(self):
        t0 = time.perf_counter()
        try:
            with original(self):
                yield
        finally:
            spent[0] += time.perf_counter() - t0
            spent[1] += 1

    Store._write = timed
    finished = []  # perf_counter of each run's result reaching the driver

    def progress(event):
        if event.get("event") == "run":
            finished.append(time.perf_counter())

    cpu0, t0 = time.process_time(), time.perf_counter()
    res = neckopt.run_study(study, output=output, progress=progress)
    end, cpu = time.perf_counter(), time.process_time() - cpu0
    print(
        json.dumps(
            {
                "wall": end - t0,
                "cpu": cpu,
                "write": spent[0],
                "transactions": spent[1],
                "before": finished[0] - t0,
                "after": end - finished[-1],
                "runs": len(res.runs),
                "ok": int((res.runs["status"] == "ok").sum()),
            }
        )
    )


def measured(cmd, folder: Path) -> tuple[float, float, int, str]:
    """``(wall s, CPU s, peak RSS bytes, stdout)`` of a command, the rusage of its process alone
    (``os.wait4``)."""
    with open(folder / "stdout", "w+") as out, open(folder / "stderr", "w+") as err:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=err)
        _, status, usage = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0), err.seek(0)
        if p.returncode != 0:
            raise SystemExit(f"{' '.join(map(str, cmd))} failed ({p.returncode}):\n{err.read()[-3000:]}")
        return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss * 1024, out.read()  # ru_maxrss: kB


def finish_times(db: Path) -> tuple:
    with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as con:
        return con.execute("SELECT COUNT(*), MAX(finished), SUM(attempts) FROM runs").fetchone()


def one(tmp: Path, label: str, runs: int, jobs: int, sleep: float, address: str | None) -> dict:
    """Run the study in a fresh driver process, then ``--resume`` it; the row of the table."""
    folder = tmp / label
    folder.mkdir()
    study = study_file(folder, runs, jobs, sleep, address)
    out = folder / "out"
    _, _, rss, text = measured([sys.executable, __file__, "--child", str(study), str(out)], folder)
    got = json.loads(text.strip().splitlines()[-1])
    if got["runs"] != runs or got["ok"] != runs:
        raise SystemExit(f"{label}: {got['ok']} of {got['runs']} runs ok, {runs} asked")
    db = out / "neckopt.db"
    before = finish_times(db)
    resume = measured([sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out), "--resume"], folder)
    if finish_times(db) != before:
        raise SystemExit(f"{label}: --resume ran again runs it had: {before} -> {finish_times(db)}")
    ideal = math.ceil(runs / jobs) * sleep
    return {
        "label": label,
        "jobs": jobs,
        "runs": got["runs"],
        "wall": got["wall"],
        "ideal": ideal,
        "before": got["before"],
        "after": got["after"],
        "overhead": (got["wall"] - ideal) / runs,
        "cpu": got["cpu"] / runs,
        "db": db.stat().st_size,
        "write": got["write"],
        "transactions": got["transactions"],
        "rss": rss,
        "resume": resume[0],
        "resume_cpu": resume[1],
        "resume_rss": resume[2],
        "out": out,
    }


def dask_alone(address: str, runs: int, sleep: float) -> float:
    """Wall s of ``runs`` bare sleeps through the cluster in one graph: Dask's own share."""
    from distributed import Client, wait

    with Client(address) as client:
        t0 = time.perf_counter()
        futures = client.map(time.sleep, [sleep] * runs, pure=False)
        wait(futures)
        wall = time.perf_counter() - t0
        client.cancel(futures)
    return wall


def table(rows, runs: int, sleep: float) -> str:
    head = [
        f"{runs} runs sleeping {sleep:g} s (doe, 3 variables), one fresh driver process per row",
        (
            "| backend | jobs | wall s | to the first result, after the last s | ideal s | Dask alone s "
            "| overhead ms/run | driver CPU ms/run | store MB | store writes s | peak RSS MB "
            "| --resume s (CPU s, RSS MB) |"
        ),
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    alone = ["-" if r.get("alone") is None else f"{r['alone']:.1f}" for r in rows]
    lines = [
        f"| {r['label'].rsplit('-', 1)[0]} | {r['jobs']} | {r['wall']:.1f} | {r['before']:.1f}, "
        f"{r['after']:.1f} | {r['ideal']:.1f} | {a} | "
        f"{r['overhead'] * 1e3:.2f} | {r['cpu'] * 1e3:.2f} | {r['db'] / 1e6:.1f} | "
        f"{r['write']:.1f} ({r['transactions']} transactions) | {r['rss'] / 2**20:.0f} | "
        f"{r['resume']:.1f} ({r['resume_cpu']:.1f}, {r['resume_rss'] / 2**20:.0f}) |"
        for r, a in zip(rows, alone)
    ]
    return "\n".join(head + lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, help="runs per study (default 10000; --quick 500)")
    ap.add_argument("--sleep", type=float, help="seconds each run sleeps (default 0.1; --quick 0.02)")
    ap.add_argument("--jobs", default="64,256", help="concurrent runs, comma-separated (default 64,256)")
    ap.add_argument("--backends", default="threads,dask", help="threads, dask or both (default both)")
    ap.add_argument("--quick", action="store_true", help="500 runs of 0.02 s: about a minute")
    ap.add_argument("--no-report", action="store_true", help="leave out the timing of neckopt report")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return child(*args.child)
    runs = args.runs or (500 if args.quick else 10_000)
    sleep = args.sleep if args.sleep is not None else (0.02 if args.quick else 0.1)
    jobs = [int(j) for j in args.jobs.split(",")]
    rows, load = [], os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="neckopt-driver-scale-") as tmp:
        tmp = Path(tmp)
        for backend in args.backends.split(","):
            for j in jobs:
                if backend == "threads":
                    rows.append(one(tmp, f"threads-{j}", runs, j, sleep, None))
                else:
                    from distributed import LocalCluster

                    threads = max(1, j // DASK_PROCESSES)
                    with LocalCluster(
                        n_workers=DASK_PROCESSES,
                        threads_per_worker=threads,
                        processes=True,
                        host="127.0.0.1",
                        dashboard_address=None,
                        silence_logs=40,
                    ) as cluster:
                        alone = dask_alone(cluster.scheduler_address, runs, sleep)
                        rows.append(
                            {**one(tmp, f"dask-{j}", runs, j, sleep, cluster.scheduler_address), "alone": alone}
                        )
                print(f"  {rows[-1]['label']}: {rows[-1]['wall']:.1f} s", file=sys.stderr, flush=True)
        print(table(rows, runs, sleep))
        print(f"load average (1 min) {load:.1f} before, {os.getloadavg()[0]:.1f} after; {os.cpu_count()} CPUs")
        if not args.no_report:
            first = rows[0]
            wall, cpu, rss, _ = measured([sys.executable, "-m", "neckopt", "report", str(first["out"])], tmp)
            print(
                f"neckopt report on the {runs}-run store of {first['label']}: {wall:.1f} s "
                f"(CPU {cpu:.1f} s), peak RSS {rss / 2**20:.0f} MB"
            )
    return rows


if __name__ == "__main__":
    main()
