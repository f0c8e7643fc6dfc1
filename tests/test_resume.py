"""A study killed with SIGKILL at several moments resumes to the uninterrupted result, and no
parameter point is ever evaluated twice."""

import json
import subprocess
import sys

import pandas as pd
import pytest

import neckopt
from conftest import (
    QUICK_ASA,
    STUDIES,
    assert_no_recorded_run_repeated,
    logged_points,
    recorded_points,
    resume_flag,
    run_and_kill_after,
    variant,
)


def _start(study, out):
    return subprocess.Popen(
        [sys.executable, "-m", "neckopt", "run", str(study), "--output", str(out), *resume_flag(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _check_files_whole(out):
    if (out / "summary.json").exists():
        json.loads((out / "summary.json").read_text())
    for f in ("runs.csv", "iterations.csv"):
        if (out / f).exists() and (out / f).stat().st_size:
            pd.read_csv(out / f)


@pytest.mark.slow
def test_sigkill_at_several_moments_then_resume_matches_the_uninterrupted_run(tmp_path):
    ref_log, log = tmp_path / "ref.log", tmp_path / "killed.log"
    (tmp_path / "ref-study").mkdir()
    ref_study = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path / "ref-study",
        name="h3-killed",
        evaluator__options={"delay": 0.02, "log": str(ref_log)},
        **QUICK_ASA,
    )
    study = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        name="h3-killed",
        evaluator__options={"delay": 0.02, "log": str(log)},
        **QUICK_ASA,
    )
    neckopt.run_study(ref_study, output=tmp_path / "ref")
    reference = json.loads((tmp_path / "ref" / "summary.json").read_text())

    out = tmp_path / "killed"
    kills, progress, in_flight = 0, [], []
    for n_new in (5, 20, 9, 30, 14):
        kills += run_and_kill_after(study, out, log, n_new)
        _check_files_whole(out)
        logged = set(logged_points(log))
        in_flight.append(logged - recorded_points(out))  # evaluated, but killed before it was recorded
        progress.append(len(logged))
    p = _start(study, out)
    stdout, stderr = p.communicate(timeout=300)
    assert p.returncode == 0, stderr
    assert kills >= 3
    # the kills fell at different moments in the middle of the evaluations
    middle = {n for n in progress if 0 < n < reference["evaluations"]}
    assert len(middle) >= 2, progress

    assert json.loads((out / "summary.json").read_text()) == reference
    lines = log.read_text().splitlines()
    assert_no_recorded_run_repeated(lines, in_flight)
    assert len(set(lines)) == reference["evaluations"]
    assert len(lines) - len(set(lines)) <= sum(map(len, in_flight))
    runs = pd.read_csv(out / "runs.csv")
    assert (runs["status"] == "ok").all() and len(runs) == reference["evaluations"]
