import os
import sys
from pathlib import Path

# One BLAS thread in each test process and the processes it starts: the suite runs one worker
# more than the cores, and OpenBLAS's threads, which spin while they wait, then compete with the
# other workers: a 60-point Kriging fit took 4.3-4.9 s of CPU with two threads, 1.6 s with one;
# the fast tier, alternated on an idle 2-core machine, 39.8 and 43.9 s with them, 38.5 and 37.6 s
# without (58.6 and 65.5 against 50.3 and 47.6 s with another job on the machine).  neckopt
# itself keeps BLAS to one thread where it fits surfaces
# (surrogate.one_blas_thread); this covers what the tests compute in-process.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

_BLAS = threadpool_limits(1, user_api="blas")  # for the copies of OpenBLAS already loaded

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "studies"


@pytest.fixture
def studies():
    return STUDIES


# The test files whose tests assert numbers a computation found — an optimum, a fit, a
# probability, a simulated curve — and so could depend on the CPU's last bits: the foreign-CPU
# pass (tools/foreign-cpu-test.sh, ``-m numeric``) runs them again for an older instruction set.
# Left out: the machinery (execution, resume, cases, CLI, errors, report, docs), whose facts are
# counts, files and messages.  A test elsewhere can ask for the pass with @pytest.mark.numeric.
NUMERIC_FILES = {
    "test_analysis.py",
    "test_command_evaluator.py",
    "test_d_optimal.py",
    "test_direct_and_bench.py",
    "test_discrete.py",
    "test_domain_reduction.py",
    "test_end_game.py",
    "test_global_phase.py",
    "test_headneck.py",
    "test_headneck_studies.py",
    "test_identifiability.py",
    "test_metamodels.py",
    "test_metrics.py",
    "test_moo.py",
    "test_optimize.py",
    "test_probabilistic.py",
    "test_probabilistic_headneck.py",
    "test_rating_objectives.py",
    "test_reliability.py",
    "test_srsm.py",
    "test_surrogate.py",
    "test_thesis_studies.py",
}


def pytest_collection_modifyitems(items):
    """Marks the tests of :data:`NUMERIC_FILES` ``numeric``; then the end-to-end (``slow``) tests
    first, in their order, then the rest: pytest-xdist hands tests out as workers free up, so the
    long ones start early and the short ones fill the last minutes on every core instead of one
    core finishing a long study alone."""
    for item in items:
        if item.path.name in NUMERIC_FILES:
            item.add_marker(pytest.mark.numeric)
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


def run_cli(*args, cwd=None):
    """Run ``python -m neckopt`` in a subprocess; returns CompletedProcess."""
    import subprocess

    return subprocess.run(
        [sys.executable, "-m", "neckopt", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=600
    )


# For tests of the execution and resume machinery, not of the optimiser's effort: ASA stops after
# 200 acceptances instead of 1000 (the metamodel optimum is then found less precisely, the same
# way on every backend and after every kill).
QUICK_ASA = {"strategy__asa": {"limit_acceptances": 200}}


def variant(src, tmp_path, name=None, **changes):
    """A copy of study ``src`` in ``tmp_path`` with nested ``changes`` (dotted keys) applied and
    its target files made absolute; no report (``analysis.report: false``) unless ``changes`` ask,
    and then no PDF/SVG beside its PNGs unless they ask for those too."""
    import yaml

    src = Path(src)
    data = yaml.safe_load(src.read_text())
    for t in data.get("targets", {}).values():
        t["file"] = str((src.parent / t["file"]).resolve())
    # Drawing the report is half the time of a short study (4.0 s against 2.0 s without: the twin
    # oscillator, 3 iterations, PNG only; PDFs add as much again).  The tests of the machinery do
    # not look at it; the report tests ask for it.
    data.setdefault("analysis", {}).setdefault("plot_files", [])
    data["analysis"].setdefault("report", False)
    for dotted, value in changes.items():
        node = data
        keys = dotted.split("__")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    if name:
        data["name"] = name
    out = tmp_path / f"{data['name']}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def recorded_points(out) -> set:
    """The parameter points whose runs the store of ``out`` holds as finished, in the format of
    the examples' evaluation log (float bits per name)."""
    import json
    import sqlite3

    db_path = Path(out) / "neckopt.db"
    if not db_path.exists():
        return set()
    db = sqlite3.connect(f"file:{db_path}?mode=ro", uri=True)
    try:
        rows = db.execute("SELECT id, status, params FROM runs").fetchall()
    finally:
        db.close()
    # a result a worker left in its run folder counts too: --resume takes it from there
    done = [p for i, st, p in rows if st != "running" or (Path(out) / "runs" / str(i) / "neckopt-result.json").exists()]
    return {logged_form(json.loads(p)) for p in done}


def logged_form(params: dict) -> str:
    """A point as the examples' evaluation log writes it (float bits per name, sorted)."""
    import json

    return json.dumps({k: float(v).hex() for k, v in sorted(params.items())})


def assert_no_recorded_run_repeated(log_lines, in_flight: list[set]):
    """Every point was evaluated once, except a point whose evaluation had finished but was not
    yet recorded when the driver was killed (that result was lost, so running it again is right):
    such a point may appear once more per kill that caught it."""
    from collections import Counter

    counts = Counter(log_lines)
    for point, n in counts.items():
        allowed = 1 + sum(point in s for s in in_flight)
        assert n <= allowed, (point, n, allowed)
    assert all(len(s) <= 2 for s in in_flight), in_flight  # at most the runs in flight


def logged_points(log) -> list[str]:
    return Path(log).read_text().splitlines() if Path(log).exists() else []


def resume_flag(out) -> list:
    """``["--resume"]`` when ``out`` holds a store to resume, else nothing: ``--resume`` on a
    folder without one is refused (a mistyped folder must not start a new study), and a driver
    killed before it made its store left nothing to resume."""
    return ["--resume"] if (Path(out) / "neckopt.db").exists() else []


def run_and_kill_after(study, out, log, n_new: int, cap_s: float = 120.0) -> bool:
    """Start ``neckopt run [--resume]`` on ``study`` and SIGKILL it once its evaluation log has
    grown by ``n_new`` points (not after a fixed delay: on a loaded machine start-up and the
    replay of stored iterations can take longer than any fixed wait); False if it finished first."""
    import signal
    import subprocess
    import time

    before = len(logged_points(log))
    p = subprocess.Popen(
        [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out), *resume_flag(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + cap_s
    while p.poll() is None and time.monotonic() < deadline and len(logged_points(log)) < before + n_new:
        time.sleep(0.005)
    killed = p.poll() is None
    if killed:
        p.send_signal(signal.SIGKILL)
    p.wait()
    return killed


def kill_repeatedly(study, out, log, new_evaluations) -> list[set]:
    """Kill ``neckopt run --resume`` on ``study`` after each of ``new_evaluations`` new points;
    returns, per kill, the points evaluated (in the log) but not recorded in the store."""
    in_flight = []
    for n in new_evaluations:
        run_and_kill_after(study, out, log, n)
        in_flight.append(set(logged_points(log)) - recorded_points(out))
    return in_flight


def resume_matches_reference(study, out, log, reference: dict, in_flight: list[set]):
    """Resume to the end: the summary equals the uninterrupted ``reference`` and no recorded
    point was evaluated twice."""
    import json

    r = run_cli("run", study, "--output", out, *resume_flag(out))
    assert r.returncode == 0, r.stderr
    assert json.loads((Path(out) / "summary.json").read_text()) == reference
    lines = Path(log).read_text().splitlines()
    assert_no_recorded_run_repeated(lines, in_flight)
    assert len(set(lines)) == reference["evaluations"]
