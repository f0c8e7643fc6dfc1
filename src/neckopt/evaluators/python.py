"""The ``python`` evaluator: ``module:function(params, **options)``.

The function returns ``{"scalars": {name: float}, "histories": {name: (t, y)}}``; it may raise,
which makes the run ``failed`` with the exception as the reason.  The study file's folder comes
first on the import path.  With ``batch: true`` it takes a list of parameter dicts and returns a
list of such results.
"""

from __future__ import annotations

import ast
import contextlib
import functools
import importlib
import importlib.machinery
import importlib.util
import inspect
import os
import sys
import threading
import time
import traceback
import uuid
from pathlib import Path

from ..fileio import digest
from ..placeholders import substitute
from .base import Evaluator, RunResult, SettingsError, as_history

_IMPORT_LOCK = threading.Lock()
_SESSIONS: dict[str, object] = {}  # a driver's evaluator (its token) -> its function, in a worker process
_SESSIONS_KEPT = 16  # the latest evaluators' functions a long-lived worker keeps
_STAMPS: dict[str, tuple] = {}  # a module's file -> (file, mtime_ns, size) when imported from a study folder


def _import(spec: str, base_dir):
    """``module:function`` with the study's folder first on the import path.  Modules imported
    from that folder are imported again when their files changed since, or when a module of the
    same name came from another study's folder (one process running several studies: a notebook)."""
    module_name, func_name = spec.split(":")
    folder = Path(base_dir).resolve()
    with _IMPORT_LOCK:
        path = str(base_dir)
        if path in sys.path:
            sys.path.remove(path)
        sys.path.insert(0, path)
        _forget_stale(module_name, folder)
        module = importlib.import_module(module_name)
        for m in _modules_under(folder).values():
            _STAMPS[m.__file__] = _stamp(m)
    func = getattr(module, func_name, None)
    if func is None or not callable(func):
        raise AttributeError(f"module {module_name!r} has no function {func_name!r}")
    return func


def _stamp(module) -> tuple:
    return _stamp_file(getattr(module, "__file__", None))


def _stamp_file(f) -> tuple:
    try:
        st = os.stat(f)
    except (OSError, TypeError):
        return ()
    return f, st.st_mtime_ns, st.st_size


def _modules_under(folder: Path) -> dict:
    """The imported modules whose files lie under ``folder``: the user's, not neckopt's own nor
    an environment's (a virtualenv may sit inside a study's folder)."""
    keep_out = (Path(sys.prefix), Path(sys.base_prefix), Path(__file__).parents[1])
    return {
        name: m
        for name, m in list(sys.modules.items())
        if name != "__main__" and _inside(m, folder) and not any(_inside(m, k) for k in keep_out)
    }


def _inside(module, folder) -> bool:
    """``module``'s file lies under ``folder`` (symbolic links resolved)."""
    return _inside_file(getattr(module, "__file__", None), folder)


def _inside_file(f, folder) -> bool:
    return bool(f) and _realpath(f).startswith(_realpath(str(folder)) + os.sep)


@functools.lru_cache(maxsize=None)
def _realpath(f: str) -> str:
    return os.path.realpath(f)


def _forget_stale(module_name: str, folder: Path):
    """Drop from ``sys.modules`` what must be imported again from ``folder``, and the ``.pyc`` of
    every file there that changed since it was imported: a ``.pyc`` is trusted on its source's
    mtime in whole seconds and its size, so an edit of the same size within the second would
    otherwise bring the old code back — also for a module that another folder's module of the
    same name has since pushed out of ``sys.modules`` (one notebook, two studies)."""
    top = module_name.split(".")[0]
    cached = sys.modules.get(module_name)
    elsewhere = (
        cached is not None
        and importlib.machinery.PathFinder.find_spec(top, [str(folder)]) is not None
        and not _inside(cached, folder)
    )
    local = _modules_under(folder)
    changed = {f for f, stamp in _STAMPS.items() if _inside_file(f, folder) and _stamp_file(f) != stamp}
    if elsewhere or changed or any(_STAMPS.get(m.__file__) != _stamp(m) for m in local.values()):
        for name in list(sys.modules):
            if name in local or (elsewhere and (name == top or name.startswith(top + "."))):
                del sys.modules[name]
        for f in changed | {m.__file__ for m in local.values()}:
            with contextlib.suppress(OSError, NotImplementedError):  # no .pyc; no cache tag
                os.remove(importlib.util.cache_from_source(f))
            _STAMPS.pop(f, None)  # stamped again when imported again
        importlib.invalidate_caches()


def _local_sources(module: str, root: Path) -> list[Path]:
    """The source files of ``module`` and of the modules it imports (statically, by its
    ``import`` statements, transitively) that lie under ``root``; sorted."""
    found, todo = {}, [module]
    while todo:
        name = todo.pop()
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            continue
        origin = Path(spec.origin).resolve() if spec is not None and spec.origin else None
        if origin is None or origin.suffix != ".py" or root not in origin.parents or origin in found.values():
            continue
        found[name] = origin
        package = name if origin.name == "__init__.py" else name.rpartition(".")[0]
        try:
            tree = ast.parse(origin.read_text())
        except (OSError, SyntaxError, ValueError):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                todo += [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                try:
                    base = (
                        importlib.util.resolve_name("." * node.level + (node.module or ""), package)
                        if node.level
                        else node.module
                    )
                except (ImportError, ValueError):
                    continue
                todo += [base] + [f"{base}.{a.name}" for a in node.names if a.name != "*"]
    return sorted(found.values())


class PythonEvaluator(Evaluator):
    def __init__(self, settings, base_dir, constants=None, timeout=None):
        super().__init__(settings, base_dir, constants, timeout)
        try:
            self.func = _import(settings.function, base_dir)
        except Exception as exc:  # the user's module failing to import is a study error
            raise SettingsError(
                ("function",), f"cannot import {settings.function!r}: {type(exc).__name__}: {exc}"
            ) from None
        self.vectorised = bool(settings.batch)
        self.session = uuid.uuid4().hex  # this evaluator, as the workers it is sent to know it

    def __getstate__(self):
        """Pickled without the function: a worker imports it again from the study's folder, once
        per evaluator (Dask unpickles it with each task; the import's check of the study's
        modules for edits took 10-25 ms, most of a worker's time on short runs)."""
        return {k: v for k, v in self.__dict__.items() if k != "func"}

    def __setstate__(self, state):
        self.__dict__.update(state)
        func = _SESSIONS.get(self.session)
        if func is None:
            func = _import(self.settings.function, self.base_dir)
            _SESSIONS[self.session] = func
            for old in list(_SESSIONS)[:-_SESSIONS_KEPT]:
                _SESSIONS.pop(old, None)
        self.func = func

    @classmethod
    def check(cls, settings, base_dir, names=()):
        """The function is found without running any of the module's code (``neckopt check``
        executes nothing): its module's source file on the import path, the study's folder
        first, and a top-level definition of the name in it."""
        problem = find_function(settings.function, base_dir)
        return [(("function",), problem)] if problem else []

    @classmethod
    def inputs(cls, settings, base_dir):
        """The source of the function's module and of the modules it imports, transitively, from
        its own folder tree (its top-level package, or the folder of a top-level module)."""
        try:
            source = inspect.getsourcefile(_import(settings.function, base_dir))
        except (TypeError, OSError, ImportError, AttributeError):
            return {}
        module = settings.function.split(":")[0]
        if not source:
            return {}
        root = Path(source).resolve().parents[max(module.count(".") - 1, 0)]
        # the key names the module only, as before local imports were hashed too
        return {f"the module {module}": digest(*_local_sources(module, root))}

    def evaluate(self, designs, run_dirs=None):
        values = [{**self.constants, **d} for d in designs]
        if self.vectorised:
            t0 = time.perf_counter()
            try:
                outs = self.func(values, **self.settings.options)  # per-design placeholders are in `values`
                if len(outs) != len(designs):
                    raise ValueError(f"batch function returned {len(outs)} results for {len(designs)} designs")
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # sys.exit() in the function is its failure, not the study's end
                msg = _reason(exc)
                return [RunResult("failed", msg, wall_time=time.perf_counter() - t0) for _ in designs]
            wall = (time.perf_counter() - t0) / max(len(designs), 1)
            return [_convert(o, wall) for o in outs]
        results = []
        for v in values:
            t0 = time.perf_counter()
            try:
                out = self.func(v, **substitute(self.settings.options, v))
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # sys.exit() in the function is its failure, not the study's end
                results.append(RunResult("failed", _reason(exc), wall_time=time.perf_counter() - t0))
                continue
            results.append(_convert(out, time.perf_counter() - t0))
        return results


def find_function(spec: str, base_dir) -> str | None:
    """Why ``module:function`` cannot be found by reading the source (``None`` if it can):
    the module's file is located as the import system would (the study folder first), without
    importing it or its packages, and parsed for a top-level name ``function``."""
    module, func = spec.split(":")
    path = [str(base_dir)] + sys.path
    source = None
    for i, part in enumerate(module.split(".")):
        try:
            found = importlib.machinery.PathFinder.find_spec(part, path)
            if found is None and i == 0:  # an installed package (an editable install has its own
                found = importlib.util.find_spec(part)  # finder); a top-level lookup runs no code
        except (ImportError, ValueError):
            found = None
        if found is None:
            where = "the study file's folder and the Python path" if i == 0 else "its package"
            return f"cannot find the module {'.'.join(module.split('.')[: i + 1])!r} (searched {where})"
        path = list(found.submodule_search_locations or [])
        source = found.origin
    if not source or not source.endswith(".py"):
        return None  # a compiled module: its names cannot be read without importing it
    try:
        tree = ast.parse(Path(source).read_text(encoding="utf-8"), source)
    except (OSError, SyntaxError, ValueError, UnicodeDecodeError) as exc:
        return f"cannot read {source}: {type(exc).__name__}: {exc}"
    defined = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            if any(a.name == "*" for a in node.names):
                return None  # a star import may bring it
            defined |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            defined |= {n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)}
    if func in defined or "__getattr__" in defined:
        return None
    return f"the module {module!r} ({source}) defines no function {func!r}"


def _reason(exc: BaseException) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {tb[-1].filename.rsplit('/', 1)[-1]}:{tb[-1].lineno})" if tb else ""
    if isinstance(exc, SystemExit):
        return f"the function called sys.exit({exc.code!r}){where}"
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
