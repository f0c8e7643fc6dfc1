import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "studies"


@pytest.fixture
def studies():
    return STUDIES


def run_cli(*args, cwd=None):
    """Run ``python -m neckopt`` in a subprocess; returns CompletedProcess."""
    import subprocess
    return subprocess.run([sys.executable, "-m", "neckopt", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


def variant(src, tmp_path, name=None, **changes):
    """A copy of study ``src`` in ``tmp_path`` with nested ``changes`` (dotted keys) applied and
    its target files made absolute."""
    import yaml
    src = Path(src)
    data = yaml.safe_load(src.read_text())
    for t in data.get("targets", {}).values():
        t["file"] = str((src.parent / t["file"]).resolve())
    for dotted, value in changes.items():
        node = data
        keys = dotted.split("__")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    if name:
        data["name"] = name
    out = tmp_path / f"{data['name']}.yaml"
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out
