"""Table-driven: malformed study files give exit 2 and ``FILE:LINE: key: message``, never a traceback."""
import re
import textwrap

import pytest

from neckopt.cli import main

BASE = textwrap.dedent("""\
    name: base
    seed: 3
    parameters:
      k:  {lower: 500.0, upper: 3000.0}
      c:  {lower: 5.0, upper: 50.0, start: 20.0}
      k3: {lower: 0.0, upper: 2.0e6}
    constants: {gain: 2.0}
    evaluator:
      type: python
      function: "neckopt.examples.oscillator:simulate"
      options: {}
    responses:
      disp: {history: disp}
      disp_max: {scalar: disp_max}
    targets:
      truth: {file: target.csv, time: time}
    objective:
      terms:
        - {type: curve_mse, response: disp, target: truth.disp}
    constraints:
      - {response: disp_max, upper: 1.0}
    strategy:
      type: srsm
      iterations: 3
    execution: {jobs: 1}
    """)

# (id, old text, new text, expected dotted key in the message, expected line or None, message fragment)
CASES = [
    ("unknown top-level key", "seed: 3", "seed: 3\nsed: 4", "sed", 3, "unknown key"),
    ("unknown parameter key", "{lower: 5.0, upper: 50.0, start: 20.0}", "{lower: 5.0, uper: 50.0}", "parameters.c.uper", 5, "unknown key"),
    ("wrong type", "lower: 500.0", "lower: abc", "parameters.k.lower", 4, "number"),
    ("inverted bounds", "{lower: 500.0, upper: 3000.0}", "{lower: 3000.0, upper: 500.0}", "parameters.k", 4, "greater than lower"),
    ("start outside bounds", "start: 20.0", "start: 90.0", "parameters.c", 5, "within"),
    ("range too wide", "start: 20.0", "range: 100.0", "parameters.c", 5, "must not exceed"),
    ("missing evaluator", "evaluator:\n  type: python\n  function: \"neckopt.examples.oscillator:simulate\"\n  options: {}\n", "", "evaluator", None, "required"),
    ("unknown evaluator type", "type: python", "type: lsdyna", "evaluator.type", 9, "unknown type 'lsdyna'"),
    ("duplicate key", "seed: 3", "seed: 3\nseed: 4", "seed", 3, "duplicate key 'seed' (first at line 2)"),
    ("YAML 1.1 boolean", "options: {}", "batch: yes\n  options: {}", "evaluator.batch", 11, "YAML 1.1"),
    ("bad placeholder", "options: {}", "options: {gain: \"{k\"}", "evaluator.options.gain", 11, "bad placeholder"),
    ("unknown placeholder", "options: {}", "options: {gain: \"{nope}\"}", "evaluator.options.gain", 11, "names no parameter"),
    ("missing target file", "file: target.csv", "file: missing.csv", "targets.truth.file", 16, "not found"),
    ("missing target column", "target: truth.disp", "target: truth.velocity", "objective.terms[0].target", 19, "column 'velocity'"),
    ("missing time column", "time: time}", "time: t}", "targets.truth.time", 16, "time column 't'"),
    ("term on unknown response", "response: disp, target", "response: dsip, target", "objective.terms[0].response", 19, "unknown response"),
    ("curve_mse on a scalar", "response: disp, target", "response: disp_max, target", "objective.terms[0].response", 19, "history response"),
    ("constraint on a history", "{response: disp_max, upper: 1.0}", "{response: disp, upper: 1.0}", "constraints[0].response", 21, "scalar"),
    ("constraint without bound", "{response: disp_max, upper: 1.0}", "{response: disp_max}", "constraints[0]", 21, "needs 'lower'"),
    ("unknown design", "iterations: 3", "iterations: 3\n  design: optimal", "strategy.design", 25, "d_optimal"),
    ("points below minimum", "iterations: 3", "iterations: 3\n  points: 1", "strategy.points", 25, ""),
    ("points a full factorial cannot meet", "iterations: 3", "iterations: 3\n  design: full_factorial\n  points: 10",
     "strategy.points", 26, "makes 27 points; 'points: 10' cannot be met"),
    ("points a Koshal design cannot meet", "iterations: 3", "iterations: 3\n  design: koshal\n  points: 10",
     "strategy.points", 26, "koshal design of 3 parameters for a linear surface makes 4 points"),
    ("function not in its module", "oscillator:simulate", "oscillator:nothing", "evaluator.function", 10,
     "defines no function 'nothing'"),
    ("module not found", "neckopt.examples.oscillator:simulate", "nowhere.oscillator:simulate", "evaluator.function", 10,
     "cannot find the module 'nowhere'"),
    ("function without module", "\"neckopt.examples.oscillator:simulate\"", "simulate", "evaluator.function", 10, "pattern"),
    ("history and scalar together", "disp: {history: disp}", "disp: {history: disp, scalar: x}", "responses.disp", 13, "exactly one"),
    ("from a scalar", "disp_max: {scalar: disp_max}", "disp_max: {scalar: disp_max}\n  peak: {from: disp_max, op: max}", "responses.peak.from", 15, "history"),
    ("window on a direct response", "disp_max: {scalar: disp_max}", "disp_max: {scalar: disp_max, t_max: 0.1}", "responses.disp_max", 14, "only with 'from'"),
    ("jobs zero", "execution: {jobs: 1}", "execution: {jobs: 0}", "execution.jobs", 25, "greater than or equal to 1"),
    ("negative seed", "seed: 3", "seed: -1", "seed", 2, "greater than or equal to 0"),
    ("bad parameter name", "  k3: {", "  3k: {", "parameters.3k", 6, "pattern"),
    ("name escaping the output folder", "name: base", "name: ../evil", "name", 1, "pattern"),
    ("two terms with one name", "    - {type: curve_mse, response: disp, target: truth.disp}",
     "    - {type: curve_mse, response: disp, target: truth.disp}\n    - {type: curve_mse, response: disp, target: truth.disp}",
     "objective.terms[1]", 20, "distinct"),
    ("YAML syntax error", "  disp: {history: disp}", "  disp: {history: disp\n", "", None, "YAML syntax error"),
    ("unknown term type", "type: curve_mse", "type: rating", "objective.terms[0].type", 19, "unknown type 'rating'"),
    ("NaN bound of a constraint", "{response: disp_max, upper: 1.0}", "{response: disp_max, upper: .nan}",
     "constraints[0].upper", 21, "not a finite number"),
    ("infinite parameter bound", "{lower: 500.0, upper: 3000.0}", "{lower: -.inf, upper: 3000.0}", "parameters.k.lower", 4,
     "not a finite number"),
    ("infinite weight", "target: truth.disp}", "target: truth.disp, weight: .inf}", "objective.terms[0].weight", 19,
     "not a finite number"),
    ("NaN in the function's options", "options: {}", "options: {gain: .nan}", "evaluator.options.gain", 11,
     "not a finite number"),
    ("vanishing range", "start: 20.0", "range: 1.0e-300", "parameters.c", 5, "must be at least 1e-06 of upper - lower"),
    ("huge bounds", "{lower: 0.0, upper: 2.0e6}", "{lower: 0.0, upper: 1.0e300}", "parameters.k3", 6, "rescale"),
    ("huge weight", "target: truth.disp}", "target: truth.disp, weight: 1.0e20}", "objective.terms[0].weight", 19,
     "less than or equal to 1000000000000"),
    ("unknown YAML tag", "seed: 3", "seed: !foo 3", "seed", 2, "the tag !foo is not allowed"),
    ("python tag", "seed: 3", "seed: !!python/name:os.system 3", "seed", 2, "the tag !!python/name:os.system"),
    ("a key of another strategy", "  iterations: 3", "  iterations: 3\n  sampler: cmaes", "strategy", 22,
     "strategy 'srsm' does not use sampler"),
    ("a global phase on sequential", "  type: srsm", "  type: sequential\n  global_iterations: 2", "strategy", 22,
     "does not use global_iterations"),
    ("float tag on text", "seed: 3", "seed: !!float abc", "seed", 2, "cannot read 'abc' as float"),
    ("self-referencing anchor", "seed: 3", "seed: 3\nloop: &a [*a]", "loop[0]", 3, "contains it"),
    ("NUL character", "seed: 3", "seed: 3\x00", "", 2, "control character '\\x00'"),
    ("Kriging options on a linear surface", "  iterations: 3", "  iterations: 3\n  kriging: {kernel: matern52}",
     "strategy", 22, "'kriging' sets the options of surface 'kriging'; this strategy fits surface 'linear'"),
    ("unknown Kriging kernel", "  iterations: 3", "  iterations: 3\n  surface: kriging\n  kriging: {kernel: matern12}",
     "strategy.kriging.kernel", 26, "'gaussian', 'matern32' or 'matern52'"),
    ("negative nugget", "  iterations: 3", "  iterations: 3\n  surface: kriging\n  kriging: {nugget: -1.0}",
     "strategy.kriging.nugget", 26, "greater than or equal to 0"),
    ("bad cora option", "target: truth.disp}", "target: truth.disp, options: {k_z: 2}}".replace("k_z", "kz"), "objective.terms[0]", 19, ""),
]


def _write(tmp_path, text):
    (tmp_path / "target.csv").write_text("time,disp\n0,0\n0.1,0.01\n0.2,0.0\n")
    p = tmp_path / "study.yaml"
    p.write_text(text)
    return p


def test_base_study_is_valid(tmp_path, capsys):
    assert main(["check", str(_write(tmp_path, BASE))]) == 0


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_malformed_study_gives_exit_2_and_a_located_message(case, tmp_path, capsys):
    _, old, new, key, line, fragment = case
    assert old in BASE, old
    p = _write(tmp_path, BASE.replace(old, new, 1))
    rc = main(["check", str(p)])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err
    located = [ln for ln in err.splitlines() if re.match(re.escape(str(p)) + r":\d+: ", ln)]
    assert located, err
    if line is not None:
        assert any(ln.startswith(f"{p}:{line}: {key}") for ln in located), err
    else:
        assert any(key in ln for ln in located), err
    assert fragment in err, err


def test_missing_study_file(tmp_path, capsys):
    rc = main(["check", str(tmp_path / "nope.yaml")])
    err = capsys.readouterr().err
    assert rc == 2 and "no such study file" in err and "Traceback" not in err


def test_empty_and_non_mapping_files(tmp_path, capsys):
    for text in ("", "- a\n- b\n"):
        p = _write(tmp_path, text)
        assert main(["check", str(p)]) == 2
        err = capsys.readouterr().err
        assert f"{p}:1:" in err and "Traceback" not in err


def test_bad_input_through_the_installed_command(tmp_path):
    from conftest import run_cli
    p = _write(tmp_path, BASE.replace("lower: 500.0", "lower: abc"))
    r = run_cli("run", p, "--output", tmp_path / "out")
    assert r.returncode == 2
    assert f"{p}:4: parameters.k.lower:" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


COMMAND = textwrap.dedent("""\
    name: deck
    parameters:
      x: {lower: 0.0, upper: 1.0}
    evaluator:
      type: command
      files: [deck.inp]
      command: [solver, deck.inp]
      extract:
        f: {reader: stdout_float, file: stdout.txt}
    responses:
      f: {scalar: f}
    objective:
      terms: [{type: response, response: f}]
    """)


@pytest.mark.parametrize("old, new, where", [
    ("reader: stdout_float", "reader: json", "9: evaluator.extract.f.reader: unknown type 'json'; allowed: 'csv'"),
    ("command: [solver, deck.inp]", "command: 5", "7: evaluator.command: Input should be a valid list"),
    ("  command: [solver, deck.inp]\n", "", "4: evaluator.command: required key is missing"),
])
def test_command_evaluator_errors_name_the_key_not_the_evaluator_type(tmp_path, capsys, old, new, where):
    """The evaluator type 'command' is also a key of that evaluator; an error under it named
    ``evaluator.command`` at the wrong line."""
    (tmp_path / "deck.inp").write_text("<<x>>\n")
    p = tmp_path / "study.yaml"
    p.write_text(COMMAND.replace(old, new, 1))
    assert main(["check", str(p)]) == 2
    assert f"{p}:{where}" in capsys.readouterr().err


def test_alias_bombs_deep_nesting_and_non_utf8_files_are_located_errors(tmp_path, capsys):
    """A 377-byte "billion laughs" file took 770 MB and 35 s; 5000-deep nesting and a byte that is
    not UTF-8 ended in tracebacks."""
    import time
    laughs = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{b}: &{b} [{', '.join(['*' + a] * 9)}]\n" for a, b in zip("abcdefgh", "bcdefghi"))
    for text, where, fragment in ((laughs.encode(), ":", "expands to more than 100000 values"),
                                  (("a: " + "[" * 5000 + "]" * 5000 + "\n").encode(), "", "nests deeper than 64"),
                                  (b"name: caf\xe9\nseed: 1\n", ":1:", "not UTF-8 text: byte 0xe9")):
        p = tmp_path / "bomb.yaml"
        p.write_bytes(text)
        t0 = time.perf_counter()
        assert main(["check", str(p)]) == 2
        err = capsys.readouterr().err
        assert time.perf_counter() - t0 < 5 and "Traceback" not in err
        assert err.startswith(f"{p}{where}") and fragment in err, err


def test_merge_keys_merge_with_the_mappings_own_keys_first(tmp_path, capsys):
    text = BASE.replace("parameters:\n", "x-bounds: &wide {lower: 5.0, upper: 50.0}\nparameters:\n", 1)
    text = text.replace("c:  {lower: 5.0, upper: 50.0, start: 20.0}", "c: {<<: *wide, start: 20.0}")
    assert main(["check", str(_write(tmp_path, text))]) == 2          # x-bounds is no study key...
    assert "x-bounds: unknown key" in capsys.readouterr().err
    from neckopt.study.yamlload import load_yaml
    data, lines = load_yaml("d: &d {x: 1, y: 2}\ne:\n  <<: *d\n  y: 3\n", "f.yaml")
    assert data["e"] == {"y": 3, "x": 1} and lines[("e", "x")] == 1 and lines[("e", "y")] == 4


def test_an_impossible_simulation_length_is_an_error_of_its_line(tmp_path, capsys):
    """``duration: 1e12`` asked for a 71 PiB allocation and ended in a traceback."""
    from conftest import STUDIES
    text = (STUDIES / "headneck" / "twin-apf-3.yaml").read_text()
    assert "duration: 0.25" in text
    p = tmp_path / "long.yaml"
    p.write_text(text.replace("duration: 0.25", "duration: 1.0e12").replace("file: ", f"file: {STUDIES / 'headneck'}/"))
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err
    assert "evaluator.duration" in err and "less than or equal to 60" in err and "Traceback" not in err, err


def test_check_reports_every_kind_of_mistake_in_one_pass(tmp_path, capsys):
    """Six typos of four kinds — schema (an unknown key, a bad value), a cross-reference, a
    missing file and an import — come out of one `check`, each at its line, in file order."""
    text = (BASE.replace("c:  {lower: 5.0, upper: 50.0, start: 20.0}", "c:  {lower: 5.0, upper: 50.0, strat: 20.0}")
            .replace("oscillator:simulate", "oscillator:simulat")
            .replace("file: target.csv", "file: no-such-target.csv")
            .replace("{type: curve_mse, response: disp,", "{type: curve_mse, response: dips,")
            .replace("iterations: 3", "iterations: ten") + "analysis: {confidance: 0.9}\n")
    p = _write(tmp_path, text)
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err.splitlines()
    keys = [ln.split(": ")[1] for ln in err]
    assert keys == ["parameters.c.strat", "evaluator.function", "targets.truth.file",
                    "objective.terms[0].response", "strategy.iterations", "analysis.confidance"], err
    lines = [int(ln.split(":")[1]) for ln in err]
    assert lines == sorted(lines)
