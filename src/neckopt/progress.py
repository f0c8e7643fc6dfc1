"""What a running study says about itself: the lines of the terminal, of a batch job's log and of
``neckopt.log`` in its output folder — one wording for all three.

The strategies send events (``ctx.progress``): ``iteration`` (starts; ``of`` iterations at most),
``run`` (finished; status, objective, wall time), ``reused`` (a stored run a resumed study takes
from its store, once), ``iteration_done`` (predicted, computed, design change), ``end_game`` and
``warning`` (a ``message``: a variable that changed no response).
"""

from __future__ import annotations

import math
import platform
import sys
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

LOG_NAME = "neckopt.log"


class Tally:
    """Runs, failures and the best feasible objective seen so far; ``reused``: how many of the
    runs a resumed study took from its store."""

    def __init__(self):
        self.runs = self.failed = self.reused = 0
        self.best = math.inf

    def update(self, ev):
        if ev.get("event") not in ("run", "reused"):
            return
        self.runs += 1
        self.reused += ev["event"] == "reused"
        self.failed += ev["status"] != "ok"
        if ev["status"] == "ok" and ev["violation"] <= 1e-6:
            self.best = min(self.best, ev["objective"])


def runs_text(tally: Tally) -> str:
    """``runs 24 (1 failed)``, ``runs 24 (1 failed, 20 reused)`` after a resume."""
    reused = f", {tally.reused} reused" if tally.reused else ""
    return f"runs {tally.runs} ({tally.failed} failed{reused})"


def best_text(tally: Tally, sep: str = ", ") -> str:
    """``best 0.0123`` and ``sep``, or nothing before a feasible run has finished."""
    return f"best {tally.best:.4g}{sep}" if math.isfinite(tally.best) else ""


def postfix(tally: Tally) -> str:
    """What a progress bar shows beside it: ``runs 24, failed 1, best 0.0123``."""
    return f"runs {tally.runs}, failed {tally.failed}" + (f", {best_text(tally, '')}" if best_text(tally) else "")


def resumed_line(reused: int, new: int) -> str:
    """What a resumed study did with its store: ``resumed: 71 runs reused from the store, 0 new runs``."""
    return f"resumed: {reused} run{'s' * (reused != 1)} reused from the store, {new} new run{'s' * (new != 1)}"


def first_line(message) -> str:
    return str(message or "").strip().splitlines()[0] if str(message or "").strip() else ""


def run_line(ev) -> str:
    """``run 12 (iteration 3, design): ok, 0.41 s, objective 0.0123``; a failure's first line."""
    head = f"run {ev['run']} (iteration {ev['iteration']}, {ev['role']}): {ev['status']}"
    if ev.get("wall_time") is not None:
        head += f", {ev['wall_time']:.3g} s"
    if ev["status"] == "ok":
        return (
            head
            + f", objective {ev['objective']:.6g}"
            + (f", violation {ev['violation']:.3g}" if ev.get("violation", 0) > 1e-6 else "")
        )
    return head + (f": {first_line(ev.get('message'))}" if first_line(ev.get("message")) else "")


def iteration_line(ev, tally: Tally) -> str:
    """The line of a finished iteration (several objectives: its front's note instead)."""
    head = f"iteration {ev['iteration']}: {runs_text(tally)}"
    if "hypervolume" in ev or "samples_note" in ev:  # a front, or Monte Carlo samples: nothing predicted
        return f"{head}; {ev.get('note') or ev.get('samples_note')}"
    best = "" if ev.get("reliability") else best_text(tally)  # reliability-based: no run's value says
    return (
        f"{head}, predicted {ev['predicted']:.4g}, computed {ev['computed']:.4g}, {best}"
        f"design change {ev['design_change']:.3g}" + (f"; {ev['note']}" if ev.get("note") else "")
    )


def lines_of(ev, tally: Tally, runs: bool = True) -> list[str]:
    """The lines an event makes (after ``tally.update(ev)``)."""
    kind = ev.get("event")
    if kind == "run":
        return [run_line(ev)] if runs else []
    if kind == "iteration_done":
        return [iteration_line(ev, tally)]
    if kind in ("end_game", "global_phase"):
        return [f"iteration {ev['iteration']}: {ev['note']}"]
    if kind == "warning":
        return [f"warning: {ev['message']}"]
    return []


class StudyLog:
    """``neckopt.log`` of an output folder: the command line and versions when a session starts,
    then every run (a failure with its first line), every iteration and the end, each with a UTC
    timestamp.  Appended to on ``--resume``; each line is flushed as it is written."""

    def __init__(self, folder, study, resume: bool = False):
        self.path = Path(folder) / LOG_NAME
        self.tally = Tally()
        self._lock = threading.Lock()
        self._fh = open(self.path, "a", encoding="utf-8")
        import numpy
        import scipy

        from . import __version__

        self.write(f"{'resumed' if resume else 'started'}: {' '.join(sys.argv) or 'python'}")
        self.write(
            f"study {study.spec.name} (seed {study.spec.seed}) from {study.path}; neckopt {__version__}, "
            f"Python {platform.python_version()}, numpy {numpy.__version__}, scipy {scipy.__version__}, "
            f"{platform.system()} {platform.machine()}"
        )

    def write(self, line: str):
        stamp = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S")
        with self._lock:
            self._fh.write(f"{stamp} {line}\n")
            self._fh.flush()

    def __call__(self, ev):
        self.tally.update(ev)
        for line in lines_of(ev, self.tally):
            self.write(line)

    def close(self, state: str, reason: str):
        self.write(f"{state}: {reason}")
        self._fh.close()


class Heartbeat:
    """In a batch job (no terminal), a line at least every ``every_s`` seconds while runs are in
    flight, so that a Slurm log shows life: ``still running: 14 runs (1 failed), best …``."""

    def __init__(self, tally: Tally, write, every_s: float = 300.0):
        self.tally, self.write, self.every_s = tally, write, every_s
        self.last = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, daemon=True, name="neckopt-heartbeat")
        self._t0 = time.monotonic()
        self._thread.start()

    def touched(self):
        self.last = time.monotonic()

    def _beat(self):
        while not self._stop.wait(min(30.0, self.every_s / 4)):
            if time.monotonic() - self.last >= self.every_s:
                try:
                    self.write(
                        f"still running: {self.tally.runs} runs ({self.tally.failed} failed), "
                        f"{best_text(self.tally)}{time.monotonic() - self._t0:.0f} s since the start"
                    )
                except (OSError, ValueError):  # the reader left (a closed pipe): stop beating
                    return
                self.touched()

    def stop(self):
        self._stop.set()


class AutoBar:
    """``run_study(..., progress=True)``: a ``tqdm.auto`` bar over the iterations (a widget in a
    notebook, text elsewhere) with the runs, failures and best objective beside it."""

    def __init__(self):
        self.tally, self.bar = Tally(), None

    def __call__(self, ev):
        from tqdm.auto import tqdm

        self.tally.update(ev)
        kind = ev.get("event")
        if kind == "iteration":
            if self.bar is None:
                self.bar = tqdm(total=ev["of"], desc="iterations", unit="it")
            self.bar.total = ev["of"]
        elif self.bar is not None and kind in ("run", "reused", "iteration_done"):
            if kind == "iteration_done":
                self.bar.update(1)
            self.bar.set_postfix_str(postfix(self.tally))

    def close(self):
        if self.bar is not None:
            self.bar.close()
