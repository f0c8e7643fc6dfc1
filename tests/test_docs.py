"""What docs/ says is true: every Python example of the plug-in guide runs, and the plug-in it
registers works in a study; every YAML example of the README and the task pages agrees with the
shipped study it names (an excerpt is a part of that file; a variation, put over it, passes
``check``); every command they show parses, and names files that exist and studies that pass
``check``; the other Python examples run."""

import re
import shlex
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: the pages a user reads (keywords.md is generated from the schema, plugins.md has its own test)
PAGES = [ROOT / "README.md"] + sorted(p for p in DOCS.glob("*.md") if p.name not in ("keywords.md", "plugins.md"))


def _blocks(page, lang):
    return re.findall(rf"^```{lang}\n(.*?)^```", page.read_text(), re.S | re.M)


def _within(part, whole) -> bool:
    """``part`` is ``whole`` with entries left out: mappings by key, lists as an ordered subsequence."""
    if isinstance(part, dict):
        return isinstance(whole, dict) and all(k in whole and _within(v, whole[k]) for k, v in part.items())
    if isinstance(part, list):
        if not isinstance(whole, list):
            return False
        rest = iter(whole)
        return all(any(_within(p, w) for w in rest) for p in part)
    return part == whole


YAML_EXAMPLES = [(page, block) for page in PAGES for block in _blocks(page, "yaml")]


@pytest.mark.parametrize(
    "page,block", YAML_EXAMPLES, ids=[f"{p.name}:{b.splitlines()[0][2:40]}" for p, b in YAML_EXAMPLES]
)
def test_a_yaml_example_agrees_with_the_shipped_study_it_names(page, block, monkeypatch):
    import neckopt
    from neckopt.study.yamlload import load_yaml

    head = block.splitlines()[0]
    m = re.fullmatch(r"# (studies/\S+\.yaml)(, with .+)?", head)
    assert m, (
        f"{page.name}: a YAML example starts with '# studies/X.yaml' (an excerpt) or '# studies/X.yaml, with …': {head}"
    )
    path = ROOT / m.group(1)
    shipped, _ = load_yaml(path.read_text(), str(path))
    example, _ = load_yaml(block, f"{page.name} example")
    if m.group(2) is None:
        assert _within(example, shipped), f"{page.name}: the excerpt differs from {m.group(1)}"
        return
    monkeypatch.chdir(path.parent)  # its relative files resolve as the study's do
    neckopt.load_study({**shipped, **example})  # a StudyError says what is wrong


def _commands():
    """``(page, argv)`` of every command in the pages' sh blocks and inline code spans."""
    for page in PAGES + [ROOT / "BENCHMARKS.md"]:
        text = page.read_text()
        lines = [ln for b in _blocks(page, "sh") for ln in b.splitlines()]
        lines += re.findall(r"`([^`\n]+)`", re.sub(r"^```.*?^```", "", text, flags=re.S | re.M))
        for line in lines:
            line = re.sub(r"\s+#.*$", "", line.strip())
            for part in re.split(r"\s*(?:&&|\\?\|)\s*", line):
                try:
                    argv = shlex.split(part.replace("…", "..."))
                except ValueError:  # not a command line
                    continue
                if argv and argv[0] == "time":
                    argv = argv[1:]
                if argv and argv[0] in ("neckopt", ".venv/bin/neckopt", "python", "bash"):
                    yield page, argv


COMMANDS = sorted({(p, tuple(a)) for p, a in _commands()})
PLACEHOLDER = re.compile(r"^(\[.*|.*\.\.\..*|[A-Z][A-Z_]*|[A-Z]+\.[a-z]+)$")  # STUDY, FOLDER, N, [FOLDER, FILE.k


def test_every_command_the_pages_show_parses_and_names_what_exists():
    import neckopt
    from neckopt.cli import _parser

    assert len(COMMANDS) > 40
    studies, problems = {}, []
    for page, argv in COMMANDS:
        where = f"{page.name}: {' '.join(argv)}"
        if argv[0] in ("python", "bash"):
            script = argv[1] if len(argv) > 1 and argv[1] != "-m" else None
            if script is not None and script.endswith((".py", ".sh")) and not (ROOT / script).is_file():
                problems.append(f"{where}: no {script}")
            continue
        if any(PLACEHOLDER.match(a) for a in argv[1:]):
            continue  # a usage line with placeholders
        try:
            args = _parser().parse_args(list(argv[1:]))
        except SystemExit:
            if len(argv) > 2:  # (`neckopt check` alone names the command)
                problems.append(f"{where}: does not parse")
            continue
        study = getattr(args, "study", None)
        if study is not None:
            if study not in studies:
                try:
                    neckopt.load_study(ROOT / study)
                    studies[study] = ""
                except Exception as exc:  # a missing file, a StudyError
                    studies[study] = f"{type(exc).__name__}: {exc}"
            if studies[study]:
                problems.append(f"{where}: {studies[study]}")
    assert not problems, "\n".join(problems)


def test_the_deck_excerpts_of_the_solver_page_are_the_shipped_decks():
    deck = (ROOT / "studies" / "command" / "main.k").read_text()
    blocks = _blocks(DOCS / "solver.md", "text")
    assert blocks and all(b in deck for b in blocks)


@pytest.mark.slow
@pytest.mark.timeout(600)  # a whole study with its report: minutes on a loaded 2-core machine
def test_the_python_examples_of_the_pages_run(tmp_path):
    """Run where a user runs them, in a folder with the shipped studies (results land there)."""
    (tmp_path / "studies").symlink_to(ROOT / "studies")
    blocks = [(page, b) for page in PAGES for b in _blocks(page, "python")]
    assert blocks
    for page, block in blocks:
        r = subprocess.run([sys.executable, "-c", block], capture_output=True, text=True, timeout=580, cwd=tmp_path)
        assert r.returncode == 0, f"{page.name}:\n{block}\n{r.stderr}"


@pytest.mark.slow
def test_every_example_of_the_plugin_guide_runs_and_its_plugin_works_in_a_study(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / "plugins.md").read_text(), re.S)
    assert len(blocks) == 7  # one per axis
    study = tmp_path / "s.yaml"
    study.write_text(
        textwrap.dedent("""\
        name: plugins
        parameters: {x1: {lower: 0, upper: 1}, x2: {lower: 0, upper: 1}}
        evaluator: {type: python, function: "neckopt.examples.analytic:branin"}
        responses: {f: {scalar: f}}
        objective: {terms: [{type: squared, response: f}]}
        strategy: {type: srsm, surface: mean, design: corners, optimizer: slsqp, iterations: 2}
        execution: {backend: serial}
        analysis: {report: false}
        """)
    )
    script = "\n".join(blocks) + textwrap.dedent(f"""
        import neckopt
        res = neckopt.run_study({str(study)!r}, output={str(tmp_path / "out")!r})
        assert res.summary["evaluations"] >= 5, res.summary
        text = (open({str(study)!r}).read().replace("type: srsm", "type: grid_line")
                .replace("iterations: 2", "iterations: 4")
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

    assert (DOCS / "keywords.md").read_text() == keywords.markdown(), (
        "docs/keywords.md is out of date: python -m neckopt.study.keywords > docs/keywords.md"
    )


def test_every_study_key_has_a_one_line_meaning():
    from neckopt.study import json_schema, keywords

    missing = [key for key, _, _, meaning in keywords.rows(json_schema()) if not meaning]
    assert not missing, missing
