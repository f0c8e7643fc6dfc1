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


#: the longest function a reader should meet, in lines (docstring included)
LONGEST_FUNCTION = 120


def _functions_longer_than(limit, files):
    """(file, line, function, length) of every function longer than ``limit`` lines."""
    import ast

    long = []
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > limit:
                    long.append((path.name, node.lineno, node.name, lines))
    return long


def test_no_function_of_the_package_is_longer_than_120_lines():
    """The head-neck kernel included: its time loop and its equations are named parts, which
    numba inlines (``inline="always"``)."""
    files = sorted((ROOT / "src").rglob("*.py"))
    assert len(files) > 50
    assert _functions_longer_than(LONGEST_FUNCTION, files) == []


def test_the_function_length_check_finds_a_long_function(tmp_path):
    """The check above is not vacuous: a planted 121-line function is found, a 120-line one not."""
    (tmp_path / "long.py").write_text("def f():\n" + "    x = 1\n" * 120)
    (tmp_path / "short.py").write_text("def g():\n" + "    x = 1\n" * 119)
    found = _functions_longer_than(LONGEST_FUNCTION, sorted(tmp_path.glob("*.py")))
    assert found == [("long.py", 1, "f", 121)]
