"""Executors — where evaluations run: ``local`` (threads or processes), ``dask`` (any
distributed scheduler or a LocalCluster), ``slurm`` (submitit job arrays).  The seam is
:mod:`neckopt.execution.base` (:class:`Executor`, the :data:`EXECUTORS` registry)."""

from __future__ import annotations

from .base import EXECUTORS, Executor, Job, read_result, write_result


def create(execution, folder) -> Executor:
    """The executor of a study's ``execution`` block; ``folder`` is the study's output folder."""
    return EXECUTORS.get(execution.backend)(execution, folder)


__all__ = ["Executor", "EXECUTORS", "Job", "create", "read_result", "write_result"]
