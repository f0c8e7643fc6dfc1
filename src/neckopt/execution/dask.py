"""Dask execution: any ``distributed`` scheduler (``address``), or a LocalCluster on 127.0.0.1
started for the study with ``jobs`` worker processes.  Dask re-runs the task of a worker that
dies on another worker; ``client.get_executor()`` is a concurrent.futures executor, so the same
windowed submission serves it."""

from __future__ import annotations

import logging

from pydantic import Field

from ..registry import Options
from .base import Executor, written_result
from .local import submit_windowed


class DaskOptions(Options):
    address: str | None = Field(None, description="dask: a scheduler address; default a LocalCluster on 127.0.0.1")


class DaskExecutor(Executor):
    Options = DaskOptions
    remote = True

    def __init__(self, execution, folder=None):
        super().__init__(execution)
        self.address = execution.address
        self._client = self._cluster = None

    def _executor(self):
        if self._client is None:
            from distributed import Client, LocalCluster

            # futures cancelled when the watchdog gives up are logged by tornado with a traceback
            logging.getLogger("tornado.application").setLevel(logging.CRITICAL)
            if self.address:
                self._client = Client(self.address)
            else:
                # the cluster is ours: its scheduler's and nannies' INFO lines are not the user's news
                logging.getLogger("distributed").setLevel(logging.ERROR)
                self._cluster = LocalCluster(
                    n_workers=self.jobs,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    silence_logs=40,
                )
                self._client = Client(self._cluster)
        return self._client.get_executor(pure=False)

    def map(self, task, items):
        items = list(items)
        ex = self._executor()

        def submit_many(task, chunk):
            """One graph for the chunk (``client.map``), each task's future as ``ex.submit`` wraps
            it: a graph per run cost the scheduler 7 ms of CPU a run, 146 s for 2000 runs of 0.1 s
            on 256 threads where one graph took 20 s (2 shared cores)."""
            return [ex._wrap_future(f) for f in self._client.map(task, chunk, pure=False)]

        yield from submit_windowed(
            ex.submit,
            task,
            items,
            self.limit or max(len(items), 1),
            written=written_result,
            health=self._alive,
            stall_timeout=self.execution.stall_timeout,
            run_timeout=self.execution.timeout,
            submit_many=submit_many,
        )

    def _alive(self) -> bool:
        """The scheduler knows at least one worker (a scheduler that does not answer: none).  The
        study's own LocalCluster is brought back to ``jobs`` workers first: a nanny whose worker
        was killed while it was restarting another closes for good, and with every worker gone
        the queued runs would wait until ``stall_timeout`` (seen with a worker killed per run)."""
        try:
            if self._cluster is not None and len(self._cluster.workers) < self.jobs:
                self._cluster.scale(self.jobs)
            return bool(self._client.scheduler_info(n_workers=-1)["workers"])
        except Exception:  # the scheduler is gone too
            return False

    def close(self):
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None
