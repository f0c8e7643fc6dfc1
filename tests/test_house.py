"""The house rules a linter can check: ``ruff check`` with the rules of ``pyproject.toml``
([tool.ruff]) passes on the package, the tests, the benchmarks and the tools, and ``ruff format``
would change none of them (one layout, so a diff shows what changed, not who wrote it)."""

import importlib.util
import subprocess
import sys

import pytest

from conftest import ROOT

#: the folders the lint covers (the code a maintainer edits)
LINTED = ("src", "tests", "benchmarks", "tools")

needs_ruff = pytest.mark.skipif(
    importlib.util.find_spec("ruff") is None, reason="ruff is not installed (pip install -e '.[test]' brings it)"
)


def _ruff(*args, cwd=ROOT, command="check"):
    return subprocess.run(
        [sys.executable, "-m", "ruff", command, "--no-cache", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )


@needs_ruff
def test_ruff_finds_nothing_in_the_code_with_the_configured_rules():
    r = _ruff(*LINTED)
    assert r.returncode == 0, r.stdout + r.stderr


@needs_ruff
def test_ruff_with_the_configured_rules_reports_an_unused_import_and_a_long_line(tmp_path):
    """The lint above is not vacuous: the same configuration flags a planted mistake of each kind."""
    bad = tmp_path / "bad.py"
    bad.write_text("import os\n\nx = '" + "a" * 130 + "'\n")
    r = _ruff("--config", str(ROOT / "pyproject.toml"), str(bad), cwd=tmp_path)
    assert r.returncode == 1
    assert "F401" in r.stdout and "E501" in r.stdout, r.stdout


@needs_ruff
def test_ruff_format_would_change_no_file():
    r = _ruff("--check", *LINTED, command="format")
    assert r.returncode == 0, r.stdout + r.stderr


@needs_ruff
def test_ruff_format_check_flags_a_file_laid_out_otherwise(tmp_path):
    """The format check above is not vacuous: a file in another layout is reported."""
    bad = tmp_path / "bad.py"
    bad.write_text("x = {  'a':1 }\n")
    r = _ruff("--check", "--config", str(ROOT / "pyproject.toml"), str(bad), cwd=tmp_path, command="format")
    assert r.returncode == 1 and "bad.py" in r.stdout, r.stdout
