"""Result readers for external solvers: each returns a history ``(t, y)`` or a float.

Fixed-width formats are sliced by column, never split on blanks: LS-DYNA and CalculiX write
values that touch (``5.42761E-03-6.21105E-02``).  A truncated last block (a run that died
while writing) is dropped, not misread.
"""

from __future__ import annotations

import glob
import re
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from ..registry import Options, Registry

_FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_FLOAT_RE = re.compile(_FLOAT)


class ReaderError(ValueError):
    """The file does not hold what the extract asks for."""


class ExtractOptions(Options):
    """An ``extract`` entry of a command evaluator: a file of the run folder and what to take."""

    file: str = Field(description="a file of the run folder (a glob pattern for binout)")
    value: Literal["history", "final", "max", "min", "absmax"] = Field(
        "history", description="the history itself, or a scalar taken from it"
    )


class Reader(ABC):
    """A result reader: ``read(options, run_dir)`` returns a history ``(t, y)`` or a float and
    raises :class:`ReaderError` (never another exception) for a file that does not hold what
    ``options`` ask for.  ``Options`` is its ``extract`` entry, with ``reader: Literal[name]``."""

    Options: type[ExtractOptions]

    @classmethod
    @abstractmethod
    def read(cls, options, run_dir: Path):
        """The history or scalar of ``options`` from the run folder ``run_dir``."""


#: ``evaluator.extract.<name>.reader`` -> the Reader class (this module registers the built-ins)
READERS = Registry("reader", {})


def _text(path) -> str:
    p = Path(path)
    if not p.is_file():
        raise ReaderError(f"{p.name}: no such file")
    return p.read_text(errors="replace")


def _fixed_floats(s: str, width: int) -> list[float]:
    s = s.rstrip("\n")
    out = []
    for k in range(0, len(s), width):
        f = s[k : k + width].strip()
        if f:
            out.append(_to_float(f))
    return out


def _to_float(f: str) -> float:
    f = f.strip()
    try:
        return float(f)
    except ValueError:
        # Fortran writes 1.234-100 for 1.234E-100 when the exponent has three digits
        m = re.fullmatch(r"([-+]?\d*\.\d*)([-+]\d+)", f)
        if m:
            return float(f"{m.group(1)}e{m.group(2)}")
        raise ReaderError(f"not a number: {f!r}") from None


# ---------------------------------------------------------------------------------- generic
def csv_history(path, time: str, column: str):
    import pandas as pd

    try:
        df = pd.read_csv(path)
    except FileNotFoundError:
        raise ReaderError(f"{Path(path).name}: no such file") from None
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:  # not text, not CSV
        raise ReaderError(f"{Path(path).name}: not a CSV file ({type(exc).__name__}: {exc})") from None
    for c in (time, column):
        if c not in df.columns:
            raise ReaderError(f"{Path(path).name}: no column {c!r} (columns: {', '.join(map(str, df.columns))})")
    try:
        return df[time].to_numpy(float), df[column].to_numpy(float)
    except ValueError as exc:
        raise ReaderError(f"{Path(path).name}: non-numeric values in {time!r} or {column!r} ({exc})") from None


def lsopt_history(path):
    """LS-OPT's user-defined history: two columns (time, value), blank or comment lines ignored."""
    t, y = [], []
    for line in _text(path).splitlines():
        parts = line.replace(",", " ").split()
        if len(parts) < 2 or line.lstrip().startswith(("#", "$")):
            continue
        try:
            t.append(float(parts[0]))
            y.append(float(parts[1]))
        except ValueError:
            continue
    if len(t) < 1:
        raise ReaderError(f"{Path(path).name}: no (time, value) rows")
    return np.array(t), np.array(y)


def stdout_float(path) -> float:
    """LS-OPT's user-defined response: the last number the extraction printed (read from the last
    64 KiB: a long output is not read whole)."""
    p = Path(path)
    if not p.is_file():
        raise ReaderError(f"{p.name}: no such file")
    with open(p, "rb") as fh:
        fh.seek(max(0, p.stat().st_size - 65536))
        nums = _FLOAT_RE.findall(fh.read().decode(errors="replace"))
    if not nums:
        raise ReaderError(f"{Path(path).name}: no number printed")
    return float(nums[-1])


# ---------------------------------------------------------------------------------- LS-DYNA ASCII
_NODOUT_HEAD = re.compile(r"n o d a l\s+p r i n t\s+o u t\s+f o r\s+t i m e\s+s t e p.*\(\s*at time\s+(\S+)\s*\)")


def lsdyna_nodout(path, node: int, component: str):
    """nodout (ASCII): blocks ``n o d a l   p r i n t   o u t ... ( at time t )``, a column line
    (``nodal point  x-disp  y-disp ...`` or ``... x-rot ...``), then rows of an I10 id and E12
    values.  ``component`` names a column (``x_disp``, ``x-disp``, ``z_accl``, ``y_rot`` ...)."""
    want = component.replace("_", "-").lower()
    lines = _text(path).splitlines()
    t, y = [], []
    i = 0
    while i < len(lines):
        m = _NODOUT_HEAD.search(lines[i])
        if not m:
            i += 1
            continue
        time = _to_float(m.group(1))
        j = i + 1
        while j < len(lines) and "nodal point" not in lines[j]:
            j += 1
        if j >= len(lines):
            break  # truncated after a header
        cols = _nodout_columns(lines[j])
        j += 1
        found = None
        while j < len(lines) and lines[j].strip() and not _NODOUT_HEAD.search(lines[j]):
            row = lines[j]
            if row[:10].strip().isdigit() and int(row[:10]) == node:
                vals = _fixed_floats(row[10:], 12)
                # a row cut short by a run that died while writing has fewer fields: dropped
                if want in cols and len(vals) == len(cols):
                    found = vals[cols.index(want)]
            j += 1
        if found is not None:
            t.append(time)
            y.append(found)
        i = j
    if not t:
        raise ReaderError(f"{Path(path).name}: no {component!r} for node {node}")
    return np.array(t), np.array(y)


def _nodout_columns(header: str) -> list[str]:
    names = header.replace("nodal point", "").split()
    out = []
    for n in names:
        if n in ("vel", "acc", "accl") and out:  # "x-rot vel" style headers
            out[-1] = f"{out[-1]}-{n}"
        else:
            out.append(n.lower())
    return out


_RCFORC = re.compile(
    rf"(master|slave)\s+(\d+)\s+time\s*({_FLOAT})\s+x\s*({_FLOAT})\s+y\s*({_FLOAT})\s+z\s*({_FLOAT})"
    rf"(?:\s+mass\s*({_FLOAT}))?"
)


def lsdyna_rcforc(path, id: int, side: str = "master", component: str = "resultant"):
    """rcforc (ASCII): lines ``master|slave <id> time <t> x <fx> y <fy> z <fz> mass <m> ...``."""
    t, y = [], []
    for m in _RCFORC.finditer(_text(path)):
        if m.group(1) != side or int(m.group(2)) != id:
            continue
        fx, fy, fz = (float(m.group(k)) for k in (4, 5, 6))
        val = {
            "x": fx,
            "y": fy,
            "z": fz,
            "resultant": float(np.sqrt(fx * fx + fy * fy + fz * fz)),
            "mass": float(m.group(7)) if m.group(7) else np.nan,
        }[component]
        t.append(float(m.group(3)))
        y.append(val)
    if not t:
        raise ReaderError(f"{Path(path).name}: no {side} {id}")
    return np.array(t), np.array(y)


_GLSTAT_LINE = re.compile(rf"^\s*([a-z][a-z .()/_-]*?)\s*\.{{2,}}\s*({_FLOAT})\s*$")


def lsdyna_glstat(path, quantity: str):
    """glstat (ASCII): records of ``name ........ value`` lines, each starting at ``time ...``."""
    q = quantity.strip().lower()
    t, y, cur_t = [], [], None
    for line in _text(path).splitlines():
        m = _GLSTAT_LINE.match(line.lower())
        if not m:
            continue
        name, val = m.group(1).strip(), float(m.group(2))
        if name == "time":
            cur_t = val
        elif name == q and cur_t is not None:
            t.append(cur_t)
            y.append(val)
    if not t:
        raise ReaderError(f"{Path(path).name}: no {quantity!r}")
    return np.array(t), np.array(y)


def binout(pattern, category: str, variable: str, id: int | None = None):
    """LS-DYNA binout through lasso-python (optional: ``pip install --no-deps lasso-python``
    plus h5py, rich, psutil; see docs/solver.md)."""
    try:
        from lasso.dyna import Binout, lsda_py3
    except ImportError as exc:
        raise ReaderError(f"the binout reader needs lasso-python ({exc})") from None
    if not hasattr(lsda_py3.Lsda, "fw"):
        # a damaged file stops Lsda.__init__ before it sets ``fw``; its __del__ then printed a
        # traceback ("Exception ignored in ...") when collected.  With None it closes the files quietly.
        lsda_py3.Lsda.fw = None
    files = glob.glob(str(pattern))
    if not files:
        raise ReaderError(f"{Path(pattern).name}: no such file")
    try:
        b = Binout(str(pattern))
    except Exception as exc:  # lasso raises whatever a damaged file makes it meet
        raise ReaderError(f"{Path(pattern).name}: not a readable binout file ({type(exc).__name__}: {exc})") from None
    try:
        time = np.asarray(b.read(category, "time"), float)
        data = np.asarray(b.read(category, variable), float)
    except Exception as exc:
        raise ReaderError(f"binout has no {category}/{variable}: {exc}") from None
    if data.ndim == 2:
        ids = list(np.asarray(b.read(category, "ids")).ravel())
        if id is None:
            raise ReaderError(f"{category}/{variable} has several ids ({ids[:8]}...); give 'id'")
        if id not in ids:
            raise ReaderError(f"{category}/{variable}: no id {id} (ids: {ids[:8]}...)")
        data = data[:, ids.index(id)]
    return time, data


# ---------------------------------------------------------------------------------- CalculiX
_DAT_HEAD = re.compile(r"^\s*(.+?)\s+\([^)]*\)\s+for set\s+(\S+)\s+and time\s+(\S+)", re.I)
_DAT_TOTAL = re.compile(r"^\s*(total .+?)\s+\([^)]*\)\s+for set\s+(\S+)\s+and time\s+(\S+)", re.I)


def calculix_dat(path, set: str, quantity: str = "displacements", node: int | None = None, component: int = 1):
    """.dat print blocks: ``<quantity> (<components>) for set <SET> and time <t>``, a blank
    line, rows ``id v1 v2 ...`` (``total force`` blocks have no id)."""
    lines = _text(path).splitlines()
    q, st = quantity.strip().lower(), set.strip().upper()
    t, y = [], []
    i = 0
    while i < len(lines):
        m = _DAT_TOTAL.match(lines[i]) or _DAT_HEAD.match(lines[i])
        if not (m and m.group(1).strip().lower() == q and m.group(2).upper() == st):
            i += 1
            continue
        time = _to_float(m.group(3))
        j = i + 1
        while j < len(lines) and not lines[j].strip():
            j += 1
        value = None
        while j < len(lines) and lines[j].strip():
            nums = _FLOAT_RE.findall(lines[j])
            if q.startswith("total"):
                vals = nums
            else:
                if node is not None and (not nums or int(float(nums[0])) != node):
                    j += 1
                    continue
                vals = nums[1:]
                if node is None and value is not None:
                    j += 1
                    continue
            if len(vals) >= component:
                value = float(vals[component - 1])
            j += 1
        if value is not None:
            t.append(time)
            y.append(value)
        i = j
    if not t:
        what = f"node {node}" if node is not None else "a row"
        raise ReaderError(f"{Path(path).name}: no {quantity!r} block for set {set} with {what}")
    return np.array(t), np.array(y)


def calculix_frd(path, node: int, block: str = "DISP", component: int = 1):
    """.frd (ASCII): ``100CL`` step records (time in columns 13-24), a ``-4  <BLOCK>`` header,
    ``-1`` rows of an I10 node id and E12.5 values (touching), ``-3`` ends a block."""
    lines = _text(path).splitlines()
    t, y = [], []
    time, in_block, value = None, False, None
    for line in lines:
        if line.startswith("  100C"):
            time = _to_float(line[12:24])
        elif line.startswith(" -4"):
            in_block = line[3:].split()[0].upper() == block.upper() if line[3:].split() else False
            value = None
        elif in_block and line.startswith(" -1"):
            if int(line[3:13]) == node:
                vals = _fixed_floats(line[13:], 12)
                if len(vals) >= component:
                    value = vals[component - 1]
        elif in_block and line.startswith(" -3"):
            in_block = False
            if value is not None and time is not None:
                t.append(time)
                y.append(value)
    if not t:
        raise ReaderError(f"{Path(path).name}: no {block} block with node {node}")
    return np.array(t), np.array(y)


# ---------------------------------------------------------------------------------- the registered readers
class CSVExtract(ExtractOptions):
    reader: Literal["csv"]
    time: str = Field("time", description="the time column")
    column: str = Field(description="the column read as the history")


@READERS.register("csv")
class CSVReader(Reader):
    Options = CSVExtract

    @classmethod
    def read(cls, ex, run_dir):
        return csv_history(Path(run_dir) / ex.file, ex.time, ex.column)


class LSOPTHistoryExtract(ExtractOptions):
    reader: Literal["lsopt_history"]


@READERS.register("lsopt_history")
class LSOPTHistoryReader(Reader):
    Options = LSOPTHistoryExtract

    @classmethod
    def read(cls, ex, run_dir):
        return lsopt_history(Path(run_dir) / ex.file)


class StdoutFloatExtract(Options):
    reader: Literal["stdout_float"]
    file: str = Field("stdout.txt", description="the last number printed in this file")


@READERS.register("stdout_float")
class StdoutFloatReader(Reader):
    Options = StdoutFloatExtract

    @classmethod
    def read(cls, ex, run_dir):
        return stdout_float(Path(run_dir) / ex.file)


class NodoutExtract(ExtractOptions):
    reader: Literal["lsdyna_nodout"]
    file: str = Field("nodout", description="the ASCII nodout file")
    node: int = Field(description="node id")
    component: str = Field(description="a column of nodout, e.g. x_disp, z_vel, y_rot, x_accl")


@READERS.register("lsdyna_nodout")
class NodoutReader(Reader):
    Options = NodoutExtract

    @classmethod
    def read(cls, ex, run_dir):
        return lsdyna_nodout(Path(run_dir) / ex.file, ex.node, ex.component)


class RcforcExtract(ExtractOptions):
    reader: Literal["lsdyna_rcforc"]
    file: str = Field("rcforc", description="the ASCII rcforc file")
    id: int = Field(description="contact interface id")
    side: Literal["master", "slave"] = Field("master", description="which side's force")
    component: Literal["x", "y", "z", "mass", "resultant"] = Field("resultant", description="force component")


@READERS.register("lsdyna_rcforc")
class RcforcReader(Reader):
    Options = RcforcExtract

    @classmethod
    def read(cls, ex, run_dir):
        return lsdyna_rcforc(Path(run_dir) / ex.file, ex.id, ex.side, ex.component)


class GlstatExtract(ExtractOptions):
    reader: Literal["lsdyna_glstat"]
    file: str = Field("glstat", description="the ASCII glstat file")
    quantity: str = Field(description="e.g. 'kinetic energy', 'internal energy', 'total energy'")


@READERS.register("lsdyna_glstat")
class GlstatReader(Reader):
    Options = GlstatExtract

    @classmethod
    def read(cls, ex, run_dir):
        return lsdyna_glstat(Path(run_dir) / ex.file, ex.quantity)


class BinoutExtract(ExtractOptions):
    reader: Literal["binout"]
    file: str = Field("binout*", description="the binout file(s), a glob")
    category: str = Field(description="e.g. nodout, rcforc, glstat")
    variable: str = Field(description="e.g. x_displacement, x_force, kinetic_energy")
    id: int | None = Field(None, description="the entity id (node, interface, ...); default the first")


@READERS.register("binout")
class BinoutReader(Reader):
    Options = BinoutExtract

    @classmethod
    def read(cls, ex, run_dir):
        return binout(Path(run_dir) / ex.file, ex.category, ex.variable, ex.id)


class CalculixDatExtract(ExtractOptions):
    reader: Literal["calculix_dat"]
    set: str = Field(description="the node or element set of the *NODE PRINT / *EL PRINT block")
    quantity: str = Field("displacements", description="block name: displacements, forces, total force, stresses, ...")
    node: int | None = Field(None, description="node or element id (default: the first row)")
    component: int = Field(1, ge=1, description="1-based column after the id")


@READERS.register("calculix_dat")
class CalculixDatReader(Reader):
    Options = CalculixDatExtract

    @classmethod
    def read(cls, ex, run_dir):
        return calculix_dat(Path(run_dir) / ex.file, ex.set, ex.quantity, ex.node, ex.component)


class CalculixFrdExtract(ExtractOptions):
    reader: Literal["calculix_frd"]
    block: str = Field("DISP", description="nodal result block name, e.g. DISP, STRESS")
    node: int = Field(description="node id")
    component: int = Field(1, ge=1, description="1-based component of the block (1: x)")


@READERS.register("calculix_frd")
class CalculixFrdReader(Reader):
    Options = CalculixFrdExtract

    @classmethod
    def read(cls, ex, run_dir):
        return calculix_frd(Path(run_dir) / ex.file, ex.node, ex.block, ex.component)
