"""tools/shipped_summaries.py's verdicts: bit-identical, equivalent within a study's tolerances
(another CPU), or different."""

import importlib.util

from conftest import ROOT

spec = importlib.util.spec_from_file_location("shipped_summaries", ROOT / "tools" / "shipped_summaries.py")
shipped = importlib.util.module_from_spec(spec)
spec.loader.exec_module(shipped)

RECORD = {
    "evaluations": 71,
    "iterations": 10,
    "best_objective": 0.0100,
    "best_run": 70,
    "best_parameters": {"k": 1500.0, "c": 20.0},
    "intervals": {"k": 30.0},
}
RANGES = {"k": [500.0, 3000.0], "c": [5.0, 50.0]}


def found(**changes):
    return {**{k: RECORD[k] for k in shipped.FOUND}, "ranges": RANGES, **changes}


def test_a_bit_identical_result_is_identical():
    assert shipped.verdict(RECORD, found()) == ("identical", [])


def test_another_path_to_an_as_good_point_is_equivalent():
    """Another run id and count, an objective 1 % worse (tolerance 2 %), k 40 away (inside the
    wider of its interval, ±30, and 2 % of its range, ±50), c 0.5 away (2 % of its range: ±0.9)."""
    other = found(evaluations=83, best_run=80, best_objective=0.0101, best_parameters={"k": 1540.0, "c": 20.5})
    assert shipped.verdict(RECORD, other) == ("equivalent", [])


def test_a_worse_objective_or_a_parameter_outside_its_tolerance_is_different():
    worse = found(best_objective=0.0110)
    v, why = shipped.verdict(RECORD, worse)
    assert v == "DIFFERENT" and "best objective" in why[0]
    moved = found(best_parameters={"k": 1500.0, "c": 22.0})  # 2 % of c's range is 0.9
    v, why = shipped.verdict(RECORD, moved)
    assert v == "DIFFERENT" and why[0].startswith("c = 22")


def test_a_study_may_widen_its_tolerance_in_the_record():
    record = {**RECORD, "tolerance": {"objective": 0.2, "parameters": 0.1}}
    assert (
        shipped.verdict(record, found(best_objective=0.0110, best_parameters={"k": 1500.0, "c": 22.0}))[0]
        == "equivalent"
    )


def test_an_objective_at_its_noise_floor_is_compared_against_the_studys_absolute_floor():
    """A twin found to the solver's printed digits: 7.50e-11 against 7.27e-11 is 3 % worse but the
    same answer under the study's floor of 1e-9; 2e-9 is over it."""
    record = {**RECORD, "best_objective": 7.27e-11, "tolerance": {"objective_abs": 1e-9}}
    assert shipped.verdict(record, found(best_objective=7.50e-11)) == ("equivalent", [])
    assert shipped.verdict({**record, "tolerance": {}}, found(best_objective=7.50e-11))[0] == "DIFFERENT"
    v, why = shipped.verdict(record, found(best_objective=2e-9))
    assert v == "DIFFERENT" and "and 1e-09" in why[0]


def test_a_parameter_without_bounds_is_compared_by_a_share_of_its_value():
    """A Monte Carlo study's best sample (a distribution's variable, no range): the same sample on
    another CPU differs in its last digits (numpy's exp and log differ by CPU), which 2 % of its
    value allows; 3 % is over it."""
    record = {**RECORD, "best_parameters": {"peak": 28.1797877}}
    near = found(best_objective=0.0100001, best_parameters={"peak": 28.1797877 * (1 + 1e-8)})
    assert shipped.verdict(record, near) == ("equivalent", [])
    v, why = shipped.verdict(record, found(best_parameters={"peak": 28.1797877 * 1.03}))
    assert v == "DIFFERENT" and why[0].startswith("peak =")


def test_a_better_objective_is_better_and_its_parameters_are_not_compared():
    """Another CPU's path that ends in a better basin (paper-c-opt4: 56 % lower, its parameters
    elsewhere) is not a failure; --exact still counts it."""
    v, why = shipped.verdict(RECORD, found(best_objective=0.0050, best_parameters={"k": 900.0, "c": 40.0}))
    assert v == "better" and "better than the record" in why[0]
