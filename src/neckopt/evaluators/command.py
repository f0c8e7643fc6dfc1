"""The ``command`` evaluator: an external solver driven by input-deck templates (docs/keywords.md).

Per run, in ``<output>/runs/<run>/``: templates are copied with ``<<NAME>>`` / ``<<NAME:FORMAT>>``
replaced (LS-OPT's tags; FORMAT is a Python format spec whose width is a hard limit, so a value
that does not fit LS-DYNA's 10-column field is an error, never a shifted card) and LS-DYNA
``*PARAMETER`` values whose names match are rewritten in place; ``pre``, ``command`` and
``post`` run as argument lists (never a shell) with a timeout, stdout/stderr to files; success is
judged (exit code, required files and texts, forbidden texts — CalculiX exits 0 on a missing
input and on a singular model); results are read by the ``extract`` readers and checked against
sanity bounds.  A finished run writes ``neckopt-run.json``; on ``--resume`` a folder whose record
matches the inputs is read again instead of re-run, any other leftover folder is cleaned first.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np

from ..fileio import digest, hash_text, write_json_atomic
from . import readers
from .base import Evaluator, RunResult
from .templates import TAG, TemplateError, check_format, fill, parameter_card_names, rewrite_parameter_cards

_PRESETS = {
    "calculix": {"forbid": ["*ERROR"]},
    "lsdyna": {"require": ["N o r m a l    t e r m i n a t i o n"], "forbid": ["E r r o r    t e r m i n a t i o n"]},
}
RECORD = "neckopt-run.json"
_RUNNING: set = set()  # the solver processes this process has started and not yet reaped
_RUNNING_LOCK = threading.Lock()


class CommandEvaluator(Evaluator):
    uses_run_dirs = True

    def __init__(self, settings, base_dir, constants=None, timeout=None):
        super().__init__(settings, base_dir, constants, settings.timeout or timeout)
        self.templates = {Path(f): _template_path(Path(base_dir), f, settings.allow_outside) for f in settings.files}
        self.copies = {Path(f): _template_path(Path(base_dir), f, settings.allow_outside) for f in settings.copy_}
        sc = settings.success
        preset = _PRESETS.get(sc.preset, {})
        self.require = list(sc.require) + preset.get("require", [])
        self.forbid = list(sc.forbid) + preset.get("forbid", [])

    # ------------------------------------------------------------------ checks before any run
    @classmethod
    def check(cls, settings, base_dir, names=()):
        problems = []
        base = Path(base_dir)
        for key, attr in (("files", "files"), ("copy", "copy_")):
            for i, f in enumerate(getattr(settings, attr)):
                try:
                    p = _template_path(base, f, settings.allow_outside)
                except TemplateError as exc:
                    problems.append(((key, i), str(exc)))
                    continue
                if not p.is_file():
                    problems.append(((key, i), f"no such file: {f} (relative to the study file's folder)"))
                elif key == "files":
                    tags = list(TAG.finditer(p.read_text(errors="replace")))
                    for name in sorted({m.group(1) for m in tags} - set(names)):
                        problems.append(
                            (
                                (key, i),
                                f"{f}: <<{name}>> names no parameter or constant; known: {', '.join(sorted(names))}",
                            )
                        )
                    for m in tags:
                        try:
                            check_format(m.group(2), m.group(1))
                        except TemplateError as exc:
                            problems.append(((key, i), f"{f}: {exc}"))
                    if settings.parameter_cards:
                        try:
                            parameter_card_names(p.read_text(errors="replace"), names)
                        except TemplateError as exc:
                            problems.append(((key, i), f"{f}: {exc}"))
        for key, argv in (
            [("command", settings.command)]
            + [(("pre", i), a) for i, a in enumerate(settings.pre)]
            + [(("post", i), a) for i, a in enumerate(settings.post)]
        ):
            path = (key,) if isinstance(key, str) else key
            if not argv:
                problems.append((path, "an empty argument list"))
                continue
            for a in argv:
                for name in {m.group(1) for m in TAG.finditer(a)} - set(names):
                    problems.append((path, f"<<{name}>> names no parameter or constant"))
            exe = argv[0]
            if (
                "<<" not in exe
                and shutil.which(exe, path=os.environ.get("PATH")) is None
                and not (base / exe).is_file()
            ):
                problems.append(
                    (path + (0,) if isinstance(path, tuple) else (path, 0), f"program {exe!r} not found on PATH")
                )
        if not settings.allow_outside:  # what a run reads stays inside its run folder
            paths = [(("extract", name, "file"), ex.file) for name, ex in settings.extract.items()]
            paths += [
                (("success", key, i), f)
                for key in ("files", "search")
                for i, f in enumerate(getattr(settings.success, key))
            ]
            for path, f in paths:
                if not _inside_run_folder(f):
                    problems.append(
                        (
                            path,
                            f"{f!r} is not a file of the run folder (absolute, or through '..'); "
                            "set allow_outside: true to read it",
                        )
                    )
        for name in settings.bounds:
            if name not in settings.extract:
                problems.append(
                    (
                        ("bounds", name),
                        f"bounds for {name!r}, which is no extract; extracts: {', '.join(settings.extract)}",
                    )
                )
        return problems

    @classmethod
    def inputs(cls, settings, base_dir):
        """The templates and the copied files (not the solver program)."""
        out = {}
        for kind, attr in (("template", "files"), ("file", "copy_")):
            for f in getattr(settings, attr):
                try:
                    out[f"the {kind} {f}"] = digest(_template_path(Path(base_dir), f, settings.allow_outside))
                except TemplateError:
                    out[f"the {kind} {f}"] = "missing"
        return out

    # ------------------------------------------------------------------ running
    def abort(self):
        """Kill the solver processes still running in this process (the study is interrupted)."""
        with _RUNNING_LOCK:
            procs = list(_RUNNING)
        for proc in procs:
            _kill(proc)

    def evaluate(self, designs, run_dirs=None):
        if run_dirs is None:
            raise ValueError("the command evaluator needs run folders")
        return [self.run_one(d, Path(rd)) for d, rd in zip(designs, run_dirs)]

    def run_one(self, design: dict, run_dir: Path) -> RunResult:
        values = {**self.constants, **design}
        t0 = time.perf_counter()
        key = _inputs_key(values, self.settings)
        record = run_dir / RECORD
        if record.is_file():
            try:
                rec = json.loads(record.read_text())
            except (OSError, json.JSONDecodeError):
                rec = {}
            if rec.get("inputs") == key and rec.get("status") == "ok":
                res = self._read_results(run_dir)  # reuse a finished solver run
                res.wall_time = float(rec.get("wall_time", 0.0))
                res.message = (res.message + "; " if res.message else "") + "reused the finished run folder"
                return res
        if run_dir.exists():
            shutil.rmtree(run_dir)  # half-written: clean and run again
        run_dir.mkdir(parents=True)
        try:
            self._prepare(run_dir, values)
        except (TemplateError, OSError) as exc:
            return RunResult("failed", f"preparing the inputs: {exc}", wall_time=time.perf_counter() - t0)
        steps = (
            [("pre%d" % (i + 1), a) for i, a in enumerate(self.settings.pre)]
            + [("", self.settings.command)]
            + [("post%d" % (i + 1), a) for i, a in enumerate(self.settings.post)]
        )
        deadline = None if self.timeout is None else time.monotonic() + self.timeout
        notes = []
        for label, argv in steps:
            status, message = self._run_step(label, argv, values, run_dir, deadline)
            notes += _cap_outputs(run_dir, label, self.settings.max_output_mb)
            if status != "ok":
                return RunResult(status, "; ".join([message] + notes), wall_time=time.perf_counter() - t0)
        res = self._judge(run_dir)
        if res.ok:
            res = self._read_results(run_dir)
        res.wall_time = time.perf_counter() - t0
        res.message = "; ".join(m for m in [res.message] + notes if m)
        if res.ok:
            write_json_atomic(record, {"inputs": key, "status": "ok", "wall_time": res.wall_time})
        return res

    def _prepare(self, run_dir: Path, values: dict):
        for rel, src in self.templates.items():
            try:
                text = fill(src.read_text(errors="replace"), values)
                if self.settings.parameter_cards:
                    text = rewrite_parameter_cards(text, values)
            except TemplateError as exc:
                raise TemplateError(f"{rel}: {exc}") from None
            (run_dir / _dest_name(rel)).write_text(text)
        for rel, src in self.copies.items():
            shutil.copyfile(src, run_dir / _dest_name(rel))

    def _run_step(self, label, argv, values, run_dir, deadline):
        try:
            args = [fill(a, values) for a in argv]
        except TemplateError as exc:
            return "failed", str(exc)
        exe = args[0]
        if not shutil.which(exe) and (Path(self.base_dir) / exe).is_file():
            args[0] = str((Path(self.base_dir) / exe).resolve())
        env = {**os.environ, "OMP_NUM_THREADS": "1", **self.settings.env}
        prefix = f"{label}." if label else ""
        remaining = None if deadline is None else max(0.0, deadline - time.monotonic())
        with open(run_dir / f"{prefix}stdout.txt", "wb") as out, open(run_dir / f"{prefix}stderr.txt", "wb") as err:
            try:
                proc = subprocess.Popen(
                    args, cwd=run_dir, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=env, start_new_session=True
                )
            except OSError as exc:
                return "failed", f"{label or 'command'}: cannot start {exe!r}: {exc}"
            with _RUNNING_LOCK:
                _RUNNING.add(proc)
            try:
                rc = proc.wait(timeout=remaining)
            except subprocess.TimeoutExpired:
                _kill(proc)
                return "timeout", (
                    f"{label or 'command'} {exe!r} exceeded the timeout of {self.timeout:g} s and was killed"
                )
            finally:
                with _RUNNING_LOCK:
                    _RUNNING.discard(proc)
        if rc < 0:
            return "failed", f"{label or 'command'} {exe!r} was killed by signal {-rc} ({_signame(-rc)})"
        if not label and rc not in self.settings.success.exit_codes:
            return (
                "failed",
                f"{exe!r} exited with status {rc} (expected {self.settings.success.exit_codes})"
                + _first_error(run_dir, self.settings.success.search),
            )
        if label and rc != 0:
            return "failed", f"{label} {exe!r} exited with status {rc}" + _first_error(run_dir, [f"{prefix}stderr.txt"])
        return "ok", ""

    def _judge(self, run_dir: Path) -> RunResult:
        sc = self.settings.success
        for f in sc.files:
            p = run_dir / f
            if not p.is_file() or p.stat().st_size == 0:
                return RunResult(
                    "failed", f"expected output {f} is missing or empty" + _first_error(run_dir, sc.search)
                )
        found = {f: search_file(run_dir / f, self.forbid + self.require) for f in sc.search}
        for bad in self.forbid:
            for f, hits in found.items():
                if bad in hits:
                    return RunResult("failed", f"{f}: {hits[bad]}")
        for good in self.require:
            if not any(good in hits for hits in found.values()):
                return RunResult("failed", f"required text {good!r} not found in {', '.join(sc.search)}")
        return RunResult("ok")

    def _read_results(self, run_dir: Path) -> RunResult:
        scalars, histories = {}, {}
        for name, ex in self.settings.extract.items():
            try:
                value = _read(ex, run_dir)
            except readers.ReaderError as exc:
                return RunResult("failed", f"extract {name!r}: {exc}")
            if isinstance(value, tuple) and ex.value != "history":
                value = _reduce(value[1], ex.value)
            arr = np.atleast_1d(value[1] if isinstance(value, tuple) else value)
            if not np.all(np.isfinite(arr)):
                return RunResult("failed", f"extract {name!r} has non-finite values")
            lo_hi = self.settings.bounds.get(name)  # checked on what the study receives
            if lo_hi is not None and (arr.min() < lo_hi[0] or arr.max() > lo_hi[1]):
                bad = arr.min() if arr.min() < lo_hi[0] else arr.max()
                return RunResult(
                    "failed", f"extract {name!r} = {bad:.6g} is outside its sanity bounds [{lo_hi[0]:g}, {lo_hi[1]:g}]"
                )
            if isinstance(value, tuple):
                histories[name] = value
            else:
                scalars[name] = float(value)
        return RunResult("ok", "", scalars, histories)


def unread_parameters(study) -> list[tuple[tuple, str]]:
    """``[(key path, message)]`` for each parameter that no case's solver is given: in no
    template's ``<<NAME>>`` or ``*PARAMETER`` card, no argument of ``command``, ``pre`` or
    ``post``, no dependent variable given there, and no expression of the study (responses,
    composites).  Judged only when every case runs a ``command`` evaluator whose templates
    can be read (what cannot be read is the evaluator check's to report)."""
    s = study.spec
    if not study.cases or any(c.evaluator.type != "command" for c in study.cases):
        return []
    from ..expressions import ExpressionError, compiled

    names = set(s.parameters) | set(s.constants) | set(s.dependent)
    reached, unfilled = set(), set()
    try:
        for case in study.cases:
            settings = case.evaluator
            for f in settings.files:
                path = _template_path(Path(study.base_dir), f, settings.allow_outside)
                text = path.read_text(errors="replace")
                reached |= {m.group(1) for m in TAG.finditer(text)}
                if settings.parameter_cards:
                    reached |= parameter_card_names(text, names)
            for argv in [settings.command, *settings.pre, *settings.post]:
                reached |= {m.group(1) for a in argv for m in TAG.finditer(a)}
            unfilled |= {
                v[1:-1] for v in _strings(settings.model_dump(mode="python")) if v.startswith("{") and v.endswith("}")
            }
        read_by = {n: compiled(t).names for n, t in s.dependent.items()}
        expressions = [r.expression for c in study.cases for r in c.responses.values() if r.expression is not None]
        for text in [*expressions, *s.composites.values()]:
            reached |= compiled(text).names
    except (OSError, TemplateError, ExpressionError):
        return []
    while True:  # a dependent variable the solver is given carries what it reads
        more = set().union(*(read_by[d] for d in reached & set(read_by))) - reached
        if not more:
            break
        reached |= more
    out = []
    for name in s.parameters:
        if name in reached:
            continue
        hint = (
            (
                f'; a placeholder "{{{name}}}" is not filled in a command evaluator\'s settings: write '
                f"<<{name}>> in a template or in command, pre or post"
            )
            if name in unfilled
            else ""
        )
        out.append(
            (
                ("parameters", name),
                f"{name} reaches no solver input: no template holds <<{name}>> "
                f"or a *PARAMETER card of it, no argument of command, pre or post names it, and no "
                f"dependent variable given to the solver reads it; every run would compute the same "
                f"model whatever {name} is" + hint,
            )
        )
    return out


def _strings(obj):
    if isinstance(obj, str):
        yield obj
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from _strings(v)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            yield from _strings(v)


def _read(ex, run_dir: Path):
    return readers.READERS.get(ex.reader).read(ex, run_dir)


def _reduce(y, op):
    return float({"final": y[-1], "max": np.max(y), "min": np.min(y), "absmax": np.max(np.abs(y))}[op])


def _template_path(base: Path, f: str, allow_outside: bool) -> Path:
    p = (base / f).resolve()
    if not allow_outside and base.resolve() not in p.parents:
        raise TemplateError(f"{f} lies outside the study file's folder; set allow_outside: true to use it")
    return p


def _dest_name(rel: Path) -> str:
    """Where a template lands in the run folder: its file name (never a path that could escape)."""
    return rel.name


def _inputs_key(values: dict, settings) -> str:
    payload = json.dumps(
        {
            "values": {k: (float(v).hex() if isinstance(v, float) else v) for k, v in sorted(values.items())},
            "settings": settings.model_dump(mode="json"),
        },
        sort_keys=True,
        default=str,
    )
    return hash_text(payload)


def _kill(proc):
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        proc.kill()
    proc.wait()


def _signame(sig):
    try:
        return signal.Signals(sig).name
    except ValueError:
        return "unknown"


def _first_error(run_dir: Path, files) -> str:
    for f in files:
        hit = search_file(run_dir / f, ["error"], case=False).get("error")
        if hit:
            return f"; {f}: {hit}"
    return ""


CHUNK = 1 << 20


def search_file(path: Path, needles, case: bool = True) -> dict:
    """``{needle: the first line holding it (at most 200 characters)}`` for the ``needles`` found in
    the file, read in chunks of 1 MiB: a solver's output of hundreds of MB is searched in bounded
    memory.  A missing file holds nothing."""
    needles = [n for n in needles if n]
    if not needles:
        return {}
    keys = {n: (n if case else n.lower()).encode() for n in needles}
    overlap = max(len(k) for k in keys.values()) + 400
    found, tail = {}, b""
    try:
        with open(path, "rb") as fh:
            while len(found) < len(keys):
                chunk = fh.read(CHUNK)
                if not chunk:
                    break
                buf = tail + chunk
                hay = buf if case else buf.lower()
                for n, k in keys.items():
                    at = hay.find(k) if n not in found else -1
                    if at >= 0:
                        start = buf.rfind(b"\n", 0, at) + 1
                        end = buf.find(b"\n", at)
                        found[n] = buf[start : end if end >= 0 else len(buf)].decode(errors="replace").strip()[:200]
                tail = buf[-overlap:]
    except OSError:
        return found
    return found


def _cap_outputs(run_dir: Path, label: str, max_mb: float) -> list[str]:
    """Keep at most the last ``max_mb`` MB of a step's stdout and stderr (the end of a solver's
    output says how it ended); returns a note per file cut."""
    notes, cap = [], int(max_mb * 1e6)
    for name in (f"{label}.stdout.txt", f"{label}.stderr.txt") if label else ("stdout.txt", "stderr.txt"):
        p = run_dir / name
        try:
            size = p.stat().st_size
        except OSError:
            continue
        if size <= cap:
            continue
        tmp = p.with_name(f".{name}.tail")
        with open(p, "rb") as src, open(tmp, "wb") as dst:
            src.seek(size - cap)
            shutil.copyfileobj(src, dst, CHUNK)
        os.replace(tmp, p)
        notes.append(f"{name} held {size / 1e6:.0f} MB; its last {max_mb:g} MB are kept (max_output_mb)")
    return notes


def _inside_run_folder(f: str) -> bool:
    p = Path(f)
    return not p.is_absolute() and ".." not in p.parts
