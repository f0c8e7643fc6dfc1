"""Integer, discrete and categorical variables: the study file, the designs, the metamodel's
discrete search against brute force, and optuna's distributions."""

import itertools
import textwrap

import numpy as np
import pytest
import yaml

import neckopt
from neckopt.optimize import Problem
from neckopt.optimize.discrete import discrete_optimum

VALUES = [0.0, 0.3, 0.45, 0.8, 1.0]
QUAD = """
import numpy as np
A = np.array([[3.0, 2.4, 0.0], [2.4, 2.5, -0.9], [0.0, -0.9, 1.2]])       # a tilted bowl: rounding misleads
C = np.array([0.52, 0.41, 0.68])
OFFSET = {"steel": 0.3, "alu": 0.0, "titanium": 0.15}

def f(p):
    x = np.array([p["a"], p["b"], p["c"]], float)
    return {"scalars": {"f": float((x - C) @ A @ (x - C))}}

def g(p):
    return {"scalars": {"f": (p["n"] - 2.6) ** 2 + OFFSET[p["mat"]] + 0.1 * p["w"]}}
"""


def _quad(x):
    A = np.array([[3.0, 2.4, 0.0], [2.4, 2.5, -0.9], [0.0, -0.9, 1.2]])
    d = np.asarray(x) - np.array([0.52, 0.41, 0.68])
    return float(d @ A @ d)


def _study(tmp_path, text):
    (tmp_path / "quad.py").write_text(QUAD)
    p = tmp_path / "s.yaml"
    p.write_text(textwrap.dedent(text))
    return p


def test_the_discrete_search_on_a_metamodel_equals_brute_force():
    """The exhaustive search over the combinations in the region finds the brute-force minimum
    even where rounding the continuous optimum does not."""
    problem = Problem(_quad, [0, 0, 0], [1, 1, 1])
    x, how = discrete_optimum(problem, np.array([0.52, 0.41, 0.68]), [VALUES] * 3)
    brute = min(itertools.product(VALUES, repeat=3), key=_quad)
    assert tuple(x) == brute and how.startswith("discrete: best of all 125")
    rounded = [min(VALUES, key=lambda v: abs(v - c)) for c in (0.52, 0.41, 0.68)]
    assert _quad(rounded) > _quad(brute)  # the case the search is for
    # a constraint moves the discrete optimum: x + y + z <= 1.2
    cons = Problem(_quad, [0, 0, 0], [1, 1, 1], constraints=lambda v: np.array([v.sum() - 1.2]))
    x, _ = discrete_optimum(cons, np.array([0.52, 0.41, 0.68]), [VALUES] * 3)
    feasible = [c for c in itertools.product(VALUES, repeat=3) if sum(c) <= 1.2 + 1e-12]
    assert tuple(x) == min(feasible, key=_quad)


def test_srsm_on_discrete_values_ends_at_the_brute_force_optimum(tmp_path):
    study = _study(
        tmp_path,
        f"""
        name: discrete
        parameters:
          a: {{values: {VALUES}}}
          b: {{values: {VALUES}}}
          c: {{values: {VALUES}}}
        evaluator: {{type: python, function: "quad:f"}}
        responses: {{f: {{scalar: f}}}}
        objective: {{terms: [{{type: response, response: f}}]}}
        strategy: {{type: srsm, surface: quadratic, iterations: 6, asa: {{limit_acceptances: 200}}}}
        analysis: {{report: false}}
        """,
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    runs = res.runs[res.runs["status"] == "ok"]
    assert runs[["a", "b", "c"]].isin(VALUES).all().all()  # every run on allowed values
    brute = min(itertools.product(VALUES, repeat=3), key=_quad)
    assert tuple(res.best.parameters[n] for n in "abc") == brute
    assert res.best.objective == pytest.approx(_quad(brute), abs=1e-12)


def test_integer_discrete_and_categorical_with_optuna_find_the_enumerated_best(tmp_path):
    study = _study(
        tmp_path,
        """
        name: mixed
        parameters:
          n: {lower: 0, upper: 5, type: integer}
          mat: {choices: [steel, alu, titanium], start: steel}
          w: {values: [1.0, 2.0, 4.0]}
        evaluator: {type: python, function: "quad:g"}
        responses: {f: {scalar: f}}
        objective: {terms: [{type: response, response: f}]}
        strategy: {type: direct, sampler: tpe, budget: 48, batch: 8}
        analysis: {report: false}
        """,
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    runs = res.runs
    assert set(runs["mat"]) <= {"steel", "alu", "titanium"} and (runs["n"] == runs["n"].round()).all()
    assert set(runs["w"]) <= {1.0, 2.0, 4.0}
    offset = {"steel": 0.3, "alu": 0.0, "titanium": 0.15}
    brute = min(
        ((n, m, w) for n in range(6) for m in offset for w in (1.0, 2.0, 4.0)),
        key=lambda c: (c[0] - 2.6) ** 2 + offset[c[1]] + 0.1 * c[2],
    )
    assert (res.best.parameters["n"], res.best.parameters["mat"], res.best.parameters["w"]) == brute
    assert runs.iloc[0][["n", "mat", "w"]].tolist() == [2, "steel", 2.0]  # the start: the centre's nearest


def test_a_doe_over_a_categorical_parameter_and_its_names_in_the_runs(tmp_path):
    study = _study(
        tmp_path,
        """
        name: mixed-doe
        parameters:
          n: {lower: 0, upper: 5, type: integer}
          mat: {choices: [steel, alu, titanium]}
          w: {values: [1.0, 2.0, 4.0]}
        evaluator: {type: python, function: "quad:g"}
        responses: {f: {scalar: f}}
        objective: {terms: [{type: response, response: f}]}
        strategy: {type: doe, design: d_optimal, surface: linear, points: 8}
        analysis: {report: false}
        """,
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    assert len(res.runs) == 8 and set(res.runs["mat"]) <= {"steel", "alu", "titanium"}
    assert (res.runs["n"] == res.runs["n"].round()).all() and set(res.runs["w"]) <= {1.0, 2.0, 4.0}


@pytest.mark.parametrize(
    "parameters,strategy,where,fragment",
    [
        ({"a": {"values": [1.0, 2.0], "start": 1.5}}, "srsm", "parameters.a", "must be one of the values [1.0, 2.0]"),
        ({"a": {"values": [1.0]}}, "srsm", "parameters.a", "at least 2 distinct entries"),
        ({"a": {"values": [1.0, 2.0], "lower": 0.0}}, "srsm", "parameters.a", "not both"),
        ({"a": {"lower": 0.5, "upper": 3, "type": "integer"}}, "srsm", "parameters.a", "integer bounds"),
        ({"a": {"choices": ["x", "y"], "start": "z"}}, "doe", "parameters.a", "must be one of the choices"),
        ({"a": {"choices": ["x", "y"]}}, "srsm", "parameters.a", "cannot be used by strategy 'srsm'"),
    ],
)
def test_discrete_and_categorical_mistakes_are_located_errors(tmp_path, capsys, parameters, strategy, where, fragment):
    from neckopt.cli import main

    spec = {
        "name": "bad",
        "parameters": parameters,
        "evaluator": {"type": "python", "function": "neckopt.examples.analytic:branin"},
        "responses": {"f": {"scalar": "f"}},
        "objective": {"terms": [{"type": "response", "response": "f"}]},
        "strategy": {"type": strategy},
    }
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    assert main(["check", str(p)]) == 2
    err = capsys.readouterr().err
    assert f": {where}: " in err and fragment in err and "Traceback" not in err, err


@pytest.mark.slow
def test_the_shipped_discrete_truss_ends_at_the_catalogue_optimum(tmp_path):
    from conftest import STUDIES, variant
    from neckopt.examples.analytic import two_bar_truss_f, two_bar_truss_g

    catalogue = [0.5, 0.8, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0]
    brute = min(
        (
            (two_bar_truss_f([a, 0.1 * s]), a, s)
            for a in catalogue
            for s in range(1, 17)
            if max(two_bar_truss_g([a, 0.1 * s])) <= 1
        ),
        key=lambda c: c[0],
    )
    res = neckopt.run_study(variant(STUDIES / "truss-discrete.yaml", tmp_path), output=tmp_path / "out")
    assert (res.best.parameters["x1"], res.best.parameters["steps"]) == brute[1:]
    assert res.best.objective == pytest.approx(brute[0]) and res.best.feasible
