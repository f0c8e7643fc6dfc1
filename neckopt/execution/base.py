"""The executor protocol: run a batch of evaluations, yield results as they complete, cancel the
rest when the caller stops (Ctrl-C, an error).  Order of completion never matters: the
strategy puts results back by index, so designs and results are the same for any backend."""
from __future__ import annotations

import json
import os
from abc import ABC, abstractmethod
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..evaluators.base import RunResult

RESULT_FILE = "neckopt-result.json"


class Executor(ABC):
    """``map(task, items)`` yields ``(index, RunResult)`` as runs complete, at most ``limit`` at
    once (the licence-style cap)."""

    remote = False          # tasks run in other processes: results are also written to run folders

    def __init__(self, jobs: int = 1, limit: int | None = None):
        self.jobs = max(1, int(jobs))
        self.limit = limit

    @abstractmethod
    def map(self, task, items):
        """Yield ``(index, result)``; a task that cannot run (a lost worker) yields a ``failed`` result."""

    def close(self):
        """Release workers and clusters."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def window(self) -> int:
        return min(self.jobs, self.limit) if self.limit else self.jobs


# ---------------------------------------------------------------------------- the remote task
@lru_cache(maxsize=4)
def _worker_evaluator(study_path: str):
    from ..evaluators import create
    from ..study import load_study
    return create(load_study(study_path, check_evaluator=False))


def run_task(study_path: str, design: dict, run_dir: str | None) -> RunResult:
    """Evaluate one design in a worker process: the evaluator is built there from the study file,
    and the result is written into the run folder before it is returned, so a driver or worker
    that dies afterwards loses nothing finished.  A successful result already in the folder is
    returned as it is: Dask re-runs the tasks whose results were in the memory of a worker that
    died, and loky fails every future of a pool that lost a worker, and neither must evaluate a
    finished point again."""
    if run_dir is not None:
        found = read_result(Path(run_dir))
        if found is not None and found.ok:
            return found
    ev = _worker_evaluator(study_path)
    if ev.uses_run_dirs:                      # external commands enforce their own timeout
        res = ev.evaluate([design], [run_dir])[0]
    elif ev.timeout is not None:
        res = call_with_timeout(lambda: ev.evaluate([design])[0], ev.timeout)
    else:
        res = ev.evaluate([design])[0]
    if run_dir is not None:
        write_result(Path(run_dir), res)
    return res


def call_with_timeout(fn, timeout: float) -> RunResult:
    """Run ``fn()`` in a forked child and kill it at ``timeout`` s: how a Python evaluator's
    timeout is enforced in worker processes (a thread cannot be killed)."""
    import pickle
    import signal
    import tempfile
    import time
    fd, path = tempfile.mkstemp(prefix="neckopt-run-", suffix=".pkl")
    os.close(fd)
    t0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:                                           # the child: evaluate, leave the result, exit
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
                return RunResult("timeout", f"exceeded the timeout of {timeout:g} s and was killed",
                                 wall_time=time.perf_counter() - t0)
            time.sleep(0.005)
        if os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0:
            with open(path, "rb") as f:
                return pickle.load(f)
        return RunResult("failed", f"the evaluation process ended with status {status}",
                         wall_time=time.perf_counter() - t0)
    finally:
        os.unlink(path)


def remote_task(study_path: str, item) -> RunResult:
    """``run_task`` over a ``(design, run_dir)`` pair (picklable with functools.partial)."""
    design, run_dir = item
    return run_task(study_path, design, run_dir)


def written_result(item, since: float) -> RunResult | None:
    """The result a worker wrote for a :func:`remote_task` item at or after ``since`` (epoch s;
    not an earlier attempt's), if any: what the driver takes when the scheduler never reports the
    task done (seen with Dask after a worker died)."""
    run_dir = item[1] if isinstance(item, tuple) and len(item) == 2 else None
    if not run_dir:
        return None
    try:
        if (Path(run_dir) / RESULT_FILE).stat().st_mtime < since:
            return None
    except OSError:
        return None
    return read_result(Path(run_dir))


def write_result(run_dir: Path, res: RunResult):
    run_dir.mkdir(parents=True, exist_ok=True)
    payload = {"status": res.status, "message": res.message, "scalars": res.scalars, "wall_time": res.wall_time,
               "histories": {k: [np.asarray(t).tolist(), np.asarray(y).tolist()] for k, (t, y) in res.histories.items()}}
    tmp = run_dir / f".{RESULT_FILE}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(payload))
    os.replace(tmp, run_dir / RESULT_FILE)


def read_result(run_dir: Path) -> RunResult | None:
    p = Path(run_dir) / RESULT_FILE
    if not p.is_file():
        return None
    try:
        d = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return RunResult(d["status"], d["message"], d["scalars"],
                     {k: (np.asarray(t, float), np.asarray(y, float)) for k, (t, y) in d["histories"].items()},
                     d["wall_time"])
