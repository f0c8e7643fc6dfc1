"""Executors: the same result on every backend, worker and driver crashes, Slurm job scripts."""

import json
import os
import time
from collections import Counter

import pytest

import neckopt
from conftest import (
    QUICK_ASA,
    STUDIES,
    logged_form,
    recorded_points,
    resume_matches_reference,
    run_and_kill_after,
    run_cli,
    variant,
)


def _twin(tmp_path, name="twin-exec", **changes):
    changes.setdefault("strategy__iterations", 3)
    changes = {**QUICK_ASA, **changes}
    return variant(STUDIES / "twin-oscillator.yaml", tmp_path, name=name, **changes)


@pytest.mark.slow
def test_identical_summary_on_local_1_and_2_jobs_local_processes_dask_and_slurm_local_mode(tmp_path):
    study = _twin(tmp_path)
    summaries = {}
    for label, kw in {
        "local-1": dict(backend="local", jobs=1),
        "local-2": dict(backend="local", jobs=2),
        "dask-2": dict(backend="dask", jobs=2),
        "slurm-local": dict(backend="slurm", jobs=2),
    }.items():
        neckopt.run_study(study, output=tmp_path / label, **kw)
        summaries[label] = json.loads((tmp_path / label / "summary.json").read_text())
    procs = _twin(tmp_path, name="twin-exec", execution={"workers": "processes", "jobs": 2})
    neckopt.run_study(procs, output=tmp_path / "processes")
    summaries["processes"] = json.loads((tmp_path / "processes" / "summary.json").read_text())
    first = summaries["local-1"]
    assert first["evaluations"] > 10
    for label, s in summaries.items():
        assert s == first, label
    assert list((tmp_path / "slurm-local" / "slurm").glob("*_submitted.pkl")), "submitit job files"


@pytest.mark.slow
@pytest.mark.parametrize("backend,extra", [("dask", {}), ("local", {"workers": "processes"})])
def test_a_worker_killed_during_a_run_is_retried_and_the_study_completes(tmp_path, backend, extra):
    marks = tmp_path / "marks"
    marks.mkdir()
    log = tmp_path / "evals.log"
    study = _twin(
        tmp_path,
        name=f"kill-{backend}",
        evaluator__options={"kill_once": str(marks), "log": str(log)},
        strategy__iterations=2,
        execution={"backend": backend, "jobs": 2, **extra},
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    assert res.summary["failed"] == 0 and res.summary["state"] == "finished"
    assert len(list(marks.iterdir())) == res.summary["evaluations"]  # every point killed a worker once
    counts = Counter(log.read_text().splitlines())
    assert len(counts) == res.summary["evaluations"]
    if backend == "dask":  # the scheduler re-runs a lost task itself; one worker's death ends no other's task
        assert max(counts.values()) == 1, counts
        return
    # loky ends a broken pool's other worker too, which may just have finished its point but not
    # stored the result: that point is evaluated again, and only then.  Every start counts as an
    # attempt and the first start of each point kills itself, so evaluations <= attempts - 1.
    names = list(neckopt.load_study(study).spec.parameters)
    attempts = {logged_form(row[names].to_dict()): int(row["attempts"]) for _, row in res.runs.iterrows()}
    assert all(counts[p] <= attempts[p] - 1 for p in counts), (counts, attempts)


@pytest.mark.slow
def test_driver_killed_with_runs_in_flight_on_dask_resumes_without_rerunning(tmp_path):
    log, ref_log = tmp_path / "evals.log", tmp_path / "ref.log"
    (tmp_path / "ref").mkdir()
    ref = _twin(tmp_path / "ref", name="drv", evaluator__options={"delay": 0.1, "log": str(ref_log)})
    neckopt.run_study(ref, output=tmp_path / "ref-out", backend="local")
    reference = json.loads((tmp_path / "ref-out" / "summary.json").read_text())
    study = _twin(
        tmp_path,
        name="drv",
        evaluator__options={"delay": 0.1, "log": str(log)},
        execution={"backend": "dask", "jobs": 2},
    )
    out = tmp_path / "out"
    run_and_kill_after(study, out, log, 6)
    time.sleep(1.0)  # orphaned workers finish what they were running
    in_flight = [set(log.read_text().splitlines()) - recorded_points(out)]
    resume_matches_reference(study, out, log, reference, in_flight)


@pytest.mark.slow
def test_slurm_dry_run_prints_the_job_array_script(tmp_path):
    study = _twin(
        tmp_path,
        name="slurm-dry",
        execution={
            "backend": "slurm",
            "slurm": {
                "partition": "batch",
                "time_min": 120,
                "mem_gb": 4,
                "account": "crash",
                "array_parallelism": 8,
                "extra": {"licenses": "dyna:1"},
            },
        },
    )
    r = run_cli("run", study, "--dry-run")
    assert r.returncode == 0, r.stderr
    out = r.stdout
    for line in (
        "#SBATCH --partition=batch",
        "#SBATCH --time=120",
        "#SBATCH --mem=4GB",
        "#SBATCH --account=crash",
        "#SBATCH --licenses=dyna:1",
        "#SBATCH --job-name=neckopt",
    ):
        assert line in out, line
    # the start point and the first design's 6 new points (at most 8 at a time)
    assert "#SBATCH --array=0-6%7" in out
    assert not (tmp_path / "results").exists()


@pytest.mark.slow
def test_the_slurm_dry_run_throttles_the_array_to_the_licences_as_the_submission_does(tmp_path):
    """It printed ``%5`` for ``licences: 4`` (the array_parallelism) while the submission used ``%4``."""
    from neckopt.execution.slurm import array_parallelism  # what the submission throttles by

    study = _twin(
        tmp_path, name="slurm-lic", execution={"backend": "slurm", "licences": 4, "slurm": {"array_parallelism": 5}}
    )
    r = run_cli("run", study, "--dry-run")
    assert r.returncode == 0, r.stderr
    assert "#SBATCH --array=0-6%4" in r.stdout
    execution = neckopt.load_study(study).spec.execution
    assert array_parallelism(execution) == 4


@pytest.mark.slow
def test_the_shipped_slurm_study_dry_runs_to_its_array_script_in_the_output_folder(tmp_path):
    """``--dry-run`` checks the study as ``run`` does and prints the array submitit would submit:
    the start point and the first design (6 runs), 4 at a time (the licences), each asking Slurm
    for a licence token, submitted from the ``--output`` folder, running this Python."""
    import sys

    study = STUDIES / "command" / "lsdyna-like-slurm.yaml"
    r = run_cli("run", study, "--dry-run", "--output", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    for line in (
        "#SBATCH --array=0-5%4",
        "#SBATCH --licenses=dyna:1",
        "#SBATCH --partition=batch",
        "#SBATCH --time=60",
        "#SBATCH --mem=2GB",
        "#SBATCH --cpus-per-task=1",
    ):
        assert line in r.stdout, line
    assert f"submitted from {(tmp_path / 'out' / 'slurm').resolve()}:" in r.stdout
    assert f"{sys.executable} -u -m submitit.core._submit" in r.stdout
    assert not (tmp_path / "out").exists()


def test_the_driver_job_script_is_bash_and_continues_the_shipped_slurm_study():
    import subprocess

    script = STUDIES / "command" / "driver.sbatch"
    assert subprocess.run(["bash", "-n", script], capture_output=True, timeout=30).returncode == 0
    text = script.read_text()
    run = [ln for ln in text.splitlines() if ln.startswith("exec ")][0].split()
    assert run[1:4] == [".venv/bin/neckopt", "run", "studies/command/lsdyna-like-slurm.yaml"] and "--resume" in run
    assert (STUDIES.parent / run[3]).is_file() and "#SBATCH --signal=B:TERM@" in text


@pytest.mark.slow
def test_the_shipped_slurm_study_finds_what_the_local_one_finds(tmp_path):
    """Through submitit's local cluster (the same job arrays, run on this machine) the Slurm study
    evaluates the points the local study does and ends at the same best run."""
    import shutil

    here = shutil.copytree(STUDIES / "command", tmp_path / "command")
    common = dict(strategy__iterations=1, **QUICK_ASA)
    local = variant(here / "lsdyna-like.yaml", here, name="local", **common)
    slurm = variant(here / "lsdyna-like-slurm.yaml", here, name="slurm", execution__slurm__cluster="local", **common)
    a = neckopt.run_study(local, output=tmp_path / "local")
    b = neckopt.run_study(slurm, output=tmp_path / "slurm")
    assert list((tmp_path / "slurm" / "slurm").glob("*_submitted.pkl")), "submitit job files"
    assert a.summary["evaluations"] == b.summary["evaluations"] == 7
    assert a.summary["best"] == b.summary["best"]


@pytest.mark.slow
def test_jobs_from_the_command_line_are_bounded_like_the_study_files(tmp_path):
    """``--jobs`` bypassed the schema's bound of 4096."""
    study = _twin(tmp_path, name="many-jobs")
    r = run_cli("run", study, "--jobs", 5000, "--output", tmp_path / "out")
    assert r.returncode == 2 and "--jobs: Input should be less than or equal to 4096" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    r = run_cli("run", study, "--jobs", 0, "--dry-run")
    assert r.returncode == 2 and "--jobs: Input should be greater than or equal to 1" in r.stderr, r.stderr


@pytest.mark.slow
def test_a_python_function_exceeding_its_timeout_in_worker_processes_is_killed(tmp_path):
    study = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        name="slow",
        evaluator__options={"delay": 5.0},
        strategy__type="single_stage",
        strategy__surface="linear",
        strategy__design="lhs",
        strategy__points=3,
        execution={"workers": "processes", "jobs": 2, "timeout": 0.5, "fail_fast": 0},
    )
    t0 = time.time()
    res = neckopt.run_study(study, output=tmp_path / "out")
    assert time.time() - t0 < 30
    assert set(res.runs["status"]) == {"timeout"}
    assert res.runs["message"].str.contains("exceeded the timeout of 0.5 s and was killed").all()
    assert (res.runs["wall_time"] < 2.0).all()


def test_a_worker_task_returns_a_stored_result_instead_of_evaluating_again(tmp_path):
    """What makes a re-submitted task harmless (loky fails every future of a broken pool, Dask
    may run a task twice): a run folder holding an ok result is returned as it is; a failed one
    is evaluated again."""
    import pickle

    from neckopt import evaluators
    from neckopt.evaluators import RunResult
    from neckopt.execution.base import Job, RunTask, read_result, write_result

    log = tmp_path / "evals.log"
    study = neckopt.load_study(_twin(tmp_path, evaluator__options={"log": str(log)}))
    task = pickle.loads(pickle.dumps(RunTask(evaluators.create(study))))  # as a worker receives it
    design = {"k": 1500.0, "c": 20.0, "k3": 8e5}
    stored = Job(design, tmp_path / "runs" / "1", {"study": "s", "run": 1, "point": "p1"})
    write_result(stored, RunResult("ok", "stored", {"y": 1.0}))
    res = task(stored)
    assert (res.status, res.message, res.scalars) == ("ok", "stored", {"y": 1.0}) and not log.exists()
    failed = Job(design, tmp_path / "runs" / "2", {"study": "s", "run": 2, "point": "p2"})
    write_result(failed, RunResult("failed", "lost licence"))
    res = task(failed)
    assert res.ok and len(log.read_text().splitlines()) == 1
    assert read_result(failed).ok  # and the new result is stored


def test_a_result_written_to_its_run_folder_is_taken_when_the_scheduler_never_reports_it(tmp_path, monkeypatch):
    """Seen once in CI: after a Dask worker died, a re-run task wrote its result but its future
    never finished, and the study waited for ever.  A result older than the submission (an
    earlier attempt's) is not taken."""
    from concurrent.futures import Future

    from neckopt.evaluators import RunResult
    from neckopt.execution import local
    from neckopt.execution.base import Job, write_result, written_result

    monkeypatch.setattr(local, "POLL_S", 0.05)
    old, new = Job({}, tmp_path / "old", {"run": 1}), Job({}, tmp_path / "new", {"run": 2})
    write_result(old, RunResult("failed", "the first attempt"))
    os.utime(old.run_dir / "neckopt-result.json", (1.0, 1.0))
    lost = []

    def submit(task, job):
        lost.append(Future())  # never finishes
        if job is new:
            write_result(new, RunResult("ok", "", {"y": 1.0}))
        return lost[-1]

    out = local.submit_windowed(submit, None, [old, new], 2, written=written_result)
    i, res = next(out)
    assert (i, res.status, res.scalars) == (1, "ok", {"y": 1.0}) and lost[1].cancelled()
    assert written_result(old, since=2.0) is None
    out.close()


@pytest.mark.slow
def test_a_vectorised_evaluator_on_a_remote_backend_runs_in_chunks_on_the_workers(tmp_path):
    """A ``batch: true`` function gets one chunk of the batch per worker on worker processes and
    Dask (it ran whole in the driver before), and the study finds what it finds locally."""
    (tmp_path / "batchfun.py").write_text(
        "import os\nfrom neckopt.examples.analytic import hartmann3_f\n"
        "def f(designs, log):\n"
        "    with open(log, 'a') as fh:\n"
        "        fh.write(f'{os.getpid()} {len(designs)}\\n')\n"
        "    return [{'scalars': {'f': hartmann3_f([d['x1'], d['x2'], d['x3']])}} for d in designs]\n"
    )
    summaries = {}
    for label, execution in {
        "local": {},
        "processes": {"workers": "processes", "jobs": 2},
        "dask": {"backend": "dask", "jobs": 2},
    }.items():
        log = tmp_path / f"{label}.log"
        study = variant(
            STUDIES / "hartmann3.yaml",
            tmp_path,
            name=f"batch-{label}",
            execution=execution,
            evaluator={"type": "python", "function": "batchfun:f", "batch": True, "options": {"log": str(log)}},
            strategy={"type": "srsm", "surface": "linear", "iterations": 2},
            strategy__asa={"limit_acceptances": 200},
        )
        res = neckopt.run_study(study, output=tmp_path / label)
        summaries[label] = {k: res.summary[k] for k in ("best", "evaluations", "iterations")}
        calls = [line.split() for line in log.read_text().splitlines()]
        pids = {pid for pid, _ in calls}
        if label == "local":
            assert pids == {str(os.getpid())}
        else:
            assert str(os.getpid()) not in pids
            # the first round of 7 (start, design of 6) in chunks of 4 and 3
            assert max(int(n) for _, n in calls) == 4
    assert summaries["processes"] == summaries["local"] == summaries["dask"]


def test_a_process_pool_that_breaks_during_a_submission_is_replaced_and_the_run_submitted(monkeypatch):
    """A worker killed between loky's check of its pool and the submission broke the pool under
    it: ``submit`` raised TerminatedWorkerError out of the study (seen once in CI)."""
    from concurrent.futures import Future
    from types import SimpleNamespace

    from joblib.externals import loky
    from joblib.externals.loky.process_executor import TerminatedWorkerError

    from neckopt.execution.local import LocalExecutor

    pools = []

    class Pool:
        def __init__(self, broken):
            self.broken = broken

        def submit(self, task, item):
            if self.broken:
                raise TerminatedWorkerError("a worker died")
            fut = Future()
            fut.set_result(task(item))
            return fut

    def get_reusable_executor(max_workers):
        pools.append(Pool(broken=not pools))  # the first pool breaks, the next is fresh
        return pools[-1]

    monkeypatch.setattr(loky, "get_reusable_executor", get_reusable_executor)
    ex = LocalExecutor(SimpleNamespace(workers="processes", jobs=2, licences=None))
    assert ex._submit(lambda x: 2 * x, 21).result() == 42 and len(pools) == 2


@pytest.mark.slow
def test_a_slurm_array_job_that_ends_without_a_result_is_found_by_asking_it_and_the_others_by_their_files(
    tmp_path, monkeypatch
):
    """The driver finds an array's finished jobs by listing the folder they write results to (it
    asked every job, a stat and a chmod each, 3 s a sweep for 10 000 jobs); a job that dies
    without a result (here ``os._exit``) is found by asking the jobs, every ``ASK_S`` s."""
    from neckopt import evaluators, execution
    from neckopt.execution import Job, slurm

    monkeypatch.setattr(slurm, "ASK_S", 0.5)
    (tmp_path / "crashy.py").write_text(
        "import os\ndef f(params):\n    if params['x1'] > 0.9:\n        os._exit(7)\n"
        "    return {'scalars': {'f': 2.0 * params['x1']}}\n"
    )
    study = neckopt.load_study(
        variant(
            STUDIES / "hartmann3.yaml",
            tmp_path,
            name="crashy",
            evaluator={"type": "python", "function": "crashy:f"},
            execution={"backend": "slurm", "slurm": {"cluster": "local"}},
        )
    )
    xs = [0.1, 0.95, 0.3, 0.5]
    jobs = [Job({"x1": x, "x2": 0.0, "x3": 0.0}, tmp_path / "runs" / str(i), {"run": i}) for i, x in enumerate(xs)]
    t0 = time.monotonic()
    with execution.create(study.spec.execution, tmp_path) as ex:
        out = {i: r for i, r, _ in ex.run(evaluators.create(study), jobs)}
    assert time.monotonic() - t0 < 60
    assert {i: r.scalars.get("f") for i, r in out.items() if r.ok} == {0: 0.2, 2: 0.6, 3: 1.0}
    assert out[1].status == "failed" and out[1].message.startswith("slurm job "), out[1].message
