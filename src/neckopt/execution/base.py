"""The executor seam: where runs execute.  An :class:`Executor` owns the call of the evaluator:
``run(evaluator, jobs)`` evaluates every :class:`Job` (a design and its run folder), retries
what ``execution.retries`` asks, re-submits runs whose worker died, and yields
``(index, RunResult, attempts)`` as runs finish.  Order of completion never matters: the strategy
puts results back by index, so designs and results are the same for any backend.  The runs of
several load cases sharing an executor go out as one batch (:class:`CaseEvaluators`), and
executors of their own run side by side (:func:`side_by_side`).

Remote executors (worker processes, Dask, Slurm) ship the evaluator itself to the workers (it is
picklable; a Python evaluator imports its function again there) and every worker writes its
result into the run folder, tagged with the run it belongs to, before returning it: a lost worker
or a killed driver loses nothing finished, and ``--resume`` takes those results — only when the
tag matches (an earlier study's folder is never adopted).
"""

from __future__ import annotations

import json
import os
import queue
import threading
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..evaluators.base import RunResult
from ..fileio import write_json_atomic
from ..registry import Options, Registry

RESULT_FILE = "neckopt-result.json"
LOST_WORKER_RETRIES = 3  # re-submissions of a run whose worker died, on top of execution.retries


@dataclass
class Job:
    """One run to evaluate: its design, its run folder and what its result file must say it
    belongs to (``{"study": fingerprint, "run": id, "point": key}``)."""

    design: dict
    run_dir: Path
    identity: dict = field(default_factory=dict)


class Executor(ABC):
    """``map(task, items)`` yields ``(index, result)`` as tasks complete, at most ``window`` at
    once; :meth:`run` drives the evaluator through it."""

    Options: type[Options] | None = None  # its keys in the study's ``execution`` block
    remote = False  # tasks run in other processes: results are also written to run folders

    def __init__(self, execution):
        self.execution = execution
        self.jobs = execution.jobs
        self.limit = execution.licences

    @abstractmethod
    def map(self, task, items):
        """Yield ``(index, result)``; a task that cannot run (a lost worker) yields a
        ``failed`` result with ``worker_lost`` set."""

    def close(self):
        """Release workers and clusters."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def window(self) -> int:
        return min(self.jobs, self.limit) if self.limit else self.jobs

    # ------------------------------------------------------------------ the evaluator's call
    def run(self, evaluator, jobs: list[Job]):
        """Evaluate ``jobs``; yield ``(index, RunResult, attempts)`` as each finishes for good
        (``attempts`` counts every start, lost workers included)."""
        ex = self.execution
        retries, retry_on, timeout = ex.retries, set(ex.retry_on), ex.timeout
        attempts, lost = [0] * len(jobs), [0] * len(jobs)
        queue = []
        for i, job in enumerate(jobs):
            found = read_result(job)  # written by a worker before the driver died
            if found is not None:
                yield i, found, 1
            else:
                queue.append(i)
        while queue:
            batch, queue = queue, []
            for j, res in self._dispatch(evaluator, [jobs[i] for i in batch]):
                i = batch[j]
                if res.worker_lost and lost[i] < LOST_WORKER_RETRIES:  # like Dask's allowed failures
                    lost[i] += 1
                    queue.append(i)
                    continue
                attempts[i] += 1
                if timeout is not None and res.ok and res.wall_time > timeout:
                    res = RunResult(
                        "timeout",
                        f"took {res.wall_time:.3g} s, over the timeout of {timeout:g} s",
                        wall_time=res.wall_time,
                    )
                if res.status in retry_on and attempts[i] <= retries:
                    queue.append(i)
                    continue
                yield i, res, attempts[i] + lost[i]

    def _dispatch(self, evaluator, jobs):
        """``(index, RunResult)`` of one attempt at every job: a vectorised evaluator gets its
        jobs in one call here, or in one chunk per worker on a remote backend.  The jobs of
        several load cases (a :class:`CaseEvaluators`) go out together, each through its case's
        evaluator; only a vectorised case run here waits for its call before the others start."""
        groups = _by_evaluator(evaluator, jobs)
        if not self.remote:
            for ev, idx in groups:
                if ev.vectorised:
                    yield from zip(idx, _timed_batch(ev, [jobs[i] for i in idx]))
            single = [i for ev, idx in groups if not ev.vectorised for i in idx]
            if single:
                for j, res in self.map(lambda job: evaluate_one(evaluator, job), [jobs[i] for i in single]):
                    yield single[j], res
            return
        units = []  # a job's index, or a chunk of indices for a vectorised evaluator
        for ev, idx in groups:
            if ev.vectorised:
                k = max(1, min(self.window, len(idx)))
                units += [idx[c::k] for c in range(k)]
            else:
                units += idx
        items = [[jobs[i] for i in u] if isinstance(u, list) else jobs[u] for u in units]
        for n, res in self.map(RunTask(evaluator), items):
            unit = units[n]
            if not isinstance(unit, list):
                yield unit, res
                continue
            for i, r in zip(unit, res if isinstance(res, list) else [res] * len(unit)):  # a lost worker
                yield i, r


def side_by_side(runs):
    """Several executors at once: for ``runs`` ``[(executor, evaluator, jobs)]`` yield
    ``(n, index, RunResult, attempts)`` as runs finish, ``n`` the position in ``runs``.  Each
    executor's :meth:`Executor.run` is consumed in a thread of its own (a single one in the
    caller's), and every result is handed over in the caller's thread (where the store is
    written).  An error in a thread is raised here; when the caller stops early (an error,
    Ctrl-C), the threads stop at their next result and close their runs."""
    runs = [(n, *r) for n, r in enumerate(runs) if r[2]]
    if len(runs) == 1:
        n, executor, evaluator, jobs = runs[0]
        for i, res, attempts in executor.run(evaluator, jobs):
            yield n, i, res, attempts
        return
    results, stop = queue.Queue(), threading.Event()

    def consume(n, executor, evaluator, jobs):
        out = executor.run(evaluator, jobs)
        try:
            for item in out:
                results.put((n, item))
                if stop.is_set():
                    break
        except BaseException as exc:  # raised in the caller's thread
            results.put((n, exc))
        finally:
            out.close()
            results.put((n, None))

    for run in runs:
        threading.Thread(target=consume, args=run, name=f"neckopt-executor-{run[0]}", daemon=True).start()
    running = len(runs)
    try:
        while running:
            n, item = results.get()
            if item is None:
                running -= 1
            elif isinstance(item, BaseException):
                raise item
            else:
                yield (n, *item)
    finally:
        stop.set()


#: ``execution.backend`` -> the Executor class
EXECUTORS = Registry(
    "execution backend",
    {
        "local": "neckopt.execution.local:LocalExecutor",
        "dask": "neckopt.execution.dask:DaskExecutor",
        "slurm": "neckopt.execution.slurm:SlurmExecutor",
    },
)


class CaseEvaluators:
    """The evaluators of the load cases that share an executor, as what :meth:`Executor.run`
    takes: each job runs through its case's (``job.identity["case"]``), so every case's runs of
    a round go out as one batch.  Picklable when its evaluators are (remote workers get it)."""

    def __init__(self, evaluators: dict):
        self.evaluators = dict(evaluators)

    def of(self, job: Job):
        return self.evaluators[job.identity["case"]]

    def abort(self):
        for ev in self.evaluators.values():
            ev.abort()


def _of(evaluator, job: Job):
    """The evaluator that runs ``job``: its case's, under :class:`CaseEvaluators`."""
    return evaluator.of(job) if isinstance(evaluator, CaseEvaluators) else evaluator


def _by_evaluator(evaluator, jobs) -> list[tuple[object, list[int]]]:
    """``[(evaluator, indices of its jobs)]``, in the order of the jobs."""
    if not isinstance(evaluator, CaseEvaluators):
        return [(evaluator, list(range(len(jobs))))]
    groups = {}
    for i, job in enumerate(jobs):
        ev = evaluator.of(job)
        groups.setdefault(id(ev), (ev, []))[1].append(i)
    return list(groups.values())


# ---------------------------------------------------------------------------- one evaluation
def evaluate_one(evaluator, job: Job) -> RunResult:
    """One design through the evaluator (its case's, under :class:`CaseEvaluators`), its start
    and end stamped on the result (bench's evaluator time).  A Python function with a timeout
    runs in a forked child killed at it."""
    evaluator = _of(evaluator, job)
    t0 = time.time()
    if evaluator.uses_run_dirs:  # external commands enforce their own timeout
        res = evaluator.evaluate([job.design], [job.run_dir])[0]
    elif evaluator.timeout is not None:
        res = call_with_timeout(lambda: evaluator.evaluate([job.design])[0], evaluator.timeout)
    else:
        res = evaluator.evaluate([job.design])[0]
    res.interval = (t0, time.time())
    return res


def _timed_batch(evaluator, jobs) -> list[RunResult]:
    """The jobs (of one evaluator, one case) through a vectorised evaluator in one call."""
    if jobs:
        evaluator = _of(evaluator, jobs[0])
    t0 = time.time()
    results = evaluator.evaluate([j.design for j in jobs])
    for r in results:
        r.interval = (t0, time.time())
    return results


class RunTask:
    """What a worker runs for one job, or for a chunk of jobs (a list) through a vectorised
    evaluator (picklable: the evaluator travels with it).  A result already stored for a job is
    returned as it is: Dask re-runs the tasks whose results were in the memory of a worker that
    died, and loky fails every future of a pool that lost a worker, and neither must evaluate a
    finished point again.  Each result is written to its run folder."""

    def __init__(self, evaluator):
        self.evaluator = evaluator

    def __call__(self, job):
        if isinstance(job, list):
            results = _timed_batch(self.evaluator, job)
            for one, res in zip(job, results):
                write_result(one, res)
            return results
        found = read_result(job)
        if found is not None and found.ok:
            return found
        res = evaluate_one(self.evaluator, job)
        write_result(job, res)
        return res


def call_with_timeout(fn, timeout: float) -> RunResult:
    """Run ``fn()`` in a forked child and kill it at ``timeout`` s: how a Python evaluator's
    timeout is enforced (a thread cannot be killed)."""
    import pickle
    import signal
    import tempfile

    fd, path = tempfile.mkstemp(prefix="neckopt-run-", suffix=".pkl")
    os.close(fd)
    t0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:  # the child: evaluate, leave the result, exit
        import faulthandler

        faulthandler.disable()  # a crash here is the run's failure, reported by the parent
        code = 0
        try:
            with open(path, "wb") as f:
                pickle.dump(fn(), f)
        except BaseException:
            code = 1
        os._exit(code)
    try:
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            if time.perf_counter() - t0 > timeout:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                return RunResult(
                    "timeout",
                    f"exceeded the timeout of {timeout:g} s and was killed",
                    wall_time=time.perf_counter() - t0,
                )
            time.sleep(0.005)
        if os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0:
            with open(path, "rb") as f:
                return pickle.load(f)
        return RunResult(
            "failed", f"the evaluation process {describe_status(status)}", wall_time=time.perf_counter() - t0
        )
    finally:
        os.unlink(path)


def describe_status(status: int) -> str:
    """A ``waitpid`` status in words: ``exited with status 7``, ``was killed by signal 11 (SIGSEGV)``."""
    import signal

    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        try:
            name = signal.Signals(sig).name
        except ValueError:
            name = "unknown"
        return f"was killed by signal {sig} ({name})"
    if os.WIFEXITED(status):
        return f"exited with status {os.WEXITSTATUS(status)}"
    return f"ended with wait status {status}"


# ---------------------------------------------------------------------------- result files
def written_result(job: Job, since: float) -> RunResult | None:
    """The result a worker wrote for ``job`` at or after ``since`` (epoch s; not an earlier
    attempt's), if any: what the driver takes when the scheduler never reports the task done
    (seen with Dask after a worker died)."""
    if not isinstance(job, Job):
        return None
    try:
        if (Path(job.run_dir) / RESULT_FILE).stat().st_mtime < since:
            return None
    except OSError:
        return None
    return read_result(job)


def write_result(job: Job, res: RunResult):
    run_dir = Path(job.run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    payload = {
        "identity": job.identity,
        "status": res.status,
        "message": res.message,
        "scalars": res.scalars,
        "wall_time": res.wall_time,
        "histories": {k: [np.asarray(t).tolist(), np.asarray(y).tolist()] for k, (t, y) in res.histories.items()},
    }
    write_json_atomic(run_dir / RESULT_FILE, payload)


def read_result(job: Job) -> RunResult | None:
    """The result stored in ``job``'s run folder, if it is one and belongs to ``job`` (the same
    study, run and point); anything else there — an earlier study's file, a malformed one — is
    ignored."""
    p = Path(job.run_dir) / RESULT_FILE
    try:
        d = json.loads(p.read_text())
        if not isinstance(d, dict) or d.get("identity") != job.identity:
            return None
        histories = {str(k): (np.asarray(t, float), np.asarray(y, float)) for k, (t, y) in d["histories"].items()}
        return RunResult(
            str(d["status"]),
            str(d["message"]),
            {str(k): float(v) for k, v in d["scalars"].items()},
            histories,
            float(d["wall_time"]),
        )
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None
