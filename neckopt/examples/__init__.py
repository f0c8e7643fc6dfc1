"""Example evaluators for the shipped studies: analytic benchmark functions with known optima and
a small ODE for twin parameter-identification experiments.  Each takes ``(params, **options)``
as the ``python`` evaluator calls it.  Common options: ``fail_rate`` (a deterministic share of
points raise, to test failure handling), ``delay`` (seconds of sleep per run) and ``log`` (a file
to which every finished evaluation appends its parameters)."""
from __future__ import annotations

import hashlib
import json
import os
import time


class InjectedFailure(RuntimeError):
    """Raised on purpose by ``fail_rate`` (not a bug)."""


def instrument(params: dict, fail_rate: float = 0.0, delay: float = 0.0, log: str | None = None):
    """Apply the common test options to one evaluation (call before returning a result)."""
    if delay:
        time.sleep(delay)
    payload = json.dumps({k: float(v).hex() for k, v in sorted(params.items()) if isinstance(v, (int, float))})
    if fail_rate > 0:
        u = int(hashlib.sha256(payload.encode()).hexdigest()[:12], 16) / 16 ** 12
        if u < fail_rate:
            raise InjectedFailure(f"injected failure (fail_rate {fail_rate})")
    if log:
        with open(log, "a") as f:
            f.write(payload + "\n")
            f.flush()
            os.fsync(f.fileno())
