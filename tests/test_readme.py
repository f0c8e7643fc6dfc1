"""The README's two commands are the ones CI runs on a clean clone (in a fresh .venv); the README
stays short and leads to pages that exist."""

import re

from conftest import ROOT

README_MAX_LINES = 150


def test_ci_runs_the_readme_commands():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "bash tools/install-and-test.sh" in readme and "bash tools/install-and-test.sh" in ci
    run_cmd = ".venv/bin/neckopt run studies/headneck/twin-apf-3.yaml"
    assert run_cmd in readme and run_cmd in ci
    assert "python3 -m venv .venv && .venv/bin/pip install -e ." in readme
    assert '"$PY" -m venv .venv' in (ROOT / "tools" / "install-and-test.sh").read_text()


def test_the_readme_is_at_most_150_lines_and_quotes_no_timing():
    """Measured times go stale: they live in BENCHMARKS.md with the command that measures them."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= README_MAX_LINES
    timings = re.findall(r"\b\d+(?:[.,–-]\d+)?\s*(?:s|ms|min|minutes|seconds)\b", text)
    assert not timings, timings


def test_every_page_the_readme_names_exists_and_every_doc_page_is_named():
    text = (ROOT / "README.md").read_text()
    named = set(re.findall(r"`((?:docs/[\w./-]*)|BENCHMARKS\.md)`", text))
    missing = [p for p in named if not (ROOT / p).exists()]
    assert not missing, missing
    pages = {f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md")} | {"docs/reference/"}
    assert not pages - named, pages - named
