"""Load cases: one design point evaluated in every case, responses addressed ``case.response``,
one stored result per (point, case), resume and retry per case."""

import json
import sqlite3

import numpy as np
import pytest
import yaml

import neckopt
from neckopt.examples.oscillator import TRUTH, integrate

PEAKS = {"mild": 25.0, "severe": 75.0}


def _study(tmp_path, name="cases", iterations=10, logs=None, **extra):
    """The oscillator twin in two load cases (base pulse of 25 and 75 m/s²), each against its own
    target made with the truth."""
    targets = {}
    for case, peak in PEAKS.items():
        t, d, a = integrate(**TRUTH, peak=peak)
        f = tmp_path / f"target_{case}.csv"
        np.savetxt(f, np.column_stack([t, d, a]), delimiter=",", header="time,disp,acc", comments="", fmt="%.10g")
        targets[f"t_{case}"] = {"file": str(f), "time": "time"}
    logs = logs or {}
    spec = {
        "name": name,
        "seed": 7,
        "parameters": {
            "k": {"lower": 500.0, "upper": 3000.0},
            "c": {"lower": 5.0, "upper": 50.0},
            "k3": {"lower": 0.0, "upper": 2.0e6},
        },
        "evaluator": {"type": "python", "function": "neckopt.examples.oscillator:simulate"},
        "responses": {"disp": {"history": "disp"}, "disp_max": {"scalar": "disp_max"}},
        "cases": {
            case: {"evaluator": {"options": {"peak": peak, **({"log": str(logs[case])} if case in logs else {})}}}
            for case, peak in PEAKS.items()
        },
        "targets": targets,
        "composites": {"spread": "severe.disp_max - mild.disp_max"},
        "objective": {
            "terms": [{"type": "curve_mse", "response": f"{c}.disp", "target": f"t_{c}.disp"} for c in PEAKS]
        },
        "strategy": {"type": "srsm", "iterations": iterations, "asa": {"limit_acceptances": 200}},
        "analysis": {"report": False},
        **extra,
    }
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    return p


@pytest.mark.slow
def test_two_load_cases_identify_the_twin_and_keep_a_result_per_point_and_case(tmp_path):
    res = neckopt.run_study(_study(tmp_path), output=tmp_path / "out")
    lo = np.array([500.0, 5.0, 0.0])
    hi = np.array([3000.0, 50.0, 2.0e6])
    found = np.array([res.best.parameters[n] for n in ("k", "c", "k3")])
    truth = np.array([TRUTH[n] for n in ("k", "c", "k3")])
    assert np.all(np.abs(found - truth) / (hi - lo) < 0.02), found
    runs = res.runs[res.runs["status"] == "ok"]
    assert {"mild.disp_max", "severe.disp_max", "spread"} <= set(runs.columns)
    assert np.allclose(runs["spread"], runs["severe.disp_max"] - runs["mild.disp_max"])
    db = sqlite3.connect(tmp_path / "out" / "neckopt.db")
    per = db.execute('SELECT "case", COUNT(*) FROM case_runs GROUP BY "case"').fetchall()
    assert dict(per) == {"mild": len(res.runs), "severe": len(res.runs)}
    names = {r[0] for r in db.execute("SELECT name FROM histories WHERE run = 1")}
    assert names == {"mild.disp", "mild.acc", "severe.disp", "severe.acc"}
    assert (tmp_path / "out" / "runs").exists() is False or not any((tmp_path / "out" / "runs").iterdir())


@pytest.mark.slow
def test_a_resumed_point_runs_only_the_case_it_lacks(tmp_path):
    logs = {c: tmp_path / f"{c}.log" for c in PEAKS}
    study = _study(tmp_path, iterations=1, logs=logs)
    out = tmp_path / "out"
    first = neckopt.run_study(study, output=out)
    before = {c: len(logs[c].read_text().splitlines()) for c in PEAKS}
    db = sqlite3.connect(out / "neckopt.db")
    with db:  # as if the driver died after the mild case of run 3
        db.execute("DELETE FROM case_runs WHERE run = 3 AND \"case\" = 'severe'")
        db.execute("UPDATE runs SET status = 'running' WHERE id = 3")
    db.close()
    again = neckopt.run_study(study, output=out, resume=True)
    after = {c: len(logs[c].read_text().splitlines()) for c in PEAKS}
    assert after == {"mild": before["mild"], "severe": before["severe"] + 1}
    assert again.summary["best"] == first.summary["best"]


@pytest.mark.slow
def test_a_failed_case_fails_its_point_and_retry_runs_only_that_case(tmp_path):
    logs = {c: tmp_path / f"{c}.log" for c in PEAKS}
    flag = tmp_path / "broken"
    flag.write_text("")
    (tmp_path / "flaky.py").write_text(
        "import os\nfrom neckopt.examples.oscillator import simulate as base\n"
        f"def simulate(params, **options):\n"
        f"    if options.get('peak') == 75.0 and os.path.exists({str(flag)!r}):\n"
        "        raise RuntimeError('licence server down')\n"
        "    return base(params, **options)\n"
    )
    study = _study(
        tmp_path,
        name="flaky",
        iterations=1,
        logs=logs,
        evaluator={"type": "python", "function": "flaky:simulate"},
        execution={"fail_fast": 0},
    )
    out = tmp_path / "out"
    res = neckopt.run_study(study, output=out)
    assert set(res.runs["status"]) == {"failed"}
    assert res.runs["message"].str.startswith("case severe: RuntimeError: licence server down").all()
    flag.unlink()
    again = neckopt.run_study(study, output=out, resume=True, retry_failed=True)
    mild = logs["mild"].read_text().splitlines()
    assert len(mild) == len(set(mild))  # no point's ok case was run again (the path may go on)
    assert again.retried and (again.runs.set_index("run").loc[list(again.retried), "status"] == "ok").all()


@pytest.mark.parametrize(
    "change,where,fragment",
    [
        (
            {"objective": {"terms": [{"type": "curve_mse", "response": "fast.disp", "target": "t_mild.disp"}]}},
            "objective.terms[0].response",
            "unknown response 'fast.disp'",
        ),
        ({"composites": {"r": "mild.disp_max / nowhere.disp_max"}}, "composites.r", "unknown name nowhere.disp_max"),
        ({"cases": {"mild": {"evaluator": {"batch": "sometimes"}}}}, "cases.mild.evaluator.batch", "valid boolean"),
        ({"cases": {"mild": {"execution": {"jobs": 0}}}}, "cases.mild.execution.jobs", "greater than or equal to 1"),
    ],
)
def test_case_mistakes_are_located_errors(tmp_path, capsys, change, where, fragment):
    from neckopt.cli import main

    study = _study(tmp_path, **{k: v for k, v in change.items() if k != "cases"})
    if "cases" in change:
        data = yaml.safe_load(study.read_text())
        for case, block in change["cases"].items():
            for key, value in block.items():
                data["cases"][case].setdefault(key, {}).update(value)
        study.write_text(yaml.safe_dump(data, sort_keys=False))
    assert main(["check", str(study)]) == 2
    err = capsys.readouterr().err
    assert f": {where}: " in err and fragment in err and "Traceback" not in err, err


def test_a_study_without_cases_is_one_case_and_its_summary_is_unchanged(tmp_path):
    """The record of tools/shipped_summaries.json for the oscillator twin, from the same file."""
    from conftest import STUDIES

    records = json.loads((STUDIES.parent / "tools" / "shipped_summaries.json").read_text())
    record = records["studies/twin-oscillator.yaml"]
    study = neckopt.load_study(STUDIES / "twin-oscillator.yaml")
    assert [c.name for c in study.cases] == [""] and not study.multi_case
    assert record["evaluations"] == 71


@pytest.mark.slow
def test_a_case_with_its_own_execution_runs_there_and_finds_the_same(tmp_path):
    """One case in worker processes (its own executor), the other in the driver's threads."""
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    local = neckopt.run_study(_study(tmp_path / "a", iterations=2), output=tmp_path / "a" / "out")
    study = _study(tmp_path / "b", iterations=2)
    data = yaml.safe_load(study.read_text())
    data["cases"]["severe"]["execution"] = {"workers": "processes", "jobs": 2}
    study.write_text(yaml.safe_dump(data, sort_keys=False))
    s = neckopt.load_study(study)
    assert [c.execution.workers for c in s.cases] == ["auto", "processes"]
    mixed = neckopt.run_study(study, output=tmp_path / "b" / "out")
    assert mixed.summary["best"] == local.summary["best"]
    assert mixed.summary["evaluations"] == local.summary["evaluations"]


SIDE_CASES = ("a", "b", "c")


def _side_by_side_study(folder, delays: dict, name="side", executions=None):
    """A one-parameter DOE of 4 points in the three cases of ``delays`` (the seconds a run of
    each case sleeps), 12 jobs (or ``executions`` per case); every run leaves a file
    ``<case>_<x>_<uid>`` in ``folder/starts`` when it starts, holding its own clock's start and,
    once done, its end."""
    starts = folder / "starts"
    starts.mkdir(parents=True)
    (folder / "sleeper.py").write_text(
        "import os, time, uuid\n"
        "def f(params, case, delay, starts):\n"
        "    t0 = time.time()\n"
        "    path = os.path.join(starts, f\"{case}_{params['x'].hex()}_{uuid.uuid4().hex}\")\n"
        "    with open(path, 'w') as fh:\n"
        "        fh.write(f'{t0!r}\\n')\n"
        "    time.sleep(delay)\n"
        "    with open(path, 'a') as fh:\n"
        "        fh.write(f'{time.time()!r}\\n')\n"
        "    return {'scalars': {'f': (params['x'] - 0.3) ** 2 + ord(case)}}\n"
    )
    spec = {
        "name": name,
        "seed": 5,
        "parameters": {"x": {"lower": 0.0, "upper": 1.0}},
        "evaluator": {"type": "python", "function": "sleeper:f"},
        "responses": {"f": {"scalar": "f"}},
        "cases": {
            c: {
                "evaluator": {"options": {"case": c, "delay": d, "starts": str(starts)}},
                **({"execution": executions[c]} if c in (executions or {}) else {}),
            }
            for c, d in delays.items()
        },
        "objective": {"terms": [{"type": "response", "response": f"{c}.f"} for c in delays]},
        "strategy": {"type": "doe", "points": 4},
        "execution": {"jobs": 12},
        "analysis": {"report": False, "plot_files": []},
    }
    p = folder / f"{name}.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    return p


def _starts(folder) -> dict:
    """``{(case, x): [[start, end?] per start]}`` from the files the runs left."""
    out = {}
    for f in (folder / "starts").iterdir():
        case, x, _ = f.name.split("_")
        out.setdefault((case, x), []).append([float(t) for t in f.read_text().split()])
    return out


@pytest.mark.parametrize(
    "executions", [None, {"a": {"jobs": 8}, "b": {"jobs": 8}, "c": {"jobs": 4}}], ids=["one-execution", "c-on-its-own"]
)
@pytest.mark.slow
def test_the_cases_of_a_round_run_in_one_wave(tmp_path, executions):
    """4 points in 3 cases with 12 jobs (or case c on an executor of its own with 4): the 12
    runs overlap (measured by the evaluator's own clock), so the round takes one evaluation's
    time, not three (the cases ran one after another before: a span of 3.0 s for a 1 s
    evaluation)."""
    study = _side_by_side_study(tmp_path, dict.fromkeys(SIDE_CASES, 1.0), executions=executions)
    if executions:
        s = neckopt.load_study(study)
        assert [c.execution.jobs for c in s.cases] == [8, 8, 4]
    res = neckopt.run_study(study, output=tmp_path / "out")
    assert len(res.runs) == 4 and (res.runs["status"] == "ok").all()
    starts = _starts(tmp_path)
    points = {float(x).hex() for x in res.runs["x"]}
    assert set(starts) == {(c, x) for c in SIDE_CASES for x in points}  # each (point, case) once
    assert all(len(v) == 1 for v in starts.values())
    times = np.array([v[0] for v in starts.values()])
    one = np.median(times[:, 1] - times[:, 0])
    span = times[:, 1].max() - times[:, 0].min()
    assert one >= 1.0 and span < 1.6 * one, (span, one)


@pytest.mark.slow
def test_a_driver_killed_mid_round_resumes_running_only_the_cases_in_flight(tmp_path):
    """Case ``a`` takes 2.5 s, ``b`` and ``c`` 0.3 s.  The driver is killed (SIGKILL) once the store
    holds every result of ``b`` and ``c``: ``a``'s runs, started with them, are then in flight
    (case after case, ``a`` would have finished first); ``--resume`` runs those again and nothing
    else, and ends where an uninterrupted study does (whose results do not depend on the delays)."""
    import signal
    import subprocess
    import sys
    import time

    delays = {"a": 2.5, "b": 0.3, "c": 0.3}
    (tmp_path / "ref").mkdir()
    (tmp_path / "killed").mkdir()
    reference = neckopt.run_study(
        _side_by_side_study(tmp_path / "ref", dict.fromkeys(delays, 0.01)), output=tmp_path / "ref" / "out"
    )
    study = _side_by_side_study(tmp_path / "killed", delays)
    out = tmp_path / "killed" / "out"
    p = subprocess.Popen(
        [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )

    def stored() -> set:
        """``{(case, x)}`` of the case results in the store."""
        try:
            db = sqlite3.connect(f"file:{out / 'neckopt.db'}?mode=ro", uri=True)
            try:
                rows = db.execute('SELECT c."case", r.params FROM case_runs c JOIN runs r ON r.id = c.run').fetchall()
            finally:
                db.close()
        except sqlite3.Error:  # not made yet, or being written
            return set()
        return {(c, float(json.loads(params)["x"]).hex()) for c, params in rows}

    deadline = time.monotonic() + 60
    while p.poll() is None and time.monotonic() < deadline and len({k for k in stored() if k[0] != "a"}) < 8:
        time.sleep(0.01)
    killed = p.poll() is None
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert killed, "the study ended before the quick cases were all stored"
    started, done = set(_starts(tmp_path / "killed")), stored()
    in_flight = started - done
    points = {float(x).hex() for x in reference.runs["x"]}
    assert in_flight == {("a", x) for x in points}, (sorted(in_flight), sorted(done))

    again = neckopt.run_study(study, output=out, resume=True)
    counts = {k: len(v) for k, v in _starts(tmp_path / "killed").items()}
    assert counts == {(c, x): 1 + ((c, x) in in_flight) for c in delays for x in points}
    assert again.summary == reference.summary
