"""What a running study says: neckopt.log in its output folder, the heartbeat of batch jobs."""

import time

import pytest

import neckopt
from neckopt.progress import Heartbeat, Tally
from test_python_api import STUDY


@pytest.mark.slow
def test_the_study_log_has_the_command_every_iteration_and_every_failure(tmp_path):
    study = {**STUDY, "evaluator": {**STUDY["evaluator"], "options": {"fail_rate": 0.25}}}
    res = neckopt.run_study(study, output=tmp_path / "out")
    log = (tmp_path / "out" / "neckopt.log").read_text().splitlines()
    text = [line.split(" ", 2)[2] for line in log]  # without the timestamp
    assert text[0].startswith("started: ") and "neckopt 0.1.0" in text[1] and "numpy" in text[1]
    for k in range(1, res.summary["iterations"] + 1):
        assert sum(t.startswith(f"iteration {k}: runs ") for t in text) == 1, k
    failed = res.runs[res.runs["status"] != "ok"]
    assert len(failed) > 0
    for run in failed["run"]:
        assert any(t.startswith(f"run {run} (") and ": failed" in t and "injected failure" in t for t in text), run
    assert sum(t.startswith("run ") for t in text) == len(res.runs)
    assert text[-1] == f"finished: {res.stop_reason}"

    neckopt.run_study(study, output=tmp_path / "out", resume=True)
    again = (tmp_path / "out" / "neckopt.log").read_text().splitlines()
    assert again[: len(log)] == log and again[len(log)].split(" ", 2)[2].startswith("resumed: ")


def test_a_batch_job_shows_life_while_runs_are_in_flight():
    lines = []
    tally = Tally()
    beat = Heartbeat(tally, lines.append, every_s=0.2)
    try:
        time.sleep(0.7)
    finally:
        beat.stop()
    assert 2 <= len(lines) <= 4 and lines[0].startswith("still running: 0 runs (0 failed)")


def test_views_are_rewritten_as_iterations_end_at_most_a_tenth_of_the_time(monkeypatch):
    """Rewriting runs.csv, iterations.csv and summary.json reads every run: after the first
    iteration, then once ``VIEWS_COST_RATIO`` times their last writing time has passed.  With a
    write of 0.1 s and iterations 0.2 s apart, about one iteration in six writes them; with
    iterations 2 s apart (runs of an FE solver), every one; each event carries the summary."""
    from types import SimpleNamespace

    from neckopt import api
    from neckopt.results import Views

    clock, written = [0.0], []

    def write_views(out, store, study):
        written.append(clock[0])
        clock[0] += 0.1
        return Views({"written": len(written)}, None, None)

    monkeypatch.setattr(api, "write_views", write_views)
    study = SimpleNamespace(spec=SimpleNamespace(analysis=SimpleNamespace(report=False)))
    for gap, expected in ((0.2, range(5, 8)), (2.0, range(30, 31))):
        written.clear()
        events = []
        handler = api._with_views(events.append, None, None, study, clock=lambda: clock[0])
        for _ in range(30):
            clock[0] += gap
            handler({"event": "iteration_done"})
        assert len(written) in expected, (gap, len(written))
        summaries = [e["summary"]["written"] for e in events]
        assert summaries == sorted(summaries) and summaries[0] == 1 and summaries[-1] == len(written)
        assert summaries[:2] == ([1, 1] if gap < 1 else [1, 2])
        assert all(b - a >= api.VIEWS_COST_RATIO * 0.1 for a, b in zip(written, written[1:]))


@pytest.mark.slow
def test_a_resume_says_how_many_runs_it_reused_and_prints_the_uninterrupted_lines(tmp_path):
    """A study of 2 iterations continued to 3 with ``--resume`` reuses every run of the first
    session and runs only the third iteration's; its iteration lines are those of a study run to 3
    at once (with the reused count beside the runs), never ``runs 0 … best inf``."""
    import re

    import yaml

    from conftest import run_cli

    def study(iterations):
        path = tmp_path / f"s{iterations}.yaml"
        path.write_text(yaml.safe_dump({**STUDY, "strategy": {"type": "srsm", "iterations": iterations}}))
        return path

    first = run_cli("run", study(2), "--output", tmp_path / "out")
    whole = run_cli("run", study(3), "--output", tmp_path / "whole")
    again = run_cli("run", study(3), "--output", tmp_path / "out", "--resume")
    assert first.returncode == whole.returncode == again.returncode == 0, again.stderr
    n_first = int(re.search(r"evaluations: (\d+)", first.stdout).group(1))
    n_whole = int(re.search(r"evaluations: (\d+)", whole.stdout).group(1))
    assert 0 < n_first < n_whole
    assert f"resumed: {n_first} runs reused from the store, {n_whole - n_first} new runs" in again.stdout
    lines = [line for line in again.stderr.splitlines() if line.startswith("iteration ")]
    assert [re.sub(r", \d+ reused", "", line) for line in lines] == [
        line for line in whole.stderr.splitlines() if line.startswith("iteration ")
    ]
    assert "best inf" not in again.stderr and "runs 0 " not in again.stderr
    assert lines[0].split(":")[1].strip().startswith("runs ") and "reused)" in lines[0]


def test_no_best_is_shown_before_a_feasible_run_has_finished():
    from neckopt.progress import iteration_line, postfix

    tally = Tally()
    tally.update({"event": "run", "status": "failed", "objective": float("nan"), "violation": float("nan")})
    line = iteration_line({"iteration": 1, "predicted": 1.0, "computed": 2.0, "design_change": 0.5}, tally)
    assert line == "iteration 1: runs 1 (1 failed), predicted 1, computed 2, design change 0.5"
    assert postfix(tally) == "runs 1, failed 1"
    tally.update({"event": "reused", "status": "ok", "objective": 0.25, "violation": 0.0})
    assert postfix(tally) == "runs 2, failed 1, best 0.25" and tally.reused == 1
