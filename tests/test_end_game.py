"""SRSM's end-game (issue #21 item 2): a study the tolerances would end unfinished goes on until
its best objective stops improving beyond the threshold; in it, the region follows a valley
instead of zooming into it; the surfaces' identifiability is what a report would say."""

from types import SimpleNamespace

import numpy as np
import pytest
import yaml

import neckopt
from neckopt.objectives.least_squares import identifiability_table, surface_identifiability
from neckopt.space import Region
from neckopt.strategy.domain_reduction import end_game_range


def _rosenbrock_study(tmp_path, log=None, **strategy):
    """Rosenbrock as least squares (its minimum 0 at (1, 1), at the end of the curved valley),
    from the classic start (-1.2, 1), with tolerances loose enough to stop it in the valley."""
    (tmp_path / "zero.csv").write_text("time,residual\n0,0\n1,0\n")
    study = {
        "name": "rosenbrock-ls",
        "seed": 1,
        "parameters": {
            "x1": {"lower": -2.0, "upper": 2.0, "start": -1.2},
            "x2": {"lower": -1.0, "upper": 3.0, "start": 1.0},
        },
        "evaluator": {"type": "python", "function": "neckopt.examples.analytic:rosenbrock_residuals"},
        "responses": {"residual": {"history": "residual"}},
        "targets": {"zero": {"file": "zero.csv", "time": "time"}},
        "objective": {
            "terms": [{"type": "curve_mse", "response": "residual", "target": "zero.residual", "scale": 1.0}]
        },
        "ratings": [],
        "analysis": {"report": False},
        "strategy": {
            "type": "srsm",
            "iterations": 10,
            "surface": "linear",
            "tolerance": {"design": 0.01, "objective": 0.3, "combine": "or"},
            **strategy,
        },
    }
    if log:
        study["evaluator"]["options"] = {"log": str(log)}
    path = tmp_path / f"study-{len(list(tmp_path.glob('study-*.yaml')))}.yaml"
    path.write_text(yaml.safe_dump(study))
    return path


def _rosenbrock(tmp_path, **strategy):
    path = _rosenbrock_study(tmp_path, **strategy)
    return neckopt.run_study(path, output=path.with_suffix(""))


@pytest.mark.slow
def test_the_end_game_finishes_a_valley_the_tolerances_left_and_stops_when_the_improvement_is_gone(tmp_path):
    plain = _rosenbrock(tmp_path)
    assert plain.stop_reason.startswith("converged") and plain.best.objective > 1e-4
    eg = _rosenbrock(tmp_path, end_game={"iterations": 15})
    assert eg.stop_reason.startswith("at iteration") and "end-game over" in eg.stop_reason
    assert eg.best.objective < plain.best.objective / 100
    x = eg.best.parameters
    assert abs(x["x1"] - 1.0) < 1e-3 and abs(x["x2"] - 1.0) < 1e-3  # the known optimum
    assert plain.summary["iterations"] < eg.summary["iterations"] < 10 + 15


@pytest.mark.slow
def test_an_end_game_whose_improvements_stay_under_the_noise_changes_nothing(tmp_path):
    plain = _rosenbrock(tmp_path)
    quiet = _rosenbrock(tmp_path, end_game={"iterations": 15, "noise": 1e6})
    assert quiet.stop_reason == plain.stop_reason
    assert quiet.summary["evaluations"] == plain.summary["evaluations"]
    assert quiet.best.objective == plain.best.objective


@pytest.mark.slow
def test_a_study_killed_in_its_end_game_resumes_to_the_same_answer_without_running_a_point_twice(tmp_path):
    import json

    from conftest import kill_repeatedly, resume_matches_reference

    (tmp_path / "ref").mkdir()
    ref = _rosenbrock_study(tmp_path / "ref", log=tmp_path / "ref.log", end_game={"iterations": 15})
    neckopt.run_study(ref, output=tmp_path / "ref-out")
    reference = json.loads((tmp_path / "ref-out" / "summary.json").read_text())
    assert reference["evaluations"] > 60  # the main phase ends at 48 (the test above)
    study, log = (
        _rosenbrock_study(tmp_path, log=tmp_path / "killed.log", end_game={"iterations": 15}),
        tmp_path / "killed.log",
    )
    in_flight = kill_repeatedly(study, tmp_path / "out", log, (52, 12))  # in the end-game, twice
    resume_matches_reference(study, tmp_path / "out", log, reference, in_flight)


def test_the_end_game_region_grows_on_the_edge_and_keeps_the_weak_direction():
    space = SimpleNamespace(lower=np.zeros(3), upper=np.full(3, 10.0))
    region = Region(np.array([2.0, 2.0, 2.0]), np.array([4.0, 4.0, 4.0]))
    r_prev = np.full(3, 2.0)
    # x0 on the region's upper edge: grows by 1/eta; x1 inside: zooms by eta; x2 inside but kept
    r = end_game_range(
        space, region, np.array([4.0, 3.0, 3.0]), r_prev, eta=0.5, min_range=0.01, keep=np.array([False, False, True])
    )
    np.testing.assert_allclose(r, [4.0, 1.0, 2.0])
    # an edge that is the space's bound is no reason to grow; nor past the whole range
    region = Region(np.array([0.0, 2.0, 0.0]), np.array([2.0, 4.0, 10.0]))
    r = end_game_range(space, region, np.array([0.0, 2.0, 5.0]), np.array([2.0, 2.0, 10.0]), eta=0.5)
    np.testing.assert_allclose(r, [1.0, 4.0, 5.0])


def test_the_surfaces_identifiability_is_the_closed_form_of_a_linear_residual():
    """r(x) = (A x - y) / scale with a known A: the table from the surfaces' prediction equals
    the one from A itself, and two nearly dependent columns are flagged."""
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 50)
    A = np.column_stack([np.sin(4 * t), np.sin(4 * t) * (1 + 1e-7 * t), np.cos(2 * t)])
    y = A @ np.array([1.0, 2.0, 0.5]) + 0.01 * rng.standard_normal(len(t))
    term = SimpleNamespace(name="c", kind="curve_mse", weight=2.0, t=t, scale=3.0, residuals=lambda m: (m - y) / 3.0)
    model = SimpleNamespace(predict=lambda x: {"c": A @ x}, jacobian=lambda x: {"c": A})
    composite = SimpleNamespace(curve_terms=[term])
    x = np.array([1.0, 2.0, 0.5])
    lower, upper = np.zeros(3), np.array([4.0, 4.0, 1.0])
    got = surface_identifiability(composite, model, x, ["a", "b", "c"], lower, upper)
    w = np.sqrt(2.0 / len(t)) / 3.0
    s = np.linalg.svd(w * A * (upper - lower)[None, :], compute_uv=False)
    assert got["condition_number"].iloc[0] == pytest.approx(s[0] / s[-1], rel=1e-6)
    assert list(got["determined"]) == [False, False, True]
    from neckopt.objectives.least_squares import confidence_intervals

    ci = confidence_intervals(x, w * (A @ x - y), w * A, ["a", "b", "c"])
    want = identifiability_table(ci, w * A, lower, upper)
    np.testing.assert_allclose(got["interval_width_of_range"], want["interval_width_of_range"], rtol=1e-6)


def test_bench_budgets_the_end_game_and_gives_neckopt_only_the_main_iterations():
    from conftest import STUDIES
    from neckopt.bench.methods import iterations_within, max_iterations
    from neckopt.study import load_study

    study = load_study(STUDIES / "headneck" / "twin-apf-3.yaml", check_evaluator=False)
    st = study.spec.strategy
    assert max_iterations(study) == st.iterations + st.end_game.iterations
    per = 7
    assert iterations_within(study, 1 + max_iterations(study) * per) == st.iterations
