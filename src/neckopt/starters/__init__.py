"""``neckopt init``: a commented starter study for an evaluator, with the files it needs beside it
(``command``: an LS-DYNA-style deck with ``*PARAMETER`` cards, a stand-in solver and target
curves; ``python``: the function's module; ``headneck``: target curves).  Each starter passes
``neckopt check`` and runs as written."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from ..errors import NeckoptError

HERE = Path(__file__).parent
KINDS = ("command", "python", "headneck")
STUDY = "study.yaml"  # the starter's study, written under the name asked for


def files(kind: str) -> list[Path]:
    """The starter's files: its study first, then what it reads."""
    folder = HERE / kind
    return [folder / STUDY] + sorted(
        p
        for p in folder.iterdir()
        if p.is_file() and p.name != STUDY and not p.name.startswith(".") and p.suffix != ".pyc"
    )


def study_name(path: Path, default: str) -> str:
    """A study name from the file's stem (``results/NAME`` is its output folder)."""
    name = re.sub(r"[^A-Za-z0-9._-]+", "-", path.stem).strip("-._")
    return name if re.match(r"^[A-Za-z0-9]", name) else default


def write(kind: str, path) -> list[Path]:
    """Write the ``kind`` starter study to ``path`` and its files beside it; nothing is written
    if any of them exists already.  Returns the paths written."""
    if kind not in KINDS:
        raise NeckoptError(f"no starter for evaluator {kind!r}; choose from {', '.join(KINDS)}")
    path = Path(path)
    if path.suffix not in (".yaml", ".yml"):
        raise NeckoptError(f"{path}: a study file ends in .yaml")
    sources = files(kind)
    targets = [path] + [path.parent / src.name for src in sources[1:]]
    taken = [str(t) for t in targets if t.exists()]
    if taken:
        raise NeckoptError(
            f"{', '.join(taken)} already exist{'s' * (len(taken) == 1)}; nothing was written "
            "(give another FILE, in an empty folder)"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    text = sources[0].read_text(encoding="utf-8")
    default = re.search(r"^name: (\S+)$", text, re.M).group(1)
    path.write_text(
        re.sub(r"^name: \S+$", f"name: {study_name(path, default)}", text, count=1, flags=re.M), encoding="utf-8"
    )
    for src, dst in zip(sources[1:], targets[1:]):
        shutil.copyfile(src, dst)
        if src.read_bytes().startswith(b"#!"):  # the stand-in solver: a program the study runs
            dst.chmod(dst.stat().st_mode | 0o111)
    return targets
