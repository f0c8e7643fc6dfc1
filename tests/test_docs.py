"""What docs/ says is true: every Python example of the plug-in guide runs, and the plug-in it
registers works in a study."""
import re
import subprocess
import sys
import textwrap
from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_every_example_of_the_plugin_guide_runs_and_its_plugin_works_in_a_study(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / "plugins.md").read_text(), re.S)
    assert len(blocks) == 7                     # one per axis
    study = tmp_path / "s.yaml"
    study.write_text(textwrap.dedent("""\
        name: plugins
        parameters: {x1: {lower: 0, upper: 1}, x2: {lower: 0, upper: 1}}
        evaluator: {type: python, function: "neckopt.examples.analytic:branin"}
        responses: {f: {scalar: f}}
        objective: {terms: [{type: squared, response: f}]}
        strategy: {type: srsm, surface: mean, design: corners, optimizer: slsqp, iterations: 2}
        execution: {backend: serial}
        analysis: {report: false}
        """))
    script = "\n".join(blocks) + textwrap.dedent(f"""
        import neckopt
        res = neckopt.run_study({str(study)!r}, output={str(tmp_path / 'out')!r})
        assert res.summary["evaluations"] >= 5, res.summary
        text = (open({str(study)!r}).read().replace("type: srsm", "type: grid_line").replace("iterations: 2", "iterations: 4")
                .replace("surface: mean, design: corners, optimizer: slsqp, ", ""))   # keys grid_line does not use
        open("grid.yaml", "w").write(text)
        grid = neckopt.run_study("grid.yaml", output="grid-out")
        assert grid.summary["evaluations"] == 4 and grid.stop_reason == "4 of 4 runs succeeded", grid.summary
        print("ok", res.summary["evaluations"])
        """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0 and r.stdout.startswith("ok"), r.stderr


def test_the_validation_page_shows_what_neckopt_validate_prints(capsys):
    """docs/validation.md's score table is the output of ``neckopt validate``, to the digit."""
    from neckopt.cli import main
    assert main(["validate"]) == 0
    printed = capsys.readouterr().out.strip()
    page = (DOCS / "validation.md").read_text()
    shown = page.split("    neckopt validate\n\n", 1)[1].split("\n\n", 1)[0].strip()
    assert shown == printed
    assert "| validation |" in printed and "| calibration |" in printed


def test_the_keyword_reference_is_what_the_schema_says():
    """docs/keywords.md is generated from the study schema; regenerate it with
    ``python -m neckopt.study.keywords > docs/keywords.md`` after changing a key."""
    from neckopt.study import keywords
    assert (DOCS / "keywords.md").read_text() == keywords.markdown(), \
        "docs/keywords.md is out of date: python -m neckopt.study.keywords > docs/keywords.md"


def test_every_study_key_has_a_one_line_meaning():
    from neckopt.study import json_schema, keywords
    missing = [key for key, _, _, meaning in keywords.rows(json_schema()) if not meaning]
    assert not missing, missing
