"""The ``command`` evaluator: an external solver driven by input-deck templates (DESIGN.md §5).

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

import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np

from . import readers
from .base import Evaluator, RunResult, digest

_TAG = re.compile(r"<<\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?::([^<\n]*?))?>>")
_PRESETS = {"calculix": {"forbid": ["*ERROR"]},
            "lsdyna": {"require": ["N o r m a l    t e r m i n a t i o n"],
                       "forbid": ["E r r o r    t e r m i n a t i o n"]}}
RECORD = "neckopt-run.json"


class TemplateError(ValueError):
    """A placeholder that cannot be filled (unknown name, value wider than its field)."""


def fill(text: str, values: dict) -> str:
    """Replace ``<<NAME>>`` and ``<<NAME:FORMAT>>`` in ``text``."""
    def sub(m):
        name, spec = m.group(1), m.group(2)
        if name not in values:
            raise TemplateError(f"<<{name}>> names no parameter or constant")
        return format_value(values[name], spec, name)
    return _TAG.sub(sub, text)


def format_value(value, spec: str | None, name: str = "") -> str:
    if spec is None or spec == "":
        return repr(float(value)) if isinstance(value, float) else str(value)
    try:
        out = format(value, spec)
    except (ValueError, TypeError) as exc:
        raise TemplateError(f"<<{name}:{spec}>>: {exc}") from None
    width = re.match(r"^(?:.?[<>=^])?[-+ ]?[#0]?(\d+)", spec)
    if width and len(out) > int(width.group(1)):
        raise TemplateError(f"<<{name}:{spec}>>: {value!r} takes {len(out)} characters, more than its field of "
                            f"{width.group(1)}")
    return out


def rewrite_parameter_cards(text: str, values: dict) -> str:
    """Rewrite the values of LS-DYNA ``*PARAMETER`` cards whose names match (case-insensitive),
    keeping fixed 10-column fields (type letter R/I/C and name in one field, value in the next,
    up to four pairs a line) or free-format comma cards."""
    lower = {k.lower(): v for k, v in values.items()}
    out, in_block = [], False
    for line in text.splitlines(keepends=True):
        stripped = line.strip()
        if stripped.startswith("*"):
            in_block = stripped.upper().split()[0].rstrip(",") in ("*PARAMETER", "*PARAMETER_LOCAL")
            out.append(line)
            continue
        if not in_block or stripped.startswith("$") or not stripped:
            out.append(line)
            continue
        out.append(_rewrite_card(line, lower))
    return "".join(out)


def _rewrite_card(line: str, values: dict) -> str:
    body, nl = (line[:-1], "\n") if line.endswith("\n") else (line, "")
    if "," in body:                                    # free format: R name, value, R name, value
        parts = body.split(",")
        for k in range(0, len(parts) - 1, 2):
            typ, name = _type_and_name(parts[k])
            if name.lower() in values:
                parts[k + 1] = " " + _fit(values[name.lower()], typ, 20, name)
        return ",".join(parts) + nl
    fields = [body[k:k + 10] for k in range(0, max(len(body), 10), 10)]
    for k in range(0, len(fields) - 1, 2):
        typ, name = _type_and_name(fields[k])
        if name.lower() in values:
            fields[k + 1] = _fit(values[name.lower()], typ, 10, name).rjust(10)
    return "".join(fields).rstrip() + nl


def _type_and_name(field: str):
    f = field.strip()
    if len(f) > 1 and f[0].upper() in "RIC" and (f[1] == " " or len(f.split()) == 2):
        return f[0].upper(), f[1:].strip()
    if f[:1].upper() in "RIC" and len(f) > 1:
        return f[0].upper(), f[1:].strip()
    return "R", f


def _fit(value, typ: str, width: int, name: str) -> str:
    if typ == "I":
        if float(value) != int(float(value)):
            raise TemplateError(f"*PARAMETER I {name}: {value} is not an integer")
        s = str(int(float(value)))
    else:
        v = float(value)
        s = repr(v) if len(repr(v)) <= width else None     # exact when it fits, else the most digits that do
        for digits in range(width, 0, -1) if s is None else ():
            cand = f"{v:.{digits}g}"
            if len(cand) <= width:
                s = cand
                break
        if s is None:
            raise TemplateError(f"*PARAMETER {name}: {value} does not fit {width} characters")
    if len(s) > width:
        raise TemplateError(f"*PARAMETER {name}: {value} does not fit {width} characters")
    return s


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
                    for name in sorted({m.group(1) for m in _TAG.finditer(p.read_text(errors="replace"))} - set(names)):
                        problems.append(((key, i), f"{f}: <<{name}>> names no parameter or constant; "
                                                   f"known: {', '.join(sorted(names))}"))
        for key, argv in [("command", settings.command)] + [(("pre", i), a) for i, a in enumerate(settings.pre)] + \
                         [(("post", i), a) for i, a in enumerate(settings.post)]:
            path = (key,) if isinstance(key, str) else key
            if not argv:
                problems.append((path, "an empty argument list"))
                continue
            for a in argv:
                for name in {m.group(1) for m in _TAG.finditer(a)} - set(names):
                    problems.append((path, f"<<{name}>> names no parameter or constant"))
            exe = argv[0]
            if "<<" not in exe and shutil.which(exe, path=os.environ.get("PATH")) is None and \
                    not (base / exe).is_file():
                problems.append((path + (0,) if isinstance(path, tuple) else (path, 0),
                                 f"program {exe!r} not found on PATH"))
        for name in settings.bounds:
            if name not in settings.extract:
                problems.append((("bounds", name), f"bounds for {name!r}, which is no extract; extracts: "
                                                   f"{', '.join(settings.extract)}"))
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
                res = self._read_results(run_dir)           # reuse a finished solver run
                res.wall_time = float(rec.get("wall_time", 0.0))
                res.message = (res.message + "; " if res.message else "") + "reused the finished run folder"
                return res
        if run_dir.exists():
            shutil.rmtree(run_dir)                           # half-written: clean and run again
        run_dir.mkdir(parents=True)
        try:
            self._prepare(run_dir, values)
        except (TemplateError, OSError) as exc:
            return RunResult("failed", f"preparing the inputs: {exc}", wall_time=time.perf_counter() - t0)
        steps = [("pre%d" % (i + 1), a) for i, a in enumerate(self.settings.pre)] + [("", self.settings.command)] + \
                [("post%d" % (i + 1), a) for i, a in enumerate(self.settings.post)]
        deadline = None if self.timeout is None else time.monotonic() + self.timeout
        for label, argv in steps:
            status, message = self._run_step(label, argv, values, run_dir, deadline)
            if status != "ok":
                return RunResult(status, message, wall_time=time.perf_counter() - t0)
        res = self._judge(run_dir)
        if res.ok:
            res = self._read_results(run_dir)
        res.wall_time = time.perf_counter() - t0
        if res.ok:
            _write_json(record, {"inputs": key, "status": "ok", "wall_time": res.wall_time})
        return res

    def _prepare(self, run_dir: Path, values: dict):
        for rel, src in self.templates.items():
            text = fill(src.read_text(errors="replace"), values)
            if self.settings.parameter_cards:
                text = rewrite_parameter_cards(text, values)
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
                proc = subprocess.Popen(args, cwd=run_dir, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=env,
                                        start_new_session=True)
            except OSError as exc:
                return "failed", f"{label or 'command'}: cannot start {exe!r}: {exc}"
            try:
                rc = proc.wait(timeout=remaining)
            except subprocess.TimeoutExpired:
                _kill(proc)
                return "timeout", f"{label or 'command'} {exe!r} exceeded the timeout of {self.timeout:g} s and was killed"
        if rc < 0:
            return "failed", f"{label or 'command'} {exe!r} was killed by signal {-rc} ({_signame(-rc)})"
        if not label and rc not in self.settings.success.exit_codes:
            return "failed", f"{exe!r} exited with status {rc} (expected {self.settings.success.exit_codes})" + \
                _first_error(run_dir, self.settings.success.search)
        if label and rc != 0:
            return "failed", f"{label} {exe!r} exited with status {rc}" + _first_error(run_dir, [f"{prefix}stderr.txt"])
        return "ok", ""

    def _judge(self, run_dir: Path) -> RunResult:
        sc = self.settings.success
        for f in sc.files:
            p = run_dir / f
            if not p.is_file() or p.stat().st_size == 0:
                return RunResult("failed", f"expected output {f} is missing or empty" + _first_error(run_dir, sc.search))
        texts = {f: (run_dir / f).read_text(errors="replace") for f in sc.search if (run_dir / f).is_file()}
        for bad in self.forbid:
            for f, text in texts.items():
                if bad in text:
                    line = next(ln.strip() for ln in text.splitlines() if bad in ln)
                    return RunResult("failed", f"{f}: {line[:200]}")
        for good in self.require:
            if not any(good in text for text in texts.values()):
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
            lo_hi = self.settings.bounds.get(name)      # checked on what the study receives
            if lo_hi is not None and (arr.min() < lo_hi[0] or arr.max() > lo_hi[1]):
                bad = arr.min() if arr.min() < lo_hi[0] else arr.max()
                return RunResult("failed", f"extract {name!r} = {bad:.6g} is outside its sanity bounds "
                                           f"[{lo_hi[0]:g}, {lo_hi[1]:g}]")
            if isinstance(value, tuple):
                histories[name] = value
            else:
                scalars[name] = float(value)
        return RunResult("ok", "", scalars, histories)


def _read(ex, run_dir: Path):
    f = run_dir / ex.file
    r = ex.reader
    if r == "csv":
        return readers.csv_history(f, ex.time, ex.column)
    if r == "lsopt_history":
        return readers.lsopt_history(f)
    if r == "stdout_float":
        return readers.stdout_float(f)
    if r == "lsdyna_nodout":
        return readers.lsdyna_nodout(f, ex.node, ex.component)
    if r == "lsdyna_rcforc":
        return readers.lsdyna_rcforc(f, ex.id, ex.side, ex.component)
    if r == "lsdyna_glstat":
        return readers.lsdyna_glstat(f, ex.quantity)
    if r == "binout":
        return readers.binout(f, ex.category, ex.variable, ex.id)
    if r == "calculix_dat":
        return readers.calculix_dat(f, ex.set, ex.quantity, ex.node, ex.component)
    if r == "calculix_frd":
        return readers.calculix_frd(f, ex.node, ex.block, ex.component)
    raise readers.ReaderError(f"unknown reader {r!r}")  # pragma: no cover - the schema admits the above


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
    payload = json.dumps({"values": {k: (float(v).hex() if isinstance(v, float) else v) for k, v in sorted(values.items())},
                          "settings": settings.model_dump(mode="json")}, sort_keys=True, default=str)
    return hashlib.sha256(payload.encode()).hexdigest()


def _write_json(path: Path, obj):
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj))
    os.replace(tmp, path)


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
        p = run_dir / f
        if p.is_file():
            for line in p.read_text(errors="replace").splitlines():
                if "error" in line.lower():
                    return f"; {f}: {line.strip()[:200]}"
    return ""
