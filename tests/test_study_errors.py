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
    (
        "unknown parameter key",
        "{lower: 5.0, upper: 50.0, start: 20.0}",
        "{lower: 5.0, uper: 50.0}",
        "parameters.c.uper",
        5,
        "unknown key",
    ),
    ("wrong type", "lower: 500.0", "lower: abc", "parameters.k.lower", 4, "number"),
    (
        "inverted bounds",
        "{lower: 500.0, upper: 3000.0}",
        "{lower: 3000.0, upper: 500.0}",
        "parameters.k",
        4,
        "greater than lower",
    ),
    ("start outside bounds", "start: 20.0", "start: 90.0", "parameters.c", 5, "within"),
    ("range too wide", "start: 20.0", "range: 100.0", "parameters.c", 5, "must not exceed"),
    (
        "missing evaluator",
        'evaluator:\n  type: python\n  function: "neckopt.examples.oscillator:simulate"\n  options: {}\n',
        "",
        "evaluator",
        None,
        "required",
    ),
    ("unknown evaluator type", "type: python", "type: lsdyna", "evaluator.type", 9, "unknown type 'lsdyna'"),
    ("duplicate key", "seed: 3", "seed: 3\nseed: 4", "seed", 3, "duplicate key 'seed' (first at line 2)"),
    ("YAML 1.1 boolean", "options: {}", "batch: yes\n  options: {}", "evaluator.batch", 11, "YAML 1.1"),
    ("bad placeholder", "options: {}", 'options: {gain: "{k"}', "evaluator.options.gain", 11, "bad placeholder"),
    (
        "unknown placeholder",
        "options: {}",
        'options: {gain: "{nope}"}',
        "evaluator.options.gain",
        11,
        "names no parameter",
    ),
    ("missing target file", "file: target.csv", "file: missing.csv", "targets.truth.file", 16, "not found"),
    (
        "missing target column",
        "target: truth.disp",
        "target: truth.velocity",
        "objective.terms[0].target",
        19,
        "column 'velocity'",
    ),
    ("missing time column", "time: time}", "time: t}", "targets.truth.time", 16, "time column 't'"),
    (
        "term on unknown response",
        "response: disp, target",
        "response: dsip, target",
        "objective.terms[0].response",
        19,
        "unknown response",
    ),
    (
        "curve_mse on a scalar",
        "response: disp, target",
        "response: disp_max, target",
        "objective.terms[0].response",
        19,
        "history response",
    ),
    (
        "constraint on a history",
        "{response: disp_max, upper: 1.0}",
        "{response: disp, upper: 1.0}",
        "constraints[0].response",
        21,
        "scalar",
    ),
    (
        "constraint without bound",
        "{response: disp_max, upper: 1.0}",
        "{response: disp_max}",
        "constraints[0]",
        21,
        "needs 'lower'",
    ),
    ("unknown design", "iterations: 3", "iterations: 3\n  design: optimal", "strategy.design", 25, "d_optimal"),
    ("points below minimum", "iterations: 3", "iterations: 3\n  points: 1", "strategy.points", 25, ""),
    (
        "points a full factorial cannot meet",
        "iterations: 3",
        "iterations: 3\n  design: full_factorial\n  points: 10",
        "strategy.points",
        26,
        "makes 27 points; 'points: 10' cannot be met",
    ),
    (
        "points a Koshal design cannot meet",
        "iterations: 3",
        "iterations: 3\n  design: koshal\n  points: 10",
        "strategy.points",
        26,
        "koshal design of 3 parameters for a linear surface makes 4 points",
    ),
    (
        "function not in its module",
        "oscillator:simulate",
        "oscillator:nothing",
        "evaluator.function",
        10,
        "defines no function 'nothing'",
    ),
    (
        "module not found",
        "neckopt.examples.oscillator:simulate",
        "nowhere.oscillator:simulate",
        "evaluator.function",
        10,
        "cannot find the module 'nowhere'",
    ),
    (
        "function without module",
        '"neckopt.examples.oscillator:simulate"',
        "simulate",
        "evaluator.function",
        10,
        "pattern",
    ),
    (
        "history and scalar together",
        "disp: {history: disp}",
        "disp: {history: disp, scalar: x}",
        "responses.disp",
        13,
        "exactly one",
    ),
    (
        "from a scalar",
        "disp_max: {scalar: disp_max}",
        "disp_max: {scalar: disp_max}\n  peak: {from: disp_max, op: max}",
        "responses.peak.from",
        15,
        "history",
    ),
    (
        "window on a direct response",
        "disp_max: {scalar: disp_max}",
        "disp_max: {scalar: disp_max, t_max: 0.1}",
        "responses.disp_max",
        14,
        "only with 'from'",
    ),
    ("jobs zero", "execution: {jobs: 1}", "execution: {jobs: 0}", "execution.jobs", 25, "greater than or equal to 1"),
    ("negative seed", "seed: 3", "seed: -1", "seed", 2, "greater than or equal to 0"),
    ("bad parameter name", "  k3: {", "  3k: {", "parameters.3k", 6, "pattern"),
    ("name escaping the output folder", "name: base", "name: ../evil", "name", 1, "pattern"),
    (
        "two terms with one name",
        "    - {type: curve_mse, response: disp, target: truth.disp}",
        "    - {type: curve_mse, response: disp, target: truth.disp}\n"
        "    - {type: curve_mse, response: disp, target: truth.disp}",
        "objective.terms[1]",
        20,
        "distinct",
    ),
    ("YAML syntax error", "  disp: {history: disp}", "  disp: {history: disp\n", "", None, "YAML syntax error"),
    ("unknown term type", "type: curve_mse", "type: rating", "objective.terms[0].type", 19, "unknown type 'rating'"),
    (
        "NaN bound of a constraint",
        "{response: disp_max, upper: 1.0}",
        "{response: disp_max, upper: .nan}",
        "constraints[0].upper",
        21,
        "not a finite number",
    ),
    (
        "infinite parameter bound",
        "{lower: 500.0, upper: 3000.0}",
        "{lower: -.inf, upper: 3000.0}",
        "parameters.k.lower",
        4,
        "not a finite number",
    ),
    (
        "infinite weight",
        "target: truth.disp}",
        "target: truth.disp, weight: .inf}",
        "objective.terms[0].weight",
        19,
        "not a finite number",
    ),
    (
        "NaN in the function's options",
        "options: {}",
        "options: {gain: .nan}",
        "evaluator.options.gain",
        11,
        "not a finite number",
    ),
    ("vanishing range", "start: 20.0", "range: 1.0e-300", "parameters.c", 5, "must be at least 1e-06 of upper - lower"),
    ("huge bounds", "{lower: 0.0, upper: 2.0e6}", "{lower: 0.0, upper: 1.0e300}", "parameters.k3", 6, "rescale"),
    (
        "huge weight",
        "target: truth.disp}",
        "target: truth.disp, weight: 1.0e20}",
        "objective.terms[0].weight",
        19,
        "less than or equal to 1000000000000",
    ),
    ("unknown YAML tag", "seed: 3", "seed: !foo 3", "seed", 2, "the tag !foo is not allowed"),
    ("python tag", "seed: 3", "seed: !!python/name:os.system 3", "seed", 2, "the tag !!python/name:os.system"),
    (
        "a key of another strategy",
        "  iterations: 3",
        "  iterations: 3\n  sampler: cmaes",
        "strategy",
        22,
        "strategy 'srsm' does not use sampler",
    ),
    (
        "a global phase on sequential",
        "  type: srsm",
        "  type: sequential\n  global_iterations: 2",
        "strategy",
        22,
        "does not use global_iterations",
    ),
    ("float tag on text", "seed: 3", "seed: !!float abc", "seed", 2, "cannot read 'abc' as float"),
    ("self-referencing anchor", "seed: 3", "seed: 3\nloop: &a [*a]", "loop[0]", 3, "contains it"),
    ("NUL character", "seed: 3", "seed: 3\x00", "", 2, "control character '\\x00'"),
    (
        "Kriging options on a linear surface",
        "  iterations: 3",
        "  iterations: 3\n  kriging: {kernel: matern52}",
        "strategy",
        22,
        "'kriging' sets the options of surface 'kriging'; this strategy fits surface 'linear'",
    ),
    (
        "unknown Kriging kernel",
        "  iterations: 3",
        "  iterations: 3\n  surface: kriging\n  kriging: {kernel: matern12}",
        "strategy.kriging.kernel",
        26,
        "'gaussian', 'matern32' or 'matern52'",
    ),
    (
        "negative nugget",
        "  iterations: 3",
        "  iterations: 3\n  surface: kriging\n  kriging: {nugget: -1.0}",
        "strategy.kriging.nugget",
        26,
        "greater than or equal to 0",
    ),
    (
        "bad cora option",
        "target: truth.disp}",
        "target: truth.disp, options: {k_z: 2}}".replace("k_z", "kz"),
        "objective.terms[0]",
        19,
        "",
    ),
    # one name, one thing: each of these passed check and corrupted runs.csv or the expressions
    (
        "a response named like a parameter",
        "disp_max: {scalar: disp_max}",
        "disp_max: {scalar: disp_max}\n  k: {scalar: x}",
        "responses.k",
        15,
        "'k' is both a response and a parameter (parameters.k, line 4)",
    ),
    (
        "a response named like a constant",
        "disp_max: {scalar: disp_max}",
        "disp_max: {scalar: disp_max}\n  gain: {scalar: x}",
        "responses.gain",
        15,
        "'gain' is both a response and a constant (constants.gain, line 7)",
    ),
    (
        "a composite named like a parameter",
        "constraints:",
        "composites: {c: 2 * disp_max}\nconstraints:",
        "composites.c",
        20,
        "'c' is both a composite and a parameter (parameters.c, line 5)",
    ),
    (
        "a term named like a response",
        "target: truth.disp}",
        "target: truth.disp, name: disp_max}",
        "objective.terms[0].name",
        19,
        "'disp_max' is both an objective term and a response (responses.disp_max, line 14)",
    ),
    (
        "a parameter named like a column of runs.csv",
        "  k3: {",
        "  status: {",
        "parameters.status",
        6,
        "'status' is a column of runs.csv already",
    ),
    # sizes checked before they are allocated
    (
        "an integer parameter of a billion values",
        "k3: {lower: 0.0, upper: 2.0e6}",
        "k3: {lower: 0, upper: 1000000000, type: integer}",
        "parameters.k3",
        6,
        "takes 1,000,000,001 values, and building them would take about 40 GB",
    ),
    # units the report draws
    (
        "a unit that is not mathtext",
        "start: 20.0}",
        "start: 20.0, unit: '$\\frac{1}{$'}",
        "parameters.c.unit",
        5,
        "the unit '$\\\\frac{1}{$' is not valid mathtext",
    ),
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


@pytest.mark.slow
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


@pytest.mark.parametrize(
    "old, new, where",
    [
        ("reader: stdout_float", "reader: json", "9: evaluator.extract.f.reader: unknown type 'json'; allowed: 'csv'"),
        ("command: [solver, deck.inp]", "command: 5", "7: evaluator.command: Input should be a valid list"),
        ("  command: [solver, deck.inp]\n", "", "4: evaluator.command: required key is missing"),
    ],
)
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
    not UTF-8 ended in tracebacks (and the nesting's message had no line)."""
    import time

    laughs = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{b}: &{b} [{', '.join(['*' + a] * 9)}]\n" for a, b in zip("abcdefgh", "bcdefghi")
    )
    for text, where, fragment in (
        (laughs.encode(), ":", "expands to more than 100000 values"),
        (("a: " + "[" * 5000 + "]" * 5000 + "\n").encode(), ":1:", "nests deeper than 64"),
        (b"name: caf\xe9\nseed: 1\n", ":1:", "not UTF-8 text: byte 0xe9"),
    ):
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
    assert main(["check", str(_write(tmp_path, text))]) == 2  # x-bounds is no study key...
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
    text = (
        BASE.replace("c:  {lower: 5.0, upper: 50.0, start: 20.0}", "c:  {lower: 5.0, upper: 50.0, strat: 20.0}")
        .replace("oscillator:simulate", "oscillator:simulat")
        .replace("file: target.csv", "file: no-such-target.csv")
        .replace("{type: curve_mse, response: disp,", "{type: curve_mse, response: dips,")
        .replace("iterations: 3", "iterations: ten")
        + "analysis: {confidance: 0.9}\n"
    )
    p = _write(tmp_path, text)
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err.splitlines()
    keys = [ln.split(": ")[1] for ln in err]
    assert keys == [
        "parameters.c.strat",
        "evaluator.function",
        "targets.truth.file",
        "objective.terms[0].response",
        "strategy.iterations",
        "analysis.confidance",
    ], err
    lines = [int(ln.split(":")[1]) for ln in err]
    assert lines == sorted(lines)


def test_a_file_beyond_the_size_limit_is_refused_at_the_line_that_passes_it(tmp_path, capsys):
    from neckopt.study.yamlload import MAX_BYTES

    line = "# " + "x" * 97 + "\n"  # 100 characters a line
    p = _write(tmp_path, BASE + line * (MAX_BYTES // 100 + 10))
    assert main(["check", str(p)]) == 2
    expected = (MAX_BYTES - len(BASE)) // 100 + BASE.count("\n") + 1
    assert capsys.readouterr().err.startswith(f"{p}:{expected}: the file is ")


def _probabilistic(tmp_path, k3, strategy="    type: srsm\n    iterations: 3\n"):
    """BASE with k3 scattering (``k3``: its parameter line) and the constraint probabilistic."""
    text = (
        BASE.replace("k3: {lower: 0.0, upper: 2.0e6}", k3)
        .replace("{response: disp_max, upper: 1.0}", "{response: disp_max, upper: 1.0, probability: 0.01}")
        .replace("  type: srsm\n  iterations: 3\n", strategy)
    )
    return _write(tmp_path, text)


@pytest.mark.parametrize(
    "k3,fragment",
    [
        (
            "k3: {lower: -1.0, upper: 1.0, distribution: {type: lognormal, std: 0.1}}",
            "a lognormal distribution cannot have its mean at the lower value -1",
        ),
        (
            "k3: {lower: 0.0, upper: 2.0e6, distribution: {type: weibull, std: 100.0}}",
            "a weibull distribution cannot have its mean at the lower value 0",
        ),
        (
            "k3: {lower: -3.0, upper: -1.0, start: -2.0, noise: true, "
            "distribution: {type: lognormal, mu_log: 0.0, sigma_log: 0.1}}",
            "the bounds -3 to -1 hold none of its probability (the lognormal distribution lies from 0 to",
        ),
    ],
)
def test_a_distribution_that_does_not_meet_its_bounds_is_an_error_of_its_line(tmp_path, capsys, k3, fragment):
    """A lognormal or Weibull of given mean and std lives above its location (0): a design
    variable centred anywhere from -1 to 1 (or at 0) has no such distribution there, and OpenTURNS'
    TypeError ended the run; a noise variable's bounds must hold some of its probability."""
    p = _probabilistic(tmp_path, k3)
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"{p}:6: parameters.k3.distribution: " in err and fragment in err and "Traceback" not in err, err


def test_a_distribution_inside_its_bounds_passes(tmp_path, capsys):
    p = _probabilistic(tmp_path, "k3: {lower: 1.0, upper: 2.0e6, distribution: {type: lognormal, std: 0.1}}")
    assert main(["check", str(p)]) == 0, capsys.readouterr().err


def test_monte_carlo_samples_beyond_memory_are_refused_with_the_estimate(tmp_path, capsys, monkeypatch):
    """10⁸ samples (the schema allows them) ended in a MemoryError; on a machine of 8 GB they are
    refused with the estimate, and 10⁶ pass."""
    monkeypatch.setattr("neckopt.strategy.base.physical_memory", lambda: 8 * 10**9)
    scatter = "distribution: {type: normal, std: 1.0}"
    text = (
        BASE.replace("k:  {lower: 500.0, upper: 3000.0}", f"k:  {{lower: 500.0, upper: 3000.0, {scatter}}}")
        .replace("start: 20.0}", f"start: 20.0, {scatter}}}")
        .replace("k3: {lower: 0.0, upper: 2.0e6}", f"k3: {{lower: 0.0, upper: 2.0e6, {scatter}}}")
        .replace("  type: srsm\n  iterations: 3\n", "  type: monte_carlo\n  samples: 100000000\n")
    )
    p = _write(tmp_path, text)
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err
    assert re.search(
        r":24: strategy.samples: 100,000,000 samples on the metamodel would take about "
        r"[\d.]+ GB \(\d+ bytes each\), more than this machine's 8 GB of memory; at most about "
        r"[\d,]+ fit",
        err,
    ), err
    assert main(["check", str(_write(tmp_path, text.replace("100000000", "1000000")))]) == 0


def test_a_full_factorial_design_beyond_any_memory_is_refused(tmp_path, capsys):
    """11 levels of 12 parameters make 3·10¹² points (pyDOE3 would try to build them)."""
    params = "".join(f"  p{i}: {{lower: 0.0, upper: 1.0}}\n" for i in range(12))
    text = BASE.replace("  k3: {lower: 0.0, upper: 2.0e6}\n", "  k3: {lower: 0.0, upper: 2.0e6}\n" + params)
    text = text.replace("iterations: 3", "iterations: 3\n  design: full_factorial\n  full_factorial: {levels: 11}")
    p = _write(tmp_path, text)
    assert main(["check", str(p)]) == 2
    assert (
        "strategy.design: a full_factorial design of 15 parameters makes 4,177,248,169,415,651 points, "
        "more than the 100,000 a design may have" in capsys.readouterr().err
    )


def test_a_unit_matplotlib_cannot_parse_is_drawn_as_plain_text(tmp_path):
    """The report's fallback for a unit that reaches it unchecked: matplotlib refuses the label
    as it is, and draws the plain text."""
    from neckopt.labels import drawable
    from neckopt.report.plots import _plt

    bad = "$\\frac{1}{$"
    plt = _plt()
    fig, ax = plt.subplots()
    ax.set_ylabel(f"k ({bad})")
    with pytest.raises(ValueError):
        fig.savefig(tmp_path / "raw.png")
    ax.set_ylabel(f"k ({drawable(bad)})")
    fig.savefig(tmp_path / "plain.png")
    plt.close(fig)
    assert (tmp_path / "plain.png").stat().st_size > 0
    assert drawable("$\\frac{1}{2}$ N/m") == "$\\frac{1}{2}$ N/m"  # good mathtext is kept


def test_a_loop_target_is_refused_where_surfaces_are_fitted_and_the_strategies_that_can_are_named(tmp_path, capsys):
    """The loader asks the plug-ins what they can do: a target that goes back (``monotonic:
    false``) is compared by a term that follows loops (``Term.follows_loops``) in a strategy that
    rates curves on the runs (``Strategy.rates_loops``); a plug-in strategy that says it can is
    accepted, and named in the message to a strategy that cannot."""
    from neckopt.strategy import STRATEGIES, Outcome, Strategy

    class LoopRater(Strategy):
        rates_loops = True

        def run(self):
            return Outcome("nothing run", 0)

    loop = BASE.replace(
        "truth: {file: target.csv, time: time}", "truth: {file: target.csv, time: time, monotonic: false}"
    ).replace("type: curve_mse", "type: frechet")
    STRATEGIES.register("loop_rater", LoopRater)
    try:
        assert main(["check", str(_write(tmp_path, loop))]) == 2
        err = capsys.readouterr().err
        assert (
            "objective.terms[0].target: target 'truth' is a loop (monotonic: false): surfaces cannot be "
            "fitted along it; use strategy direct or loop_rater"
        ) in err, err
        assert main(["check", str(_write(tmp_path, loop.replace("type: srsm", "type: loop_rater")))]) == 0
        curve_mse = loop.replace("type: srsm", "type: loop_rater").replace("type: frechet", "type: curve_mse")
        assert main(["check", str(_write(tmp_path, curve_mse))]) == 2
        assert "only curve_mapping, frechet and dtw terms compare such curves, not curve_mse" in capsys.readouterr().err
    finally:
        STRATEGIES.unregister("loop_rater")
