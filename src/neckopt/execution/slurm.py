"""Slurm execution through submitit: one job array per batch (an SRSM iteration), with the
partition, time, memory and account of the study; ``cluster: local`` (or ``debug``) runs the
same jobs without Slurm, which is how it is tested.  submitit rather than dask-jobqueue: an
array maps one-to-one onto an iteration's runs and onto the site's job accounting, and a
finished job leaves its result on the shared filesystem even when the driver is gone."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Literal

from pydantic import Field

from ..evaluators.base import RunResult
from ..registry import Options
from .base import Executor


class SlurmSettings(Options):
    """Slurm job arrays through submitit; ``cluster: local`` runs them without Slurm (tests)."""

    cluster: Literal["auto", "slurm", "local", "debug"] = Field(
        "auto", description="submitit's cluster: slurm, or local/debug to run the arrays without Slurm"
    )
    partition: str | None = Field(None, description="Slurm partition")
    time_min: int = Field(60, ge=1, le=525_600, description="wall time per job, minutes")
    mem_gb: float | None = Field(None, gt=0, le=1e6, description="memory per job, GB")
    account: str | None = Field(None, description="Slurm account charged")
    cpus_per_task: int = Field(1, ge=1, le=4096, description="cores per job")
    array_parallelism: int = Field(256, ge=1, le=1_000_000, description="at most this many array jobs at once")
    extra: dict[str, str] = Field(
        default_factory=dict, description="further #SBATCH options, e.g. {licenses: 'dyna:1'}"
    )


class SlurmOptions(Options):
    slurm: SlurmSettings = SlurmSettings()


def array_parallelism(execution) -> int:
    """The array throttle (``%N``): ``licences`` when given, else ``slurm.array_parallelism``."""
    return execution.licences or execution.slurm.array_parallelism


class SlurmExecutor(Executor):
    Options = SlurmOptions
    remote = True

    def __init__(self, execution, folder):
        super().__init__(execution)
        self.settings = execution.slurm
        self.folder = Path(folder) / "slurm"

    def _executor(self):
        import submitit

        s = self.settings
        ex = submitit.AutoExecutor(folder=str(self.folder), cluster=None if s.cluster == "auto" else s.cluster)
        params = dict(
            timeout_min=s.time_min,
            slurm_array_parallelism=array_parallelism(self.execution),
            cpus_per_task=s.cpus_per_task,
            name="neckopt",
        )
        if ex.cluster == "slurm":
            slurm = dict(
                slurm_partition=s.partition,
                slurm_mem=f"{s.mem_gb:g}GB" if s.mem_gb else None,
                slurm_account=s.account,
                slurm_additional_parameters=dict(s.extra) or None,
            )
            params.update({k: v for k, v in slurm.items() if v})
        ex.update_parameters(**params)
        return ex

    def map(self, task, items):
        items = list(items)
        if not items:
            return
        ex = self._executor()
        jobs = ex.map_array(task, items)
        todo = dict(enumerate(jobs))
        results = {i: (str(job.paths.result_pickle.parent), job.paths.result_pickle.name) for i, job in todo.items()}
        asked, asking, looking = time.monotonic(), 0.0, 0.0  # when all were asked; what asking, looking took
        try:
            while todo:
                t0 = time.monotonic()
                ask = t0 - asked >= max(ASK_S, 10 * asking)
                written = _listings({results[i][0] for i in todo})
                done = [i for i, job in todo.items() if results[i][1] in written[results[i][0]] or (ask and job.done())]
                if ask:
                    asked = time.monotonic()
                    asking = asked - t0
                else:
                    looking = time.monotonic() - t0
                for i in done:
                    job = todo.pop(i)
                    try:
                        res = job.result()
                    except Exception as exc:
                        res = RunResult("failed", f"slurm job {job.job_id} failed: {type(exc).__name__}: {exc}")
                    yield i, res
                if todo:
                    time.sleep(max(POLL_S, 4 * looking))
        finally:
            for job in todo.values():
                try:
                    job.cancel(check=False)
                except Exception:  # already gone
                    pass


POLL_S = 0.05  # between looks at the folders the array jobs write their results to
ASK_S = 5.0  # at least this long, and ten times what it took, between asking every unfinished job


def _listings(folders) -> dict:
    """``{folder: names}`` of the folders array jobs write their results to: one listing per
    folder finds the finished jobs of an array.  Asking each job (submitit's ``done()``: a stat, a
    chmod and a look for its result file) took 3 s for 10 000 unfinished jobs on a local disk: a
    core kept busy, and the file server with it.  The folder's mode is set again first, as
    submitit does, so an NFS client reads the listing afresh.  Jobs that end without a result
    (killed, out of memory) are found by asking them, every ``ASK_S`` s."""
    found = {}
    for folder in folders:
        try:
            os.chmod(folder, os.stat(folder).st_mode)
            found[folder] = set(os.listdir(folder))
        except OSError:  # not made yet
            found[folder] = set()
    return found


def job_script(execution, folder: Path, n_tasks: int) -> str:
    """The sbatch script submitit would submit for an array of ``n_tasks`` runs (its command
    runs this Python, as submitit's does)."""
    import shlex
    import sys

    from submitit.slurm import slurm

    settings = execution.slurm
    extra = dict(settings.extra)
    if settings.account:
        extra.setdefault("account", settings.account)
    return slurm._make_sbatch_string(
        command=f"{shlex.quote(sys.executable)} -u -m submitit.core._submit {shlex.quote(str(folder))}",
        folder=str(folder),
        job_name="neckopt",
        partition=settings.partition,
        time=settings.time_min,
        cpus_per_task=settings.cpus_per_task,
        mem=f"{settings.mem_gb:g}GB" if settings.mem_gb else None,
        array_parallelism=array_parallelism(execution),
        map_count=n_tasks,
        additional_parameters=extra or None,
    )
