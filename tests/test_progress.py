"""What a running study says: neckopt.log in its output folder, the heartbeat of batch jobs."""
import time

import neckopt
from neckopt.progress import Heartbeat, Tally

from test_python_api import STUDY


def test_the_study_log_has_the_command_every_iteration_and_every_failure(tmp_path):
    study = {**STUDY, "evaluator": {**STUDY["evaluator"], "options": {"fail_rate": 0.25}}}
    res = neckopt.run_study(study, output=tmp_path / "out")
    log = (tmp_path / "out" / "neckopt.log").read_text().splitlines()
    text = [line.split(" ", 2)[2] for line in log]                 # without the timestamp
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
    assert again[:len(log)] == log and again[len(log)].split(" ", 2)[2].startswith("resumed: ")


def test_a_batch_job_shows_life_while_runs_are_in_flight():
    lines = []
    tally = Tally()
    beat = Heartbeat(tally, lines.append, every_s=0.2)
    try:
        time.sleep(0.7)
    finally:
        beat.stop()
    assert 2 <= len(lines) <= 4 and lines[0].startswith("still running: 0 runs (0 failed)")
