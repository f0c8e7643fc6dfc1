"""Nothing silently wrong at the edges (issue 36): every design variable reaches the solver, an
unmet reliability target is not feasible, ``--resume`` needs a study, and points stay inside
their bounds."""

import json
import sys

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy.stats import norm

import neckopt
from neckopt.cli import main
from neckopt.errors import NeckoptError

SOLVER = "print('value', float(open('deck.k').read().split('x=')[1].split()[0]) ** 2)\n"


def _command_study(tmp_path, deck: str, extra=None, **evaluator):
    """A command study of parameters x and K whose solver reads x from deck.k."""
    (tmp_path / "solver.py").write_text(SOLVER)
    (tmp_path / "deck.k").write_text(deck)
    spec = {
        "name": "reach",
        "seed": 1,
        "parameters": {"x": {"lower": 0.0, "upper": 2.0}, "K": {"lower": 500.0, "upper": 3000.0}},
        "evaluator": {
            "type": "command",
            "files": ["deck.k"],
            "copy": ["solver.py"],
            "command": [sys.executable, "solver.py"],
            "extract": {"v": {"reader": "stdout_float"}},
            **evaluator,
        },
        "responses": {"v": {"scalar": "v"}},
        "objective": {"terms": [{"type": "response", "response": "v"}]},
        "strategy": {"type": "srsm", "iterations": 1},
        **(extra or {}),
    }
    p = tmp_path / "reach.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    return p


# ------------------------------------------------------------------ every variable reaches the solver
def test_a_command_study_whose_template_lacks_one_parameter_is_refused_by_check(tmp_path, capsys):
    study = _command_study(tmp_path, "x=<<x>>\n")
    assert main(["check", str(study)]) == 2
    err = capsys.readouterr().err
    line = next(i for i, t in enumerate(study.read_text().splitlines(), 1) if t.strip().startswith("K:"))
    assert f"reach.yaml:{line}: parameters.K: K reaches no solver input" in err, err
    assert "parameters.x" not in err
    # K given to the solver in any of the forms a run fills: a tag, a *PARAMETER card in either
    # format, an argument, a dependent variable read there
    for deck, extra, evaluator in [
        ("x=<<x>> k=<<K:.6g>>\n", None, {}),
        ("x=<<x>>\n*PARAMETER\nR K           1000.0\n", None, {}),
        ("x=<<x>>\n*PARAMETER\nR x0, 1.0, R k, 1000.0\n", None, {}),
        ("x=<<x>>\n", None, {"command": [sys.executable, "solver.py", "<<K>>"]}),
        ("x=<<x>> s=<<stiff>>\n", {"dependent": {"stiff": "2 * K"}}, {}),
    ]:
        study = _command_study(tmp_path, deck, extra, **evaluator)
        assert main(["check", str(study)]) == 0, capsys.readouterr().err
    # a placeholder "{K}" is not filled in a command evaluator's settings: K still reaches nothing
    assert main(["check", str(_command_study(tmp_path, "x=<<x>>\n", env={"K": "{K}"}))]) == 2
    assert "write <<K>> in a template" in capsys.readouterr().err
    assert (
        main(
            [
                "check",
                str(_command_study(tmp_path, "x=<<x>>\n*PARAMETER\nR K           1000.0\n", parameter_cards=False)),
            ]
        )
        == 2
    )


def test_a_parameter_card_the_rewrite_cannot_read_is_an_error_at_check_and_in_a_run(tmp_path, capsys):
    """LS-DYNA reads ``R K 1000.0`` (spaces, not 10-column fields) as one field: a run would leave
    K's value as it is, so the card is an error wherever it is met."""
    from neckopt.evaluators.templates import TemplateError, parameter_card_names, rewrite_parameter_cards

    for card in ("R K 1000.0", "R         K    1000.0", "R, K, 1000.0", "R K"):
        with pytest.raises(TemplateError, match=r"line 2: .* names K but not in LS-DYNA's format"):
            rewrite_parameter_cards(f"*PARAMETER\n{card}\n", {"K": 1500.0})
    with pytest.raises(TemplateError, match="defines K by an expression"):
        parameter_card_names("*PARAMETER_EXPRESSION\nR K       2*E\n", ["K"])
    with pytest.raises(TemplateError, match="long-format"):
        parameter_card_names("*PARAMETER +\nR K                 1000.0\n", ["K"])
    # what the rewrite reads, it rewrites: fixed columns (CRLF kept), free format, an expression reading K
    assert (
        rewrite_parameter_cards("*PARAMETER\r\nr k       1000.0\r\n", {"K": 1500.5})
        == "*PARAMETER\r\nr k           1500.5\r\n"
    )
    assert parameter_card_names("*PARAMETER_EXPRESSION\nR area    K*2\n", ["K"]) == set()
    study = _command_study(tmp_path, "x=<<x>>\n*PARAMETER\nR K 1000.0\n")
    assert main(["check", str(study)]) == 2
    err = capsys.readouterr().err
    assert "evaluator.files[0]: deck.k: line 3: 'R K 1000.0': the *PARAMETER card names K" in err, err


def _h3(tmp_path, name, parameters=None, constants=None, **strategy):
    spec = {
        "name": name,
        "seed": 1,
        "parameters": parameters or {f"x{i}": {"lower": 0.0, "upper": 1.0} for i in (1, 2, 3)},
        "constants": constants or {},
        "evaluator": {"type": "python", "function": "neckopt.examples.analytic:hartmann3"},
        "responses": {"f": {"scalar": "f"}},
        "objective": {"terms": [{"type": "response", "response": "f"}]},
        "strategy": {"type": "srsm", "iterations": 1, **strategy},
        "analysis": {"report": False},
    }
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    return p


@pytest.mark.slow
def test_a_python_study_whose_evaluator_ignores_one_parameter_is_told_after_its_first_iteration(tmp_path, capsys):
    """hartmann3 reads x1, x2, x3 and not K: the D-optimal design holds runs that differ in K
    alone, and their results are equal."""
    from neckopt.report.card import results_card

    params = {**{f"x{i}": {"lower": 0.0, "upper": 1.0} for i in (1, 2, 3)}, "K": {"lower": 500.0, "upper": 3000.0}}
    warning = "K changed no response: is it read by the solver?"
    assert main(["run", str(_h3(tmp_path, "h3k", params)), "--output", str(tmp_path / "k")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[err.index(f"warning: {warning}") - 1].startswith("iteration 1: "), err
    log = (tmp_path / "k" / "neckopt.log").read_text().splitlines()
    at = [i for i, t in enumerate(log) if t.endswith(f"warning: {warning}")]
    assert len(at) == 1 and " iteration 1: " in log[at[0] - 1]
    summary = json.loads((tmp_path / "k" / "summary.json").read_text())
    assert summary["warnings"] == [warning] and f"<p class='warning'>{warning}</p>" in results_card(summary)
    # every variable read: nothing to say
    assert main(["run", str(_h3(tmp_path, "h3")), "--output", str(tmp_path / "all")]) == 0
    assert "warning" not in capsys.readouterr().err
    assert "warnings" not in json.loads((tmp_path / "all" / "summary.json").read_text())


def test_check_trial_names_the_variables_when_no_response_moved(tmp_path, capsys):
    """K is the only parameter and hartmann3 does not read it (x1, x2, x3 are constants)."""
    study = _h3(
        tmp_path, "h3-const", {"K": {"lower": 500.0, "upper": 3000.0}}, constants={"x1": 0.1, "x2": 0.5, "x3": 0.8}
    )
    assert main(["check", "--trial", str(study)]) == 1
    out, err = capsys.readouterr()
    assert "trial run with every variable moved (K = 2000): ok" in out
    assert "neckopt: K changed no response: is it read by the solver?" in err
    assert main(["check", "--trial", str(_h3(tmp_path, "h3"))]) == 0
    out, err = capsys.readouterr()
    assert "(x1 = 0.6, x2 = 0.6, x3 = 0.6): ok" in out and "changed no response" not in err


# ---------------------------------------------------------------------------- reliability
@pytest.mark.slow
def test_an_unmet_reliability_target_makes_the_design_infeasible_and_the_run_exit_1(tmp_path):
    """P(x1 + 2 x2 − x3 < 10) ≤ 1e-4 with x1, x2 ~ N(d, 0.5) in [0, 4], x3 ~ N(0, 1): the best
    design (4, 4) reaches Φ(−(12 − 10) / 1.5) = 0.091 (examples.reliability.linear_capacity)."""
    from conftest import run_cli
    from neckopt.report.card import results_card

    normal = {"type": "normal", "std": 0.5}
    spec = {
        "name": "rbdo-unmet",
        "seed": 1,
        "parameters": {
            "x1": {"lower": 0.0, "upper": 4.0, "start": 2.0, "distribution": normal},
            "x2": {"lower": 0.0, "upper": 4.0, "start": 2.0, "distribution": normal},
            "x3": {"noise": True, "distribution": {"type": "normal", "mean": 0.0, "std": 1.0}},
        },
        "evaluator": {"type": "python", "function": "neckopt.examples.reliability:linear_capacity"},
        "responses": {"cost": {"scalar": "cost"}, "capacity": {"scalar": "capacity"}},
        "objective": {"terms": [{"type": "response", "response": "cost"}]},
        "constraints": [{"response": "capacity", "lower": 10.0, "probability": 1e-4}],
        "strategy": {"type": "srsm", "iterations": 3, "reliability_samples": 50},
        "analysis": {"report": False},
    }
    study = tmp_path / "rbdo.yaml"
    study.write_text(yaml.safe_dump(spec, sort_keys=False))
    r = run_cli("run", study, "--output", tmp_path / "out")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    best = summary["best"]
    assert best["parameters"]["x1"] == best["parameters"]["x2"] == 4.0
    check = pd.read_csv(tmp_path / "out" / "reliability_check.csv").iloc[0]
    exact = norm.cdf(-2.0 / 1.5)
    assert check["ci_low"] <= exact <= check["ci_high"] and check["verdict"] == "violated"
    assert summary["state"] == "finished" and best["feasible"] is False
    assert best["infeasible"].startswith("P(capacity_lower) ")
    assert "above its target 0.0001" in best["infeasible"]
    assert r.returncode == 1, r.stderr
    assert "neckopt: the best design is not feasible: P(capacity_lower)" in r.stderr
    assert "<td>no: P(capacity_lower)" in results_card(summary)
    res = neckopt.open_results(tmp_path / "out")
    assert res.best.feasible is False and res.best.infeasible == best["infeasible"]
    res.close()


# ---------------------------------------------------------------------------- --resume
def test_resume_on_a_folder_without_a_study_is_refused_and_creates_nothing(tmp_path, capsys):
    study = _h3(tmp_path, "h3")
    with pytest.raises(NeckoptError, match="no study to resume here"):
        neckopt.run_study(study, output=tmp_path / "typo", resume=True)
    assert not (tmp_path / "typo").exists()
    assert main(["run", str(study), "--output", str(tmp_path / "typo"), "--resume"]) == 2
    assert "typo: no study to resume here (no neckopt.db)" in capsys.readouterr().err


@pytest.mark.slow
def test_a_refused_run_leaves_the_study_in_its_folder_as_it_was(tmp_path):
    study = _h3(tmp_path, "h3")
    neckopt.run_study(study, output=tmp_path / "out")
    before = (tmp_path / "out" / "summary.json").read_text()
    with pytest.raises(NeckoptError, match="add --resume"):
        neckopt.run_study(study, output=tmp_path / "out")
    assert (tmp_path / "out" / "summary.json").read_text() == before
    assert json.loads(before)["state"] == "finished"


# ---------------------------------------------------------------------------- bounds
LOW, HIGH = 0.3, 0.723  # centre ± width / 2 rounds to 0.29999999999999993 at z = -1


def test_a_design_at_its_region_s_corners_stays_inside_it():
    from neckopt.doe import make_design
    from neckopt.space import Region

    region = Region(np.array([LOW, 0.0]), np.array([HIGH, 1.0]))
    assert region.from_unit(np.array([-1.0, -1.0]))[0] < LOW  # the rounding this is about
    X = make_design("full_factorial", region, 4, "linear", 1)
    assert X[:, 0].min() == LOW and X[:, 0].max() == HIGH and region.contains(X, tol=0.0).all()


def test_points_1_ulp_outside_their_bounds_reach_the_evaluator_inside_and_draws_are_left_alone(tmp_path):
    """As an optimiser or a design would hand them over: the evaluator (its log of the values it
    got) and the store see the bounds; a draw of a distribution (role ``sample``) is not a design."""
    from neckopt.store import Store
    from neckopt.strategy import Context
    from neckopt.strategy.context import close_workers, workers

    log = tmp_path / "evaluated.log"
    spec = yaml.safe_load(_h3(tmp_path, "h3").read_text())
    spec["parameters"]["x1"] = {"lower": LOW, "upper": HIGH}
    spec["evaluator"]["options"] = {"log": str(log)}
    path = tmp_path / "h3-ulp.yaml"
    path.write_text(yaml.safe_dump(spec))
    study = neckopt.load_study(path)
    store = Store(tmp_path / "out")
    evs, exs = workers(study, tmp_path / "out")
    try:
        ctx = Context(study, store, evs, exs)
        out = np.array(
            [
                [np.nextafter(LOW, -1.0), np.nextafter(1.0, 2.0), 0.5],
                [np.nextafter(HIGH, 2.0), np.nextafter(0.0, -1.0), 0.5],
            ]
        )
        recs = ctx.evaluate(out, 1, "doe")
        draw = ctx.evaluate(np.array([[LOW - 0.01, 0.5, 0.5]]), 1, "sample")[0]
    finally:
        close_workers(evs, exs)
    seen = [json.loads(line) for line in log.read_text().splitlines()]
    got = [{k: float.fromhex(v) for k, v in p.items()} for p in seen]
    assert got[0] == {"x1": LOW, "x2": 1.0, "x3": 0.5} and got[1] == {"x1": HIGH, "x2": 0.0, "x3": 0.5}
    assert [list(r.x) for r in recs] == [[LOW, 1.0, 0.5], [HIGH, 0.0, 0.5]]
    assert got[2]["x1"] == LOW - 0.01 and draw.x[0] == LOW - 0.01
    stored = store.db.execute("SELECT params FROM runs ORDER BY id")
    assert [json.loads(r["params"])["x1"] for r in stored] == [LOW, HIGH, LOW - 0.01]
    store.close()


def test_a_study_s_design_runs_inside_the_bounds(tmp_path):
    log = tmp_path / "evaluated.log"
    spec = yaml.safe_load(_h3(tmp_path, "h3").read_text())
    spec["parameters"]["x1"] = {"lower": LOW, "upper": HIGH}
    spec["evaluator"]["options"] = {"log": str(log)}
    spec["strategy"] = {"type": "doe", "design": "full_factorial", "surface": "linear"}
    path = tmp_path / "h3-doe.yaml"
    path.write_text(yaml.safe_dump(spec))
    neckopt.run_study(path, output=tmp_path / "out")
    x1 = [float.fromhex(json.loads(line)["x1"]) for line in log.read_text().splitlines()]
    assert min(x1) == LOW and max(x1) == HIGH
