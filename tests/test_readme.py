"""The README's two commands are the ones CI runs on a clean clone (in a fresh .venv)."""
from conftest import ROOT


def test_ci_runs_the_readme_commands():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "bash tools/install-and-test.sh" in readme and "bash tools/install-and-test.sh" in ci
    run_cmd = ".venv/bin/neckopt run studies/headneck/twin-apf-3.yaml"
    assert run_cmd in readme and run_cmd in ci
    assert "python3 -m venv .venv && .venv/bin/pip install -e ." in readme
    assert '"$PY" -m venv .venv' in (ROOT / "tools" / "install-and-test.sh").read_text()
