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
4. 200 mutated study files through ``neckopt check``: no traceback, no hang;
5. the edges of the study language: hostile expressions (random ones and known traps: NaN, inf,
   1/0, 10**400, 600 chained terms, text times 3, a composite undefined on the metamodel) as
   dependent variables, composites, objectives and constraints; every pair of names that clash;
   sizes beyond memory (a billion integer levels, 10⁸ samples, a 3·10¹² point design).  Each
   through ``check``, and through ``run`` (a subprocess, 300 s limit) when check accepts it: exit
   statuses counted, and no traceback, no hang, no run handed a value that is not finite.
"""

from __future__ import annotations

import argparse
import collections
import itertools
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
    return subprocess.run(
        [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out), *extra],
        capture_output=True,
        text=True,
        **kw,
    )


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
        p = subprocess.Popen(
            [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        while p.poll() is None and len(_lines(log)) < 2 * (k + 1):
            time.sleep(0.002)
        p.send_signal(signal.SIGKILL)
        p.wait()
        r = _run(study, out, "--resume")
        summary = json.loads((out / "summary.json").read_text()) if r.returncode == 0 else None
        equal += summary == reference
        lines = _lines(log)
        repeated += len(lines) - len(set(lines)) > 1  # one run in flight at the kill may run again
    return (
        f"{n} kill -9 points: {equal} resumes equal to the uninterrupted study, {repeated} with a recorded run repeated"
    )


def faults(tmp: Path, backend: dict, label: str) -> str:
    study = _study(
        tmp,
        f"faults-{label}",
        evaluator={"options": {"fault_rate": 0.3, "hang_s": 3.0}},
        execution={"timeout": 1.0, **backend},
        strategy={"type": "doe", "design": "lhs", "points": 60},
    )
    t0 = time.perf_counter()
    r = _run(study, tmp / f"faults-{label}", timeout=600)
    took = time.perf_counter() - t0
    runs = [row for row in _csv(tmp / f"faults-{label}" / "runs.csv")]
    failed = [row for row in runs if row["status"] != "ok"]
    reasons = collections.Counter(_kind(row["message"]) for row in failed)
    unreadable = [row["message"] for row in failed if not row["message"] or "status 1792" in row["message"]]
    return (
        f"{label:10s} exit {r.returncode}, {'no traceback' if 'Traceback' not in r.stderr else 'TRACEBACK'}, "
        f"{len(runs)} runs, {len(failed)} failed ({dict(reasons)}), {len(unreadable)} without a readable reason, "
        f"{took:.0f} s"
    )


def _kind(message: str) -> str:
    for key, kind in (
        ("InjectedFailure", "raise"),
        ("not finite", "nan/inf"),
        ("timeout", "hang"),
        ("sys.exit", "exit"),
        ("SIGSEGV", "segv"),
        ("exited with status 7", "os_exit"),
    ):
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
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        study = _study(
            tmp,
            "lost",
            evaluator={"options": {"delay": 0.3, "log": str(log)}},
            execution={"backend": "dask", "address": cluster.scheduler_address, "stall_timeout": 10},
        )
        p = subprocess.Popen(
            [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(tmp / "lost")],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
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

    sources = [
        ROOT / "studies" / f
        for f in (
            "twin-oscillator.yaml",
            "hartmann3.yaml",
            "headneck/twin-apf-3.yaml",
            "calculix/beam-design.yaml",
            "thesis/paper-d-upright.yaml",
        )
    ]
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
        except BaseException:  # noqa: BLE001 - counted, that is the point
            tracebacks += 1
        finally:
            p.unlink()
        slowest = max(slowest, time.perf_counter() - t0)
        tracebacks += "Traceback" in err.getvalue()
    return f"{n} mutated study files: exit statuses {dict(codes)}, {tracebacks} tracebacks, slowest {slowest:.2f} s"


# ------------------------------------------------------------------ the edges of the language
_TRAPS = [
    "sqrt(x1 - 2)",
    "exp(1000 * x1)",
    "1 / (x1 - x1)",
    "log(x1 - x1)",
    "(x1 - 1) ** 0.5",
    "f / (x1 - 0.5)",
    " + ".join(["f"] * 600),
    "-" * 600 + "f",
    "-" * 5000 + "f",
    "f + (2 << 10000)",
    "10 ** 400",
    "f + 10 ** 400",
    "f + label * 3",
    "f + 0 * (4000000 ** 100000 % 7)",
    "1e308 * (f + 10)",
    "f if x1 else 1",
    "x1.__class__",
    "__import__('os')",
    "f[0]",
    "'text'",
    "max()",
    "at(f, 1)",
    "f ** f ** f ** f",
    "x1 + 1e400",
    "f % 0",
    "x1 // (x1 - x1)",
    "(" * 300 + "f" + ")" * 300,
    "f + " + "9" * 5000,
    "f @ f",
    "not f",
    "f < x1 < 2",
    "sqrt(f) + log(x1)",
    "f ** -2",
    "max(f, x1) / min(f, x1)",
]
_ATOMS = ["x1", "x2", "f", "d", "0", "1", "-1", "0.5", "1e308", "1e-308", "4000000", "100000", "2", "label", "c"]
_OPS = ["+", "-", "*", "/", "**", "%", "//", "<<", "<", "and", "if"]
_FUNCTIONS = ["sqrt", "exp", "log", "abs", "max", "min", "atan2", "integral", "at", "tan"]


def _random_expression(rng: random.Random, depth: int = 0) -> str:
    if depth > 4 or rng.random() < 0.3:
        return rng.choice(_ATOMS)
    kind = rng.random()
    if kind < 0.5:
        op = rng.choice(_OPS)
        a, b = _random_expression(rng, depth + 1), _random_expression(rng, depth + 1)
        return f"({a} if {b} else {_random_expression(rng, depth + 1)})" if op == "if" else f"({a} {op} {b})"
    if kind < 0.6:
        return f"-{_random_expression(rng, depth + 1)}"
    fn = rng.choice(_FUNCTIONS)
    args = ", ".join(_random_expression(rng, depth + 1) for _ in range(rng.choice((1, 1, 2))))
    return f"{fn}({args})"


def _box(**extra) -> dict:
    """Parameters x1, x2, x3 on 0..1 with ``extra`` keys each."""
    return {n: {"lower": 0.0, "upper": 1.0, **extra} for n in ("x1", "x2", "x3")}


def _edge_study(folder: Path, k: int, **changes) -> Path:
    data = {
        "name": f"edge{k}",
        "seed": 1,
        "parameters": _box(),
        "constants": {"label": "abc"},
        "evaluator": {"type": "python", "function": "neckopt.examples.analytic:hartmann3"},
        "responses": {"f": {"scalar": "f"}},
        "objective": {"terms": [{"type": "response", "response": "f"}]},
        "strategy": {"type": "doe", "design": "lhs", "points": 4},
        "analysis": {"report": False},
    }
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key].update(value)
        else:
            data[key] = value
    p = folder / f"edge{k}.yaml"
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def _edge_cases(rng: random.Random, n_random: int) -> list:
    """``(what, changes, run it when check accepts it)``."""
    srsm = {"strategy": {"type": "srsm", "iterations": 2, "surface": "linear", "asa": {"limit_acceptances": 100}}}
    on_c = {"objective": {"terms": [{"type": "response", "response": "c"}]}}
    cases = []
    for text in _TRAPS + [_random_expression(rng) for _ in range(n_random)]:
        site = rng.randrange(4)
        if site == 0:
            cases.append(("dependent", {"dependent": {"d": text}}, True))
        elif site == 1:
            cases.append(("composite", {"composites": {"c": text}}, True))
        elif site == 2:
            cases.append(("objective on the metamodel", {"composites": {"c": text}, **srsm, **on_c}, True))
        else:
            below = {"constraints": [{"response": "c", "upper": 0.0}]}
            cases.append(("constraint on the metamodel", {"composites": {"c": text}, **srsm, **below}, True))
    places = {
        "parameter": lambda n: {"parameters": {n: {"lower": 0.0, "upper": 1.0}}},
        "constant": lambda n: {"constants": {n: 1.0}},
        "dependent": lambda n: {"dependent": {n: "2 * x1"}},
        "response": lambda n: {"responses": {n: {"scalar": "f"}}},
        "composite": lambda n: {"composites": {n: "2 * f"}},
        "term": lambda n: {"objective": {"terms": [{"type": "response", "response": "f", "name": n}]}},
    }
    for a, b in itertools.combinations(places, 2):
        changes = places[a]("x9")
        for key, value in places[b]("x9").items():
            changes[key] = {**changes.get(key, {}), **value} if key != "objective" else value
        cases.append((f"a {a} and a {b} of one name", changes, False))
    for column in ("status", "objective", "message"):
        cases.append((f"a response named {column}", {"responses": {column: {"scalar": "f"}}}, False))
    scatter = _box(distribution={"type": "normal", "std": 0.1})
    lognormal = {"lower": -1.0, "upper": 1.0, "distribution": {"type": "lognormal", "std": 0.1}}
    wide = {
        "parameters": {f"p{i}": {"lower": 0.0, "upper": 1.0} for i in range(12)},
        "strategy": {"type": "srsm", "design": "full_factorial", "full_factorial": {"levels": 11}},
    }
    cases += [
        (
            "an integer parameter of 10⁹ levels",
            {"parameters": {"n": {"lower": 0, "upper": 10**9, "type": "integer"}}},
            False,
        ),
        (
            "an integer parameter of 10⁶ levels",
            {
                "parameters": {"n": {"lower": 0, "upper": 10**6 - 1, "type": "integer"}},
                "strategy": {"type": "doe", "design": "d_optimal", "points": 6},
            },
            True,
        ),
        (
            "10⁸ samples on the metamodel",
            {"parameters": scatter, "strategy": {"type": "monte_carlo", "samples": 10**8}},
            False,
        ),
        (
            "10⁸ importance samples",
            {"parameters": scatter, "strategy": {"type": "monte_carlo", "importance_samples": 10**8}},
            False,
        ),
        (
            "10⁸ samples through the evaluator",
            {"parameters": scatter, "strategy": {"type": "monte_carlo", "mode": "direct", "samples": 10**8}},
            False,
        ),
        ("a full factorial of 11¹² points", wide, False),
        (
            "a lognormal on -1..1",
            {"parameters": {**scatter, "x1": lognormal}, "strategy": {"type": "monte_carlo", "samples": 100}},
            True,
        ),
        ("a unit of bad mathtext", {"parameters": {"x1": {"lower": 0.0, "upper": 1.0, "unit": "$\\frac{1}{$"}}}, True),
    ]
    return cases


def edges(tmp: Path, n_random: int) -> str:
    import contextlib
    import io

    from neckopt.cli import main

    rng = random.Random(36)
    checked, ran = collections.Counter(), collections.Counter()
    tracebacks, hangs, not_finite, slowest_check = [], [], [], 0.0
    cases = _edge_cases(rng, n_random)
    for k, (what, changes, run) in enumerate(cases):
        p = _edge_study(tmp, k, **changes)
        err = io.StringIO()
        t0 = time.perf_counter()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                rc = main(["check", str(p)])
        except BaseException as exc:  # noqa: BLE001 - counted, that is the point
            rc = f"raised {type(exc).__name__}"
        slowest_check = max(slowest_check, time.perf_counter() - t0)
        checked[rc] += 1
        if "Traceback" in err.getvalue() or isinstance(rc, str):
            tracebacks.append(f"check: {what}")
        if rc != 0 or not run:
            continue
        out = tmp / f"edge{k}-out"
        try:
            r = _run(p, out, timeout=300)
        except subprocess.TimeoutExpired:
            hangs.append(f"{what}: {changes}")
            continue
        ran[r.returncode] += 1
        if "Traceback" in r.stderr:
            tracebacks.append(f"run: {what}: {changes}")
        for row in _csv(out / "runs.csv") if (out / "runs.csv").exists() else []:
            if row["status"] == "ok" and any(v in ("nan", "inf", "-inf") for v in row.values()):
                not_finite.append(f"run {row['run']} of {what}")
    listed = "".join(f"\n  traceback: {t}" for t in tracebacks[:5])
    listed += "".join(f"\n  hang: {h}" for h in hangs[:5])
    listed += "".join(f"\n  not finite: {t}" for t in not_finite[:5])
    return (
        f"{len(cases)} edge cases ({len(_TRAPS)} known expression traps, {n_random} random expressions, "
        f"name clashes, sizes): check exit statuses {dict(checked)} (slowest {slowest_check:.2f} s); "
        f"{sum(ran.values())} run: exit statuses {dict(ran)}; {len(tracebacks)} tracebacks, "
        f"{len(hangs)} hangs, {len(not_finite)} successful runs with a value that is not finite" + listed
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", choices=["edges"], help="run only this part")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        if args.only == "edges":
            print(edges(tmp, 10 if args.quick else 40), flush=True)
            return
        print(kills(tmp, 5 if args.quick else 20), flush=True)
        for label, backend in (
            ("threads", {"jobs": 2}),
            ("processes", {"workers": "processes", "jobs": 2}),
            ("dask", {"backend": "dask", "jobs": 2}),
        ):
            print(faults(tmp, backend, label), flush=True)
        print(dask_lost(tmp), flush=True)
        print(fuzz(50 if args.quick else 200), flush=True)
        print(edges(tmp, 10 if args.quick else 40), flush=True)


if __name__ == "__main__":
    main()
