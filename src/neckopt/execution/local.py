"""Local execution: threads (external solvers work in subprocesses; NumPy releases the GIL) or
processes (joblib's loky executor, for Python evaluators that hold the GIL)."""

from __future__ import annotations

import queue
import time
from typing import Literal

from pydantic import Field

from ..errors import StudyFailed
from ..evaluators.base import RunResult
from ..registry import Options
from .base import Executor, written_result


class LocalOptions(Options):
    workers: Literal["auto", "threads", "processes"] = Field(
        "auto", description="local backend: threads (external solvers) or processes (Python evaluators)"
    )


class LocalExecutor(Executor):
    Options = LocalOptions

    def __init__(self, execution, folder=None):
        super().__init__(execution)
        self.workers = "threads" if execution.workers == "auto" else execution.workers
        self.remote = self.workers == "processes"
        self._pool = None

    def _submit(self, task, item):
        if self.workers == "processes":
            # loky hands out a fresh pool when a worker of the last one died (that pool is broken);
            # a worker dying between that check and the submission breaks the pool under it: ask again
            from concurrent.futures.process import BrokenProcessPool

            from joblib.externals.loky import get_reusable_executor

            for attempt in range(SUBMIT_ATTEMPTS):
                try:
                    return get_reusable_executor(max_workers=self.window).submit(task, item)
                except BrokenProcessPool:
                    if attempt == SUBMIT_ATTEMPTS - 1:
                        raise
        if self._pool is None:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(max_workers=self.window, thread_name_prefix="neckopt-run")
        return self._pool.submit(task, item)

    def map(self, task, items):
        items = list(items)
        if self.window == 1 and not self.remote:
            for i, item in enumerate(items):
                yield i, task(item)
            return
        yield from submit_windowed(
            self._submit,
            task,
            items,
            self.window,
            written=written_result if self.remote else None,
            stall_timeout=self.execution.stall_timeout,
            run_timeout=self.execution.timeout if self.remote else None,
        )

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = None


SUBMIT_ATTEMPTS = 3  # submissions to a fresh process pool when the last one broke meanwhile
POLL_S = 5.0  # how often a remote batch with nothing finished looks for results written to run folders


class ClusterLost(StudyFailed):
    """A remote backend that cannot run the study's runs any more (no live worker)."""


def submit_windowed(
    submit, task, items, window, written=None, health=None, stall_timeout=None, run_timeout=None, submit_many=None
):
    """Keep at most ``window`` futures in flight; yield ``(index, result)`` as they finish; on
    exit (normal, error or Ctrl-C) cancel what has not started.  ``submit_many(task, items)``:
    the futures of several items submitted at once (a Dask graph for all), used for each refill
    of the window instead of ``submit`` per item.  ``written(item, since)``: a
    result written to disk for ``item`` since its submission, taken when its future has not
    finished ``POLL_S`` s later.  The watchdog fails every unfinished run and raises
    :class:`ClusterLost` when ``health()`` (asked at most every ``POLL_S`` s: a round trip to a
    scheduler) has been false (no live worker) for ``stall_timeout`` s, or, with a
    ``run_timeout`` the workers enforce, when no run has finished for ``run_timeout +
    stall_timeout`` s (the workers hang).  Finished futures arrive through a queue their
    callbacks fill, so a batch of 10 000 in flight costs O(1) per result, not a scan of all."""
    finished = queue.SimpleQueue()
    pending, submitted, nxt = {}, {}, 0
    watch = written is not None or health is not None or run_timeout is not None
    dead_since, progress, asked = None, time.time(), None
    try:
        while nxt < len(items) or pending:
            if nxt < len(items) and len(pending) < window:
                chunk = items[nxt : nxt + window - len(pending)]
                now = time.time()
                futures = submit_many(task, chunk) if submit_many else (submit(task, item) for item in chunk)
                for fut in futures:
                    submitted[nxt] = now
                    pending[fut] = nxt
                    nxt += 1
                    fut.add_done_callback(finished.put)
            done = _take_finished(finished, pending, POLL_S if watch else None)
            if done:
                progress = time.time()
            for fut in done:
                i = pending.pop(fut)
                try:
                    res = fut.result()
                except Exception as exc:  # a worker that died or could not run the task
                    res = RunResult("failed", f"worker lost: {type(exc).__name__}: {exc}", worker_lost=True)
                yield i, res
            if not done and written:
                for fut, i in list(pending.items()):
                    res = written(items[i], submitted[i])
                    if res is not None:
                        del pending[fut]
                        fut.cancel()
                        yield i, res
            now = time.time()
            stalled = None
            if health is not None and pending and (asked is None or now - asked >= POLL_S):
                asked = now
                dead_since = None if health() else (dead_since or now)
                if dead_since is not None and now - dead_since > stall_timeout:
                    stalled = f"the cluster has had no live worker for {stall_timeout:g} s (execution.stall_timeout)"
            if (
                run_timeout is not None
                and stall_timeout is not None
                and pending
                and now - progress > run_timeout + stall_timeout
            ):
                stalled = (
                    f"no run has finished for {now - progress:.0f} s, past the timeout of {run_timeout:g} s "
                    "and execution.stall_timeout: the workers hang"
                )
            if stalled:
                lost = sorted(pending.values()) + list(range(nxt, len(items)))
                for fut in pending:
                    fut.cancel()
                pending.clear()
                nxt = len(items)
                for i in lost:
                    yield i, RunResult("failed", f"{stalled}; the run did not finish")
                raise ClusterLost(
                    f"{stalled}; its {len(lost)} unfinished runs are recorded as failed. When it "
                    "is back, continue with --resume --retry-failed"
                )
    finally:
        for fut in pending:
            fut.cancel()


def _take_finished(finished, pending, timeout) -> list:
    """The futures of ``pending`` that finished: the first waited for up to ``timeout`` s (None:
    for ever), then every other already in the queue (a future taken from ``pending`` after the
    watchdog cancelled it, or on the disk, is no longer news)."""
    try:
        done = [finished.get(timeout=timeout)]
    except queue.Empty:
        return []
    while True:
        try:
            done.append(finished.get_nowait())
        except queue.Empty:
            break
    return [f for f in dict.fromkeys(done) if f in pending]
