"""Example evaluators for the shipped studies: analytic benchmark functions with known optima and
a small ODE for twin parameter-identification experiments.  Each takes ``(params, **options)``
as the ``python`` evaluator calls it.  Common options: ``fail_rate`` (a deterministic share of
points raise, to test failure handling), ``delay`` (seconds of sleep per run), ``log`` (a file
to which every finished evaluation appends its parameters) and ``kill_once`` (the first
evaluation of each point kills its worker process), ``fault_rate`` with ``faults`` (a
deterministic share of points misbehave, each in one of the listed ways: ``raise``, ``nan``,
``inf``, ``hang``, ``exit`` (sys.exit), ``segv`` (SIGSEGV), ``os_exit`` — for fault injection)."""

from __future__ import annotations

import hashlib
import json
import os
import time


class InjectedFailure(RuntimeError):
    """Raised on purpose by ``fail_rate`` (not a bug)."""


FAULTS = ("raise", "nan", "inf", "hang", "exit", "segv", "os_exit")


def instrument(
    params: dict,
    fail_rate: float = 0.0,
    delay: float = 0.0,
    log: str | None = None,
    kill_once: str | None = None,
    fault_rate: float = 0.0,
    faults=FAULTS,
    hang_s: float = 30.0,
):
    """Apply the common test options before one evaluation; returns the function to call once
    the result is computed (it appends the point to ``log``, the record of finished evaluations).
    ``kill_once``: a folder; the first evaluation of each point there kills its own process
    (SIGKILL), as a crashed worker would."""
    payload = json.dumps({k: float(v).hex() for k, v in sorted(params.items()) if isinstance(v, (int, float))})
    if kill_once:
        import signal

        marker = os.path.join(kill_once, hashlib.sha256(payload.encode()).hexdigest()[:16])
        if not os.path.exists(marker):
            with open(marker, "w"):
                pass
            os.kill(os.getpid(), signal.SIGKILL)
    if delay:
        time.sleep(delay)
    if fail_rate > 0:
        u = int(hashlib.sha256(payload.encode()).hexdigest()[:12], 16) / 16**12
        if u < fail_rate:
            raise InjectedFailure(f"injected failure (fail_rate {fail_rate})")

    fault = None
    if fault_rate > 0:
        h = hashlib.sha256(("fault" + payload).encode()).hexdigest()
        if int(h[:12], 16) / 16**12 < fault_rate:
            fault = list(faults)[int(h[12:20], 16) % len(faults)]
    if fault == "raise":
        raise InjectedFailure("injected fault: raise")
    if fault == "hang":
        time.sleep(hang_s)
    if fault == "exit":
        import sys

        sys.exit(3)
    if fault == "segv":
        import signal

        os.kill(os.getpid(), signal.SIGSEGV)
    if fault == "os_exit":
        os._exit(7)

    def finished(result):
        if fault in ("nan", "inf"):
            bad = float(fault)
            result = {
                **result,
                "scalars": {k: bad for k in result.get("scalars", {})},
                "histories": {k: (t, [bad] * len(y)) for k, (t, y) in result.get("histories", {}).items()},
            }
        if log:
            with open(log, "a") as f:
                f.write(payload + "\n")
                f.flush()
                os.fsync(f.fileno())
        return result

    return finished
