"""Fault injection: what neckopt does when things go wrong, counted.

    python benchmarks/faults.py            # about 4 minutes on 2 cores
    python benchmarks/faults.py --quick    # fewer kills and files

1. kill -9 at 20 moments of a study (after 2, 4, ... new evaluations), then ``--resume``: the
   summary equals the uninterrupted study's and no recorded run was evaluated twice;
2. 30 % of the points misbehave (raise, NaN, inf, hang past the timeout, sys.exit, SIGSEGV,
   os._exit) on threads, worker processes and Dask: the study completes and every failed run has a
   reason a person can read;
3. every worker of a Dask cluster killed for good: the study ends with a message within
   ``execution.stall_timeout``;
4. 200 mutated study files through ``neckopt check``: no traceback, no hang.
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from test_reliability import _mutate, take_every_worker  # noqa: E402  (the benchmark counts what the tests assert)

STUDY = ROOT / "studies" / "hartmann3.yaml"


def _study(folder: Path, name: str, **changes) -> Path:
    data = yaml.safe_load(STUDY.read_text())
    data["name"] = name
    data["strategy"].update(surface="linear", iterations=3, asa={"limit_acceptances": 200})
    data["analysis"] = {"report": False}
    for key, value in changes.items():
        data.setdefault(key, {}).update(value)
    p = folder / f"{name}.yaml"
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def _run(study, out, *extra, **kw):
    return subprocess.run([sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out), *extra],
                          capture_output=True, text=True, **kw)


def _lines(log: Path) -> list[str]:
    return log.read_text().splitlines() if log.exists() else []


def kills(tmp: Path, n: int) -> str:
    ref = _study(tmp, "ref", evaluator={"options": {"delay": 0.02}})
    _run(ref, tmp / "ref-out", check=True)
    reference = json.loads((tmp / "ref-out" / "summary.json").read_text())
    equal = repeated = 0
    for k in range(n):
        log = tmp / f"kill{k}.log"
        study = _study(tmp, "ref", evaluator={"options": {"delay": 0.02, "log": str(log)}})
        out = tmp / f"kill{k}"
        p = subprocess.Popen([sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        while p.poll() is None and len(_lines(log)) < 2 * (k + 1):
            time.sleep(0.002)
        p.send_signal(signal.SIGKILL)
        p.wait()
        r = _run(study, out, "--resume")
        summary = json.loads((out / "summary.json").read_text()) if r.returncode == 0 else None
        equal += summary == reference
        lines = _lines(log)
        repeated += len(lines) - len(set(lines)) > 1        # one run in flight at the kill may run again
    return f"{n} kill -9 points: {equal} resumes equal to the uninterrupted study, {repeated} with a recorded run repeated"


def faults(tmp: Path, backend: dict, label: str) -> str:
    study = _study(tmp, f"faults-{label}", evaluator={"options": {"fault_rate": 0.3, "hang_s": 3.0}},
                   execution={"timeout": 1.0, **backend}, strategy={"type": "doe", "design": "lhs", "points": 60})
    t0 = time.perf_counter()
    r = _run(study, tmp / f"faults-{label}", timeout=600)
    took = time.perf_counter() - t0
    runs = [row for row in _csv(tmp / f"faults-{label}" / "runs.csv")]
    failed = [row for row in runs if row["status"] != "ok"]
    reasons = collections.Counter(_kind(row["message"]) for row in failed)
    unreadable = [row["message"] for row in failed if not row["message"] or "status 1792" in row["message"]]
    return (f"{label:10s} exit {r.returncode}, {'no traceback' if 'Traceback' not in r.stderr else 'TRACEBACK'}, "
            f"{len(runs)} runs, {len(failed)} failed ({dict(reasons)}), {len(unreadable)} without a readable reason, "
            f"{took:.0f} s")


def _kind(message: str) -> str:
    for key, kind in (("InjectedFailure", "raise"), ("not finite", "nan/inf"), ("timeout", "hang"),
                      ("sys.exit", "exit"), ("SIGSEGV", "segv"), ("exited with status 7", "os_exit")):
        if key in message:
            return kind
    return message[:40]


def _csv(path):
    import csv
    with open(path) as f:
        yield from csv.DictReader(f)


def dask_lost(tmp: Path) -> str:
    from distributed import LocalCluster
    log = tmp / "dask.log"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        study = _study(tmp, "lost", evaluator={"options": {"delay": 0.3, "log": str(log)}},
                       execution={"backend": "dask", "address": cluster.scheduler_address, "stall_timeout": 10})
        p = subprocess.Popen([sys.executable, "-m", "neckopt", "run", str(study), "--output", str(tmp / "lost")],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        while p.poll() is None and len(_lines(log)) < 3:
            time.sleep(0.01)
        take_every_worker(cluster)
        t0 = time.monotonic()
        _, err = p.communicate(timeout=300)
        took = time.monotonic() - t0
    said = next((line for line in err.splitlines() if "no live worker" in line), "no message")
    return f"every Dask worker killed: exit {p.returncode} {took:.0f} s later (stall_timeout 10 s): {said[:110]}"


def fuzz(n: int) -> str:
    import contextlib
    import io

    from neckopt.cli import main
    sources = [ROOT / "studies" / f for f in ("twin-oscillator.yaml", "hartmann3.yaml", "headneck/twin-apf-3.yaml",
                                             "calculix/beam-design.yaml", "thesis/paper-d-upright.yaml")]
    rng = random.Random(2026)
    codes, tracebacks, slowest = collections.Counter(), 0, 0.0
    for k in range(n):
        src = sources[k % len(sources)]
        p = src.parent / f".fuzz-{os.getpid()}-{k}.yaml"
        p.write_text(_mutate(src.read_text(), rng), errors="surrogateescape")
        err = io.StringIO()
        t0 = time.perf_counter()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                codes[main(["check", str(p)])] += 1
        except BaseException:           # noqa: BLE001 - counted, that is the point
            tracebacks += 1
        finally:
            p.unlink()
        slowest = max(slowest, time.perf_counter() - t0)
        tracebacks += "Traceback" in err.getvalue()
    return f"{n} mutated study files: exit statuses {dict(codes)}, {tracebacks} tracebacks, slowest {slowest:.2f} s"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        print(kills(tmp, 5 if args.quick else 20), flush=True)
        for label, backend in (("threads", {"jobs": 2}), ("processes", {"workers": "processes", "jobs": 2}),
                               ("dask", {"backend": "dask", "jobs": 2})):
            print(faults(tmp, backend, label), flush=True)
        print(dask_lost(tmp), flush=True)
        print(fuzz(50 if args.quick else 200), flush=True)


if __name__ == "__main__":
    main()
