"""Executors: where evaluations run.  ``local`` runs them in threads of this process (the work of
external solvers is in subprocesses; Python functions that release the GIL, such as NumPy code,
also overlap).  Dask and Slurm backends plug in behind the same ``map`` with the scale-out issue."""
from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait


class LocalExecutor:
    """``map(fn, items)`` yields ``(index, result)`` as runs complete, at most ``jobs`` at once."""

    def __init__(self, jobs: int = 1):
        self.jobs = max(1, int(jobs))

    def map(self, fn, items):
        items = list(items)
        if self.jobs == 1 or len(items) <= 1:
            for i, item in enumerate(items):
                yield i, fn(item)
            return
        with ThreadPoolExecutor(max_workers=self.jobs, thread_name_prefix="neckopt-run") as pool:
            pending = {pool.submit(fn, item): i for i, item in enumerate(items)}
            try:
                while pending:
                    done, _ = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in done:
                        yield pending.pop(fut), fut.result()
            finally:
                for fut in pending:
                    fut.cancel()


def create(execution, jobs: int | None = None):
    if execution.backend != "local":  # pragma: no cover - the schema admits only 'local' today
        raise ValueError(f"unknown execution backend {execution.backend!r}")
    return LocalExecutor(jobs or execution.jobs)


__all__ = ["LocalExecutor", "create"]
