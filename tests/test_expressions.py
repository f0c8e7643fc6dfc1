"""The expression language: its functions against closed forms, what it refuses, and derived
responses, composites and dependent variables through a study."""

import re

import numpy as np
import pytest
import yaml

import neckopt
from conftest import QUICK_ASA, STUDIES, variant
from neckopt.expressions import Expression, ExpressionError, History
from neckopt.metrics import cfc_filter

T = np.linspace(0.0, 1.0, 1001)
SQ = History(T, T**2)


@pytest.mark.parametrize(
    "text,expected",
    [
        ("integral(h)", 1 / 3),
        ("at(derivative(h), 0.5)", 1.0),
        ("max(h) - min(h)", 1.0),
        ("final(h) + initial(h)", 1.0),
        ("mean(h)", 1 / 3),
        ("at(h * 2 + 1, 0.5)", 1.5),
        ("integral(crossplot(h, h * 3))", 1.5),
        ("sqrt(16) + abs(-2) + max(1, 7, 3) + log(exp(2))", 15.0),
        ("2 if integral(h) > 0.3 else 5", 2.0),
        ("(a > b) + (a < b)", 1.0),
        ("a ** 2 % 7", 2.0),
    ],
    ids=lambda v: str(v),
)
def test_expression_values_against_closed_forms(text, expected):
    """∫t² = 1/3; d(t²)/dt = 2t; ∫y dx of y = 3x along x = t²: 3/2; and plain arithmetic."""
    value = Expression(text).evaluate({"h": SQ, "a": 3.0, "b": 1.0})
    assert value == pytest.approx(expected, rel=1e-5)


def test_cfc_in_an_expression_is_the_j211_filter():
    y = np.sin(2 * np.pi * 5 * T) + 0.2 * np.sin(2 * np.pi * 300 * T)
    out = Expression("cfc(a, 60)").evaluate({"a": History(T, y)})
    assert isinstance(out, History) and np.allclose(out.y, cfc_filter(y, T[1] - T[0], 60))


@pytest.mark.parametrize(
    "text,fragment",
    [
        ("x.__class__", "not allowed"),
        ("x.y.z", "attribute access is not allowed"),
        ("x[0]", "Subscript"),
        ("__import__('os')", "unknown function '__import__'"),
        ("open('f')", "unknown function 'open'"),
        ("[x for x in y]", "ListComp"),
        ("lambda: 1", "Lambda"),
        ("'text'", "only numbers"),
        ("f(x=1)", "unknown function"),
        ("1 +", "cannot read"),
        ("(x := 2)", "NamedExpr"),
    ],
)
def test_what_an_expression_may_not_do(text, fragment):
    with pytest.raises(ExpressionError, match=fragment.replace("(", r"\(").replace("[", r"\[")):
        Expression(text)


def test_errors_at_evaluation_are_expression_errors():
    with pytest.raises(ExpressionError, match="ZeroDivisionError"):
        Expression("1 / x").evaluate({"x": 0.0})
    with pytest.raises(ExpressionError, match=r"outside the history \(0 to 1 s\)"):
        Expression("at(h, 2)").evaluate({"h": SQ})
    with pytest.raises(ExpressionError, match="different time bases"):
        Expression("h + g").evaluate({"h": SQ, "g": History(T[::2], T[::2])})


def _oscillator(tmp_path, **changes):
    return variant(
        STUDIES / "twin-oscillator.yaml", tmp_path, name="expr", strategy__iterations=2, **QUICK_ASA, **changes
    )


@pytest.mark.slow
def test_derived_responses_composites_and_dependent_variables_in_a_study(tmp_path):
    study = _oscillator(
        tmp_path,
        dependent={"k_sum": "k + 1e-3 * k3"},
        responses={
            "disp": {"history": "disp"},
            "acc": {"history": "acc"},
            "acc_peak": {"from": "acc", "op": "max"},
            "swing": {"expression": "max(disp) - min(disp)"},
            "vel": {"expression": "derivative(disp)"},
            "vel_peak": {"expression": "max(vel)"},
            "stiff": {"expression": "k_sum / c"},
        },
        composites={"score": "2 * swing + acc_peak / 100", "twice": "score * 2"},
        constraints=[{"response": "score", "upper": 10.0}],
    )
    kinds = neckopt.load_study(study).response_kinds
    assert kinds["vel"] == "history" and kinds["swing"] == "scalar" and kinds["vel_peak"] == "scalar"
    res = neckopt.run_study(study, output=tmp_path / "out")
    runs = res.runs[res.runs["status"] == "ok"]
    fold = neckopt.open_results(tmp_path / "out")
    for _, row in runs.head(4).iterrows():
        t, d = fold.history(row["run"], "disp")
        assert row["swing"] == pytest.approx(d.max() - d.min(), rel=1e-12)
        assert row["vel_peak"] == pytest.approx(np.gradient(d, t).max())  # a history by expression, reduced
        assert row["stiff"] == pytest.approx((row["k"] + 1e-3 * row["k3"]) / row["c"])
        assert row["score"] == pytest.approx(2 * row["swing"] + row["acc_peak"] / 100)  # the composite, by hand
        assert row["twice"] == pytest.approx(2 * row["score"])


@pytest.mark.slow
def test_a_composite_constraint_is_met_on_the_metamodel_as_on_the_runs(tmp_path):
    """The two-bar truss with its two stress limits as one composite, max(stress1, stress2) <= 1:
    the same optimum as SLSQP on the true functions (the surfaces model the stresses; the
    composite is computed from their predictions)."""
    from scipy.optimize import minimize

    from neckopt.examples.analytic import two_bar_truss_f, two_bar_truss_g

    ref = minimize(
        two_bar_truss_f,
        [2, 1],
        method="SLSQP",
        bounds=[(0.2, 4), (0.1, 1.6)],
        constraints={"type": "ineq", "fun": lambda x: 1 - two_bar_truss_g(x)},
    )
    spec = {
        "name": "truss-composite",
        "parameters": {
            "x1": {"lower": 0.2, "upper": 4.0, "start": 2.0},
            "x2": {"lower": 0.1, "upper": 1.6, "start": 1.0},
        },
        "evaluator": {"type": "python", "function": "neckopt.examples.analytic:two_bar_truss"},
        "responses": {
            "weight": {"scalar": "weight"},
            "stress1": {"scalar": "stress1"},
            "stress2": {"scalar": "stress2"},
        },
        "composites": {"stress": "max(stress1, stress2)"},
        "objective": {"terms": [{"type": "response", "response": "weight"}]},
        "constraints": [{"response": "stress", "upper": 1.0}],
        "strategy": {"type": "srsm", "iterations": 15, "surface": "quadratic"},
        "analysis": {"report": False},
    }
    p = tmp_path / "truss.yaml"
    p.write_text(yaml.safe_dump(spec))
    res = neckopt.run_study(p, output=tmp_path / "out")
    best = res.runs.set_index("run").loc[res.best.run]
    assert res.best.feasible and best["stress"] == pytest.approx(max(best["stress1"], best["stress2"]))
    assert best["stress"] <= 1.0 + 1e-6 and res.best.objective == pytest.approx(ref.fun, rel=0.01)


@pytest.mark.parametrize(
    "change,where,fragment",
    [
        (
            {
                "responses": {
                    "disp": {"history": "disp"},
                    "acc": {"history": "acc"},
                    "acc_peak": {"expression": "max(ac)"},
                }
            },
            "responses.acc_peak.expression",
            "unknown name ac",
        ),
        ({"composites": {"x": "1 +"}}, "composites.x", "cannot read"),
        ({"composites": {"x": "derivative(disp)"}}, "composites.x", "a composite is a scalar"),
        ({"composites": {"a": "b + 1", "b": "a * 2"}}, "composites", "expressions that read each other"),
        ({"dependent": {"k": "2 * c"}}, "dependent.k", "both a dependent variable and a parameter"),
        ({"dependent": {"t2": "open('x')"}}, "dependent.t2", "unknown function 'open'"),
    ],
)
def test_expression_mistakes_are_located_errors(tmp_path, capsys, change, where, fragment):
    from neckopt.cli import main

    study = _oscillator(tmp_path, **change)
    assert main(["check", str(study)]) == 2
    err = capsys.readouterr().err
    assert f": {where}: " in err and fragment in err and "Traceback" not in err, err


def test_a_dependent_variable_fills_a_template(tmp_path):
    """``<<t2>>`` where ``t2 = 2*x`` (LS-OPT's dependent variables in an input deck)."""
    import json
    import sys

    (tmp_path / "deck.txt").write_text("x=<<x:.10g>> t2=<<t2:.10g>>\n")
    (tmp_path / "solver.py").write_text(
        "import re\nd = open('deck.txt').read()\nprint(float(re.search('t2=(\\\\S+)', d).group(1)))\n"
    )
    spec = {
        "name": "dep",
        "parameters": {"x": {"lower": 0.0, "upper": 2.0}},
        "dependent": {"t2": "2 * x"},
        "evaluator": {
            "type": "command",
            "files": ["deck.txt"],
            "copy": ["solver.py"],
            "command": [sys.executable, "solver.py"],
            "extract": {"v": {"reader": "stdout_float"}},
        },
        "responses": {"v": {"scalar": "v"}},
        "objective": {"terms": [{"type": "response", "response": "v"}]},
        "strategy": {"type": "doe", "design": "lhs", "points": 3},
        "analysis": {"report": False},
    }
    p = tmp_path / "dep.yaml"
    p.write_text(json.dumps(spec))
    res = neckopt.run_study(p, output=tmp_path / "out")
    assert np.allclose(res.runs["v"], 2 * res.runs["x"])
    deck = (tmp_path / "out" / "runs" / "1" / "deck.txt").read_text()
    x = float(res.runs.set_index("run").loc[1, "x"])
    assert deck == f"x={x:.10g} t2={2 * x:.10g}\n"


def test_curve_distances_of_loops_against_hand_computed_values():
    """A loop against itself sampled at other points is near 0; against itself moved up by a
    tenth of its height exactly 0.1 by Fréchet (curves scaled by the target's extent)."""
    from neckopt.objectives.curve import CurveDistanceTerm

    s = np.linspace(0, 2 * np.pi, 401)
    x, y = np.cos(s), np.sin(2 * s)  # a figure-eight loop
    fine = np.linspace(0, 2 * np.pi, 1001)
    for kind, tol in (("frechet", 0.01), ("dtw", 5.0), ("curve_mapping", 0.05)):
        term = CurveDistanceTerm("d", 1.0, "loop", x, y, 1.0, kind)
        assert term.from_run({"loop": (np.cos(fine), np.sin(2 * fine))}, {}) < tol, kind
    frechet = CurveDistanceTerm("d", 1.0, "loop", x, y, 1.0, "frechet")
    assert frechet.from_run({"loop": (x, y + 0.1 * np.ptp(y))}, {}) == pytest.approx(0.1, abs=1e-9)


@pytest.mark.slow
def test_a_dtw_term_on_a_crossplot_loop_identifies_the_stiffness(tmp_path):
    """The oscillator's acceleration against its displacement (a loop, crossplot by expression)
    matched by DTW to the truth's loop: optuna finds k within 5 % of its range."""
    from neckopt.examples.oscillator import TRUTH, integrate

    t, d, a = integrate(**TRUTH)
    np.savetxt(tmp_path / "loop.csv", np.column_stack([d, a]), delimiter=",", header="disp,acc", comments="")
    spec = {
        "name": "loop",
        "seed": 4,
        "parameters": {"k": {"lower": 500.0, "upper": 3000.0}},
        "constants": {"c": TRUTH["c"], "k3": TRUTH["k3"]},
        "evaluator": {"type": "python", "function": "neckopt.examples.oscillator:simulate"},
        "responses": {
            "disp": {"history": "disp"},
            "acc": {"history": "acc"},
            "loop": {"expression": "crossplot(disp, acc)"},
        },
        "targets": {"ref": {"file": "loop.csv", "time": "disp", "monotonic": False}},
        "objective": {"terms": [{"type": "dtw", "response": "loop", "target": "ref.acc"}]},
        "strategy": {"type": "direct", "sampler": "tpe", "budget": 40, "batch": 4},
        "analysis": {"report": False},
    }
    p = tmp_path / "loop.yaml"
    p.write_text(yaml.safe_dump(spec))
    res = neckopt.run_study(p, output=tmp_path / "out")
    assert abs(res.best.parameters["k"] - TRUTH["k"]) / 2500 < 0.05, res.best


# ------------------------------------------------------------------ expressions are total functions
@pytest.mark.parametrize(
    "text,fragment",
    [
        ("sqrt(x - 2)", "sqrt(-1.5): math domain error"),
        ("exp(2000 * x)", "exp(1000): OverflowError"),
        ("log(x - x)", "log(0): math domain error"),
        ("1 / (x - x)", "1 / 0: ZeroDivisionError"),
        ("(x - 1) ** 0.5", "(-0.5) ** 0.5 is not a real number"),
        ("1e308 * (x + 10)", "is not finite (inf)"),
        ("h / (x - 0.5)", "gives non-finite values at 1001 of 1001 samples"),
        ("s * 3 + x", "s is text ('abc'), not a number"),
        ("1 if h else x", "a history is neither true nor false"),
        ("h > x", "a history cannot be compared"),
    ],
)
def test_an_expression_that_cannot_be_computed_says_so_with_its_values(text, fragment):
    """No NaN, infinity, complex number or text comes out of an expression: √-1.5, e¹⁰⁰⁰ (beyond a
    float), log 0, 1/0, (-0.5)^½ (complex in Python), 1e308·10.5 are each an error that names the
    expression, what failed and the values it read."""
    with pytest.raises(ExpressionError) as err:
        Expression(text).evaluate({"x": 0.5, "h": SQ, "s": "abc"})
    said = str(err.value)
    assert said.startswith(repr(text)) and fragment in said and "x = 0.5" in said, said


@pytest.mark.parametrize(
    "text,fragment",
    [
        (" + ".join(["x"] * 600), "nests deeper than 100 levels"),
        ("-" * 600 + "x", "nests deeper than 100 levels"),
        ("-" * 5000 + "x", "nests too deep"),
        ("x + " * 3000 + "x", "characters; an expression is at most 10000"),
        ("2 << 10000", "the operator << is not allowed"),
        ("x & 1", "the operator & is not allowed"),
        ("x + 10 ** 400", "10 ** 400: OverflowError"),
        ("x + 1e400", "is not a finite float"),
        ("x + 0 * (4000000 ** 100000 % 7)", "4e+06 ** 100000: OverflowError"),
        ("x * sqrt(-1)", "sqrt(-1): math domain"),
        ("x + " + "9" * 5000, "cannot read"),
    ],
)
def test_an_expression_too_big_or_wrong_everywhere_is_refused_when_read(text, fragment):
    """Refused at ``check`` (the parse), not at run time: ~500 chained terms or signs ended in a
    RecursionError, a part that reads no name and cannot be computed (10⁴⁰⁰, √-1) would fail at
    every point, bit shifts built integers of thousands of digits, and 4000000**100000 took
    seconds a call (numbers are floats: it overflows at once)."""
    import time

    t0 = time.perf_counter()
    with pytest.raises(ExpressionError, match=re.escape(fragment)):
        Expression(text)
    assert time.perf_counter() - t0 < 1.0


def test_a_long_chain_of_composites_is_ordered_without_recursion():
    """3000 composites each reading the one before (a RecursionError in the recursive sort)."""
    from neckopt.expressions import expression_order

    chain = {f"c{i}": Expression(f"c{i - 1} + 1" if i else "1") for i in reversed(range(3000))}
    order = expression_order(chain)
    assert order == [f"c{i}" for i in range(3000)]


def _hartmann(tmp_path, **changes):
    changes.setdefault("strategy", {"type": "doe", "design": "lhs", "points": 4})
    return variant(STUDIES / "hartmann3.yaml", tmp_path, name="edges", **changes)


@pytest.mark.parametrize(
    "dependent,fragment", [("sqrt(x1 - 2)", "math domain error"), ("1 / (x1 - x1)", "ZeroDivisionError")]
)
def test_a_dependent_variable_that_cannot_be_computed_fails_the_run_before_the_evaluator(tmp_path, dependent, fragment):
    """The evaluator never sees NaN (sqrt(x - 2) on 0..1) and the driver does not crash (1/0): each
    run fails with the expression and the point's values, and the first runs failing alike stop
    the study (their messages differ only in their numbers)."""
    from neckopt.errors import StudyFailed

    log = tmp_path / "evaluations.log"
    study = _hartmann(tmp_path, dependent={"d": dependent}, evaluator__options={"log": str(log)})
    with pytest.raises(StudyFailed, match="the first 4 runs all failed with the same message"):
        neckopt.run_study(study, output=tmp_path / "out")
    runs = neckopt.open_results(tmp_path / "out").runs
    assert len(runs) == 4 and (runs["status"] == "failed").all()
    for _, row in runs.iterrows():
        assert row["message"].startswith(f"dependent variable 'd': {dependent!r}")
        assert fragment in row["message"]
        assert f"x1 = {row['x1']:.6g}" in row["message"]
    assert not log.exists()  # no run reached the evaluator


def test_a_composite_undefined_on_the_metamodel_stops_the_study_with_a_message(tmp_path):
    """f/(x1 - 0.5) at the start point x1 = 0.5: the start run fails, and the metamodel optimiser,
    starting there, meets the division by zero: the study ends ``failed`` with the expression and
    the point (it crashed the driver, leaving the study ``interrupted``)."""
    from neckopt.errors import StudyFailed

    study = _hartmann(
        tmp_path,
        composites={"c": "f / (x1 - 0.5)"},
        objective={"terms": [{"type": "response", "response": "c"}]},
        strategy={"type": "srsm", "iterations": 2, "surface": "linear"},
    )
    with pytest.raises(
        StudyFailed,
        match=r"composite 'c': 'f / \(x1 - 0.5\)': .* / 0: ZeroDivisionError.* "
        r"on the metamodel at x1 = 0.5, x2 = 0.5, x3 = 0.5",
    ):
        neckopt.run_study(study, output=tmp_path / "out")
    res = neckopt.open_results(tmp_path / "out")
    assert res.summary["state"] == "failed"
    start = res.runs.set_index("run").loc[1]
    assert start["status"] == "failed" and "ZeroDivisionError" in start["message"]


def test_the_metamodel_optimiser_past_its_time_limit_stops_the_study(tmp_path, monkeypatch):
    """With no time left, the first call on the metamodel ends the study with a message (an
    optimiser that never ends held the study for good)."""
    from neckopt.errors import StudyFailed

    monkeypatch.setattr("neckopt.strategy.surface.OPTIMIZER_SECONDS", 0.0)
    study = _hartmann(tmp_path, strategy={"type": "srsm", "iterations": 2, "surface": "linear"})
    with pytest.raises(
        StudyFailed,
        match=r"the metamodel optimiser of iteration 1 ran past its time limit "
        r"\(0 s\)",
    ):
        neckopt.run_study(study, output=tmp_path / "out")
    assert neckopt.open_results(tmp_path / "out").summary["state"] == "failed"


@pytest.mark.parametrize(
    "change,where,fragment",
    [
        (
            {"constants": {"label": "abc"}, "composites": {"c": "f + label * 3"}},
            "composites.c",
            "reads 'label', but the constant 'label' is text ('abc')",
        ),
        (
            {
                "parameters": {
                    "x1": {"lower": 0.0, "upper": 1.0},
                    "x2": {"lower": 0.0, "upper": 1.0},
                    "x3": {"choices": ["steel", "wood"]},
                },
                "dependent": {"d": "2 * x3"},
            },
            "dependent.d",
            "'x3' is a categorical parameter",
        ),
        (
            {
                "evaluator__function": "neckopt.examples.analytic:rosenbrock_residuals",
                "parameters": {"x1": {"lower": -1.0, "upper": 1.0}, "x2": {"lower": -1.0, "upper": 1.0}},
                "responses": {"residual": {"history": "residual"}},
                "composites": {"c": "max(residual) + 0.1 * integral(residual)"},
                "objective": {"terms": [{"type": "response", "response": "c"}]},
                "strategy": {"type": "srsm"},
            },
            "composites.c",
            "reads the history residual, which strategy 'srsm' cannot predict on its metamodels",
        ),
    ],
)
def test_expressions_that_would_fail_at_every_run_are_refused_by_check(tmp_path, capsys, change, where, fragment):
    """Text times 3 is text, a categorical parameter's value is a name, and the metamodel has no
    history to give a composite ("no value for residual" there): each passed check before."""
    from neckopt.cli import main

    study = _hartmann(tmp_path, **change)
    assert main(["check", str(study)]) == 2
    err = capsys.readouterr().err
    assert f": {where}: " in err and fragment in err and "Traceback" not in err, err


def test_a_composite_reading_a_history_is_computed_run_by_run_without_metamodels(tmp_path):
    """The same composite is fine where no metamodel predicts it (strategy direct computes it
    from each run): max + 0.1·integral of Rosenbrock's residual history (10 (x2 − x1²), 1 − x1 at
    t = 0, 1)."""
    study = _hartmann(
        tmp_path,
        evaluator__function="neckopt.examples.analytic:rosenbrock_residuals",
        parameters={"x1": {"lower": -1.0, "upper": 1.0}, "x2": {"lower": -1.0, "upper": 1.0}},
        responses={"residual": {"history": "residual"}},
        composites={"c": "max(residual) + 0.1 * integral(residual)"},
        objective={"terms": [{"type": "response", "response": "c"}]},
        strategy={"type": "direct", "sampler": "random", "budget": 3, "batch": 3},
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    for _, row in res.runs.iterrows():
        r = np.array([10 * (row["x2"] - row["x1"] ** 2), 1 - row["x1"]])
        assert row["c"] == pytest.approx(r.max() + 0.1 * 0.5 * (r[0] + r[1]), rel=1e-12)
