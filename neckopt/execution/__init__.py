"""Executors — where evaluations run: ``local`` (threads or processes), ``dask`` (any
distributed scheduler or a LocalCluster), ``slurm`` (submitit job arrays)."""
from __future__ import annotations

from .base import Executor, read_result, run_task, write_result
from .local import LocalExecutor

BACKENDS = ("local", "dask", "slurm")


def create(execution, jobs: int | None = None, backend: str | None = None, folder=None, vectorised=False) -> Executor:
    """The executor of a study's ``execution`` block (``jobs``/``backend`` override it)."""
    backend = backend or execution.backend
    jobs = jobs or execution.jobs
    if backend == "local":
        workers = execution.workers
        if workers == "auto":
            workers = "threads"
        return LocalExecutor(jobs, execution.licences, workers)
    if backend == "dask":
        from .dask import DaskExecutor
        return DaskExecutor(jobs, execution.licences, execution.address)
    if backend == "slurm":
        from pathlib import Path

        from .slurm import SlurmExecutor
        return SlurmExecutor(jobs, execution.licences, execution.slurm, Path(folder) / "slurm")
    raise ValueError(f"unknown execution backend {backend!r}; choose from {BACKENDS}")


__all__ = ["Executor", "LocalExecutor", "create", "run_task", "read_result", "write_result", "BACKENDS"]
