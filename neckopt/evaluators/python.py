"""The ``python`` evaluator: ``module:function(params, **options)``.

The function returns ``{"scalars": {name: float}, "histories": {name: (t, y)}}``; it may raise,
which makes the run ``failed`` with the exception as the reason.  The study file's folder comes
first on the import path.  With ``batch: true`` it takes a list of parameter dicts and returns a
list of such results.
"""
from __future__ import annotations

import importlib
import inspect
import sys
import threading
import time
import traceback

from .base import Evaluator, RunResult, as_history, digest, substitute

_IMPORT_LOCK = threading.Lock()


def _import(spec: str, base_dir):
    module_name, func_name = spec.split(":")
    with _IMPORT_LOCK:
        path = str(base_dir)
        if path not in sys.path:
            sys.path.insert(0, path)
        module = importlib.import_module(module_name)
    func = getattr(module, func_name, None)
    if func is None or not callable(func):
        raise AttributeError(f"module {module_name!r} has no function {func_name!r}")
    return func


class PythonEvaluator(Evaluator):
    def __init__(self, settings, base_dir, constants=None, timeout=None):
        super().__init__(settings, base_dir, constants, timeout)
        self.func = _import(settings.function, base_dir)
        self.vectorised = bool(settings.batch)

    @classmethod
    def check(cls, settings, base_dir, names=()):
        try:
            _import(settings.function, base_dir)
        except Exception as exc:  # the user's module failing to import is a study error
            return [(("function",), f"cannot import {settings.function!r}: {type(exc).__name__}: {exc}")]
        return []

    @classmethod
    def inputs(cls, settings, base_dir):
        """The source file of the function's module (not of what it imports)."""
        try:
            source = inspect.getsourcefile(_import(settings.function, base_dir))
        except (TypeError, OSError, ImportError, AttributeError):
            return {}
        module = settings.function.split(":")[0]
        return {f"the module {module}": digest(source)} if source else {}

    def evaluate(self, designs, run_dirs=None):
        values = [{**self.constants, **d} for d in designs]
        if self.vectorised:
            t0 = time.perf_counter()
            try:
                outs = self.func(values, **self.settings.options)   # per-design placeholders are in `values`
                if len(outs) != len(designs):
                    raise ValueError(f"batch function returned {len(outs)} results for {len(designs)} designs")
            except Exception as exc:
                msg = _reason(exc)
                return [RunResult("failed", msg, wall_time=time.perf_counter() - t0) for _ in designs]
            wall = (time.perf_counter() - t0) / max(len(designs), 1)
            return [_convert(o, wall) for o in outs]
        results = []
        for v in values:
            t0 = time.perf_counter()
            try:
                out = self.func(v, **substitute(self.settings.options, v))
            except Exception as exc:
                results.append(RunResult("failed", _reason(exc), wall_time=time.perf_counter() - t0))
                continue
            results.append(_convert(out, time.perf_counter() - t0))
        return results


def _reason(exc: Exception) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {tb[-1].filename.rsplit('/', 1)[-1]}:{tb[-1].lineno})" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _convert(out, wall) -> RunResult:
    if not isinstance(out, dict) or not set(out) <= {"scalars", "histories"}:
        return RunResult("failed", "the function must return a dict with 'scalars' and/or 'histories'", wall_time=wall)
    try:
        scalars = {str(k): float(v) for k, v in (out.get("scalars") or {}).items()}
        histories = {str(k): as_history(v) for k, v in (out.get("histories") or {}).items()}
    except (TypeError, ValueError) as exc:
        return RunResult("failed", f"malformed result: {exc}", wall_time=wall)
    return RunResult("ok", "", scalars, histories, wall)
