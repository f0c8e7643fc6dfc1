"""SRSM and single-stage studies end to end, against known answers."""

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import neckopt
from conftest import STUDIES, run_cli, variant
from neckopt.errors import NeckoptError, OutputInUseError
from neckopt.examples.oscillator import TRUTH
from neckopt.store import Store

RANGES = {"k": 2500.0, "c": 45.0, "k3": 2.0e6}


def _errors(best):
    return {n: abs(best.parameters[n] - TRUTH[n]) / RANGES[n] for n in TRUTH}


@pytest.mark.slow
def test_twin_identification_within_2_percent_of_ranges_in_10_iterations(tmp_path):
    res = neckopt.run_study(STUDIES / "twin-oscillator.yaml", output=tmp_path / "out")
    assert res.summary["iterations"] <= 10
    errs = _errors(res.best)
    assert max(errs.values()) < 0.02, errs
    its = pd.read_csv(tmp_path / "out" / "iterations.csv")
    assert {
        "lower_k",
        "upper_k",
        "k",
        "predicted_objective",
        "computed_objective",
        "design_change",
        "objective_change",
    } <= set(its.columns)
    # the region shrinks around the truth
    assert its["upper_k"].iloc[-1] - its["lower_k"].iloc[-1] < 0.2 * RANGES["k"]
    runs = pd.read_csv(tmp_path / "out" / "runs.csv")
    assert list(runs.columns[:8]) == ["run", "iteration", "role", "round", "status", "k", "c", "k3"]
    assert set(runs["role"]) == {"start", "doe", "verify"}
    for f in (
        "correlation.csv",
        "correlation_spearman.csv",
        "anova.csv",
        "confidence.csv",
        "report.html",
        "plots/correlation_pearson.png",
        "study.yaml",
        "neckopt.db",
    ):
        assert (tmp_path / "out" / f).exists(), f
    ci = pd.read_csv(tmp_path / "out" / "confidence.csv")
    assert list(ci["parameter"]) == ["k", "c", "k3"] and np.all(ci["lower"] < ci["upper"])
    # the three are identified within 2 % of their ranges: the data determine them
    ident = pd.read_csv(tmp_path / "out" / "identifiability.csv")
    assert ident["determined"].all() and (ident["interval_width_of_range"] < 0.1).all()
    prof = pd.read_csv(tmp_path / "out" / "profiles.csv")
    for n in ("k", "c", "k3"):  # the profile's lowest bin holds the truth
        p = prof[prof["parameter"] == n]
        low = p.iloc[int(np.nanargmin(p["best_objective"]))]
        assert (
            low["bin_lower"] - 1e-9 <= TRUTH[n] <= low["bin_upper"] + 1e-9
            or min(abs(low["bin_lower"] - TRUTH[n]), abs(low["bin_upper"] - TRUTH[n])) < 0.06 * RANGES[n]
        ), (n, low)


@pytest.mark.slow
def test_hartmann3_within_1_percent_of_the_known_minimum(tmp_path):
    res = neckopt.run_study(STUDIES / "hartmann3.yaml", output=tmp_path / "out")
    assert res.best.objective == pytest.approx(-3.86278, rel=0.01)


def _counting_rounds(monkeypatch):
    """The batches handed to the executors, counted where they are handed over."""
    from neckopt.execution.base import Executor

    batches, real = [], Executor.run

    def run(self, evaluator, jobs):
        batches.append(len(jobs))
        yield from real(self, evaluator, jobs)

    monkeypatch.setattr(Executor, "run", run)
    return batches


@pytest.mark.slow
def test_batched_verification_makes_10_iterations_11_rounds_of_the_same_points(tmp_path, monkeypatch):
    """Each iteration's predicted optimum runs with the next design (and the start point with the
    first): 10 iterations in 11 rounds, against 21 with ``verify: alone``.  A study that runs to
    its iteration limit evaluates the same points either way (the next region needs only where
    the optimum is), so the answer is the same."""
    from conftest import QUICK_ASA

    batches = _counting_rounds(monkeypatch)
    res = {}
    for mode in ("batched", "alone"):
        study = variant(
            STUDIES / "twin-oscillator.yaml", tmp_path, name=f"twin-{mode}", strategy__verify=mode, **QUICK_ASA
        )
        batches.clear()
        res[mode] = neckopt.run_study(study, output=tmp_path / mode)
        assert res[mode].summary["iterations"] == 10
        assert res[mode].summary["rounds"] == len(batches) == {"batched": 11, "alone": 21}[mode]
    runs = {m: pd.read_csv(tmp_path / m / "runs.csv") for m in res}
    points = {m: sorted(map(tuple, r[["k", "c", "k3"]].to_numpy())) for m, r in runs.items()}
    assert points["batched"] == points["alone"]
    assert res["batched"].best.objective == res["alone"].best.objective
    b = runs["batched"]
    for k in range(1, 10):  # iteration k's verification in the round of iteration k+1's design
        verify = b.query(f"role == 'verify' and iteration == {k}")["round"].item()
        assert set(b.query(f"role == 'doe' and iteration == {k + 1}")["round"]) == {verify}
    assert b.query("role == 'verify' and iteration == 10")["round"].item() == 11
    assert b.query("role == 'start'")["round"].item() == 1 == b.query("iteration == 1 and role == 'doe'")["round"].min()


@pytest.mark.slow
def test_a_stop_decided_when_the_verification_arrives_completes_the_iteration_run_with_it(tmp_path, monkeypatch):
    """Hartmann-3 converges after 9 iterations with ``verify: alone``; batched, iteration 10's
    design already ran beside iteration 9's verification, so iteration 10 is fitted and verified
    (alone, the only lone round) and the study stops there, no worse than the two-round loop."""
    batches = _counting_rounds(monkeypatch)
    res = {}
    for mode in ("alone", "batched"):
        study = variant(STUDIES / "hartmann3.yaml", tmp_path, name=f"h3-{mode}", strategy__verify=mode)
        batches.clear()
        res[mode] = neckopt.run_study(study, output=tmp_path / mode)
        res[mode].batches = list(batches)
    alone, batched = res["alone"].summary, res["batched"].summary
    assert alone["stop_reason"].startswith("converged") and alone["iterations"] < 10
    assert batched["iterations"] == alone["iterations"] + 1
    assert batched["stop_reason"].startswith("converged")
    assert f"at iteration {alone['iterations']}" in batched["stop_reason"]
    assert batched["rounds"] == len(res["batched"].batches) == batched["iterations"] + 1
    assert res["batched"].batches[-1] == 1  # the last verification alone
    # two rounds an iteration (and the start), less where a verification point had been run already
    assert alone["rounds"] == len(res["alone"].batches) >= 2 * alone["iterations"] - 1
    assert res["batched"].best.objective <= res["alone"].best.objective
    iterations = pd.read_csv(tmp_path / "batched" / "iterations.csv")["iteration"]
    assert iterations.tolist() == list(range(1, batched["iterations"] + 1))


@pytest.mark.slow
def test_twin_converges_with_20_percent_of_runs_raising(tmp_path):
    study = variant(
        STUDIES / "twin-oscillator.yaml", tmp_path, name="twin-failing", evaluator__options={"fail_rate": 0.2}
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    runs = pd.read_csv(tmp_path / "out" / "runs.csv")
    n_failed = int((runs["status"] == "failed").sum())
    assert n_failed > 0 and res.summary["failed"] == n_failed
    assert sum(res.summary["failed_per_iteration"].values()) == n_failed
    assert runs.loc[runs["status"] == "failed", "message"].str.contains("injected failure").all()
    assert max(_errors(res.best).values()) < 0.02


@pytest.mark.slow
def test_single_stage_quadratic_surface_finds_the_exact_optimum_of_a_quadratic(tmp_path):
    study = tmp_path / "booth.yaml"
    study.write_text("""
name: booth
parameters:
  x1: {lower: -10, upper: 10}
  x2: {lower: -10, upper: 10}
evaluator: {type: python, function: "neckopt.examples.analytic:booth"}
responses: {f: {scalar: f}}
objective: {terms: [{type: response, response: f}]}
strategy: {type: single_stage, surface: quadratic, design: full_factorial}
""")
    res = neckopt.run_study(study, output=tmp_path / "out")
    assert res.summary["iterations"] == 1 and res.summary["stop_reason"] == "single stage completed"
    assert [res.summary["final_optimum"]["x1"], res.summary["final_optimum"]["x2"]] == pytest.approx([1, 3], abs=1e-4)
    assert res.best.objective == pytest.approx(0.0, abs=1e-7)
    assert len(res.runs) == 10  # 3x3 grid + verification


@pytest.mark.slow
def test_constrained_srsm_two_bar_truss_meets_constraints_near_the_slsqp_optimum(tmp_path):
    from scipy.optimize import minimize

    from neckopt.examples.analytic import two_bar_truss_f, two_bar_truss_g

    ref = minimize(
        two_bar_truss_f,
        [2, 1],
        method="SLSQP",
        bounds=[(0.2, 4), (0.1, 1.6)],
        constraints={"type": "ineq", "fun": lambda x: 1 - two_bar_truss_g(x)},
    )
    study = tmp_path / "truss.yaml"
    study.write_text("""
name: truss
parameters:
  x1: {lower: 0.2, upper: 4.0, start: 2.0}
  x2: {lower: 0.1, upper: 1.6, start: 1.0}
evaluator: {type: python, function: "neckopt.examples.analytic:two_bar_truss"}
responses: {weight: {scalar: weight}, stress1: {scalar: stress1}, stress2: {scalar: stress2}}
objective: {terms: [{type: response, response: weight}]}
constraints: [{response: stress1, upper: 1.0}, {response: stress2, upper: 1.0}]
strategy: {type: srsm, iterations: 15, surface: quadratic}
""")
    res = neckopt.run_study(study, output=tmp_path / "out")
    assert res.best.feasible
    runs = res.runs.set_index("run")
    assert runs.loc[res.best.run, "stress1"] <= 1.0 + 1e-6
    assert res.best.objective == pytest.approx(ref.fun, rel=0.01)


@pytest.mark.slow
def test_same_seed_same_result_with_one_or_two_jobs(tmp_path):
    study = variant(STUDIES / "hartmann3.yaml", tmp_path)
    a = neckopt.run_study(study, output=tmp_path / "a", jobs=1)
    b = neckopt.run_study(study, output=tmp_path / "b", jobs=2)
    sa = json.loads((tmp_path / "a" / "summary.json").read_text())
    sb = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert sa == sb
    pd.testing.assert_frame_equal(a.runs.drop(columns=["wall_time"]), b.runs.drop(columns=["wall_time"]))


@pytest.mark.slow
def test_an_output_folder_with_results_needs_resume_and_a_busy_one_is_refused(tmp_path):
    out, study = tmp_path / "out", variant(STUDIES / "hartmann3.yaml", tmp_path)
    neckopt.run_study(study, output=out)
    with pytest.raises(NeckoptError, match="--resume"):
        neckopt.run_study(study, output=out)
    busy = Store(tmp_path / "busy")  # holds the lock as a running study would
    try:
        with pytest.raises(OutputInUseError, match="in use"):
            neckopt.run_study(study, output=tmp_path / "busy")
        r = run_cli("run", study, "--output", tmp_path / "busy")
        assert r.returncode == 2 and "in use by another neckopt run" in r.stderr and "Traceback" not in r.stderr
    finally:
        busy.close()


@pytest.mark.slow
def test_resume_of_a_finished_study_evaluates_nothing_and_gives_the_same_summary(tmp_path):
    out, study = tmp_path / "out", variant(STUDIES / "hartmann3.yaml", tmp_path)
    neckopt.run_study(study, output=out)
    first = json.loads((out / "summary.json").read_text())
    n = len(pd.read_csv(out / "runs.csv"))
    neckopt.run_study(study, output=out, resume=True)
    assert json.loads((out / "summary.json").read_text()) == first
    assert len(pd.read_csv(out / "runs.csv")) == n


def test_a_changed_evaluator_cannot_reuse_stored_runs(tmp_path):
    out = tmp_path / "out"
    neckopt.run_study(variant(STUDIES / "hartmann3.yaml", tmp_path, strategy__iterations=2), output=out)
    changed = variant(STUDIES / "hartmann3.yaml", tmp_path, strategy__iterations=2, evaluator__options={"shift": 0.1})
    with pytest.raises(NeckoptError, match="changed since .*: the evaluator settings\\. Restore"):
        neckopt.run_study(changed, output=out, resume=True)


@pytest.mark.slow
def test_resume_refuses_a_study_whose_bounds_or_seed_changed_and_names_them(tmp_path):
    """Without this, narrowed bounds resumed into a mix of old and new runs whose best lay
    outside the new bounds."""
    out = tmp_path / "out"
    study = variant(STUDIES / "hartmann3.yaml", tmp_path, strategy__iterations=2)
    neckopt.run_study(study, output=out)
    changed = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        strategy__iterations=2,
        seed=2,
        parameters__x1={"lower": 0.2, "upper": 1.0},
    )
    r = run_cli("run", changed, "--output", out, "--resume")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "the parameters (names, bounds, starts, types); the seed" in r.stderr


@pytest.mark.slow
def test_resume_with_more_iterations_continues_to_the_result_of_one_longer_run(tmp_path):
    short = variant(STUDIES / "hartmann3.yaml", tmp_path, name="h", strategy__iterations=2)
    neckopt.run_study(short, output=tmp_path / "a")
    longer = variant(
        STUDIES / "hartmann3.yaml", tmp_path, name="h", strategy__iterations=4, execution={"jobs": 2}
    )  # execution may change too
    neckopt.run_study(longer, output=tmp_path / "a", resume=True)
    neckopt.run_study(longer, output=tmp_path / "b")
    a, b = (json.loads((tmp_path / f / "summary.json").read_text()) for f in "ab")
    assert a["best"] == b["best"] and a["iterations"] == b["iterations"] == 4
    assert len(pd.read_csv(tmp_path / "a" / "runs.csv")) == len(pd.read_csv(tmp_path / "b" / "runs.csv"))
    fewer = variant(STUDIES / "hartmann3.yaml", tmp_path, name="h", strategy__iterations=1)
    neckopt.run_study(fewer, output=tmp_path / "a", resume=True)  # replays 1, keeps the runs
    assert len(pd.read_csv(tmp_path / "a" / "iterations.csv")) == 1
    assert len(pd.read_csv(tmp_path / "a" / "runs.csv")) == len(pd.read_csv(tmp_path / "b" / "runs.csv"))


def _python_study(folder, points=4):
    """A one-parameter DOE study of ``model_fn:f`` (a module the test writes) in ``folder``."""
    study = folder / "s.yaml"
    study.write_text(
        "name: s\nparameters:\n  x: {lower: 0, upper: 1}\n"
        "evaluator: {type: python, function: 'model_fn:f'}\nresponses:\n  y: {scalar: y}\n"
        "objective:\n  terms: [{type: response, response: y}]\n"
        f"strategy: {{type: doe, points: {points}}}\nanalysis: {{plot_files: [], report: false}}\n"
    )
    return study


def test_resume_refuses_runs_made_by_another_version_of_the_evaluator_function(tmp_path):
    (tmp_path / "model_fn.py").write_text("def f(p):\n    return {'scalars': {'y': (p['x'] - 0.3) ** 2}}\n")
    study = _python_study(tmp_path)
    neckopt.run_study(study, output=tmp_path / "out")
    (tmp_path / "model_fn.py").write_text("def f(p):\n    return {'scalars': {'y': (p['x'] - 0.4) ** 2}}\n")
    with pytest.raises(NeckoptError, match="the module model_fn"):
        neckopt.run_study(study, output=tmp_path / "out", resume=True)


def test_resume_sees_an_edit_to_a_helper_module_the_function_imports_but_not_to_an_unrelated_file(tmp_path):
    (tmp_path / "model_fn.py").write_text(
        "from helpers import shift\ndef f(p):\n    return {'scalars': {'y': (p['x'] - shift()) ** 2}}\n"
    )
    (tmp_path / "helpers.py").write_text("def shift():\n    return 0.3\n")
    (tmp_path / "notes.py").write_text("A = 1\n")
    study = _python_study(tmp_path)
    neckopt.run_study(study, output=tmp_path / "out")
    (tmp_path / "notes.py").write_text("A = 2\n")
    neckopt.run_study(study, output=tmp_path / "out", resume=True)  # not imported: accepted
    (tmp_path / "helpers.py").write_text("def shift():\n    return 0.4\n")
    with pytest.raises(NeckoptError, match="the module model_fn"):
        neckopt.run_study(study, output=tmp_path / "out", resume=True)


@pytest.mark.slow
def test_cli_run_prints_the_result_and_report_rebuilds(tmp_path):
    r = run_cli("run", variant(STUDIES / "hartmann3.yaml", tmp_path), "--output", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    assert "best: run" in r.stdout and "iteration 1:" in r.stderr
    assert (tmp_path / "out" / "correlation.csv").exists()
    assert not (tmp_path / "out" / "report.html").exists()  # analysis.report: false
    r = run_cli("report", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "out" / "report.html").exists()
    res = neckopt.open_results(tmp_path / "out")
    assert res.best.objective == pytest.approx(-3.86278, rel=0.01)
    res.close()
    r = run_cli("run", variant(STUDIES / "hartmann3.yaml", tmp_path), "--output", tmp_path / "out", "--resume")
    assert r.returncode == 0, r.stderr
    assert not (tmp_path / "out" / "report.html").exists()  # no stale report beside new runs


@pytest.mark.slow
def test_a_reader_that_leaves_early_ends_neither_the_study_nor_in_a_traceback(tmp_path):
    """`neckopt run … 2>&1 | head -1`: the progress stops, the study runs to its end;
    `neckopt channels … | head -1`: exit 141 (128 + SIGPIPE), no traceback."""
    study = variant(STUDIES / "hartmann3.yaml", tmp_path, strategy__iterations=3)
    p = subprocess.Popen(
        [sys.executable, "-m", "neckopt.cli", "run", str(study), "--output", str(tmp_path / "out")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stderr.readline().startswith("iteration 1:")
    p.stderr.close()
    out = p.stdout.read()
    assert p.wait(timeout=300) == 0 and "best: run" in out
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["iterations"] == 3
    p = subprocess.Popen(
        [sys.executable, "-m", "neckopt.cli", "channels", "headneck"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    p.stdout.close()
    err = p.stderr.read()
    assert p.wait(timeout=120) == 141 and "Traceback" not in err and "Exception" not in err, err


def test_a_study_whose_runs_all_fail_exits_1(tmp_path):
    """Without fail-fast, the extra rounds of points are tried before the study gives up."""
    study = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        name="all-fail",
        evaluator__options={"fail_rate": 1.0},
        execution={"fail_fast": 0},
    )
    r = run_cli("run", study, "--output", tmp_path / "out")
    assert r.returncode == 1, r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["best"] is None and s["failed"] == s["evaluations"] > 16
    assert "successful runs" in s["stop_reason"]


def test_the_first_runs_failing_alike_stop_the_study_with_their_message(tmp_path):
    """Fail fast: the first iteration's runs (the start point and 15 design points) all fail with
    one message, so the study stops there instead of spending the night on a typo."""
    study = variant(STUDIES / "hartmann3.yaml", tmp_path, name="all-fail", evaluator__options={"fail_rate": 1.0})
    r = run_cli("run", study, "--output", tmp_path / "out")
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert "the first 16 runs all failed with the same message" in r.stderr
    assert "InjectedFailure: injected failure (fail_rate 1.0)" in r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["evaluations"] == s["failed"] == 16 and s["state"] == "failed"
    assert "execution.fail_fast" in s["stop_reason"]


@pytest.mark.slow
def test_user_points_and_reuse_of_all_points_in_the_region(tmp_path):
    pd.DataFrame(
        {
            "x1": [0.1, 0.9, 0.5, 0.2, 0.8, 0.3, 0.7, 0.5, 0.1, 0.9],
            "x2": [0.1, 0.9, 0.5, 0.8, 0.2, 0.3, 0.7, 0.1, 0.9, 0.5],
            "x3": [0.5, 0.5, 0.1, 0.9, 0.3, 0.7, 0.2, 0.8, 0.4, 0.6],
        }
    ).to_csv(tmp_path / "pts.csv", index=False)
    study = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        name="h3-user",
        strategy__design="user",
        strategy__points_file=str(tmp_path / "pts.csv"),
        strategy__surface="linear",
        strategy__iterations=3,
        strategy__reuse_points="region",
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    runs = res.runs
    first = runs[(runs["iteration"] == 1) & (runs["role"] == "doe")]
    assert len(first) == 10 and first["x1"].tolist()[:2] == [0.1, 0.9]
    from neckopt.store import Store

    s = Store(tmp_path / "out", readonly=True)
    reused = [m for m in s.members() if m["role"] == "reused"]
    s.db.close()
    assert reused, "earlier points inside the region are part of later designs"


@pytest.mark.slow
def test_linear_srsm_does_not_stop_as_converged_at_a_point_worse_than_a_run_it_made(tmp_path):
    """Booth from the centre (f(0, 0) = 74): the first two linear fits both extrapolate to the
    corner (10, 10) (f = 1154), so design and objective change are 0 at iteration 2; that used to
    end the study at 11 runs with the start as its best."""
    study = tmp_path / "booth.yaml"
    study.write_text(
        "name: booth-linear\nseed: 0\nparameters:\n  x1: {lower: -10, upper: 10}\n"
        "  x2: {lower: -10, upper: 10}\n"
        "evaluator: {type: python, function: 'neckopt.examples.analytic:booth'}\n"
        "responses: {f: {scalar: f}}\nobjective: {terms: [{type: response, response: f}]}\n"
        "strategy: {type: srsm, iterations: 10, surface: linear}\n"
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    it = pd.read_csv(tmp_path / "out" / "iterations.csv")
    # "worse than run 1 (74)", the start point, or a run of iteration 3's design, run in the same round
    assert it.loc[1, "design_change"] == 0 and "the optimum (1154) is worse than run" in it.loc[1, "note"]
    assert it.loc[1, "note"].endswith("not converged")
    assert it["note"].str.contains("not converged").sum() < len(it)  # only where the tolerances were met
    assert res.summary["iterations"] == 10 and res.best.objective < 2.0  # minimum 0 at (1, 3)


def test_the_tolerances_count_only_when_the_optimum_is_as_good_as_the_best_run():
    from neckopt.strategy.context import Record
    from neckopt.strategy.surface import _behind
    from neckopt.study.spec import Tolerance

    tol = Tolerance()  # 1 % objective tolerance

    def rec(i, f, violation=0.0):
        return Record(i, 1, "doe", np.zeros(2), "ok", objective=f, violation=violation)

    best = rec(1, 1.0)
    assert _behind(rec(2, 1.005), best, tol) == ""  # within 1 % of the best run
    assert "worse than run 1" in _behind(rec(2, 1.2), best, tol)
    assert "worse than run 1" in _behind(rec(2, 0.9, violation=1e-4), best, tol)  # infeasible
    assert _behind(best, best, tol) == "" and _behind(rec(2, 0.5), None, tol) == ""


@pytest.mark.parametrize(
    "strategy",
    [
        "{type: srsm, surface: quadratic, iterations: 4}",
        "{type: sequential, surface: kriging, points: 6, iterations: 3}",
    ],
)
@pytest.mark.slow
def test_resume_with_retry_failed_reruns_only_the_failed_runs_and_ends_where_a_run_without_failures_ends(
    tmp_path, strategy
):
    """Runs failed while a flag file existed (a solver licence gone, a full disk); with the flag
    gone, --resume alone reuses the failures, --resume --retry-failed runs exactly them again and
    the study then follows the path of a run in which nothing failed (the Kriging fits, too,
    whose earlier points come in the order the study met them, not by run id)."""
    log, flag = tmp_path / "calls.log", tmp_path / "licence-lost"
    (tmp_path / "model_fn.py").write_text(
        "import pathlib\n"
        "def f(p):\n"
        f"    with open({str(log)!r}, 'a') as fh:\n"
        "        fh.write(f\"{p['x']!r} {p['y']!r}\\n\")\n"
        f"    if pathlib.Path({str(flag)!r}).exists() and p['x'] > 0.5:\n"
        "        raise RuntimeError('no licence')\n"
        "    return {'scalars': {'f': (p['x'] - 0.7) ** 2 + (p['y'] - 0.4) ** 2}}\n"
    )
    study = tmp_path / "s.yaml"
    study.write_text(
        "name: s\nseed: 3\nparameters:\n  x: {lower: 0, upper: 1, start: 0.5}\n"
        "  y: {lower: 0, upper: 1, start: 0.5}\n"
        "evaluator: {type: python, function: 'model_fn:f'}\nresponses:\n  f: {scalar: f}\n"
        "objective:\n  terms: [{type: response, response: f}]\n"
        f"strategy: {strategy}\nanalysis: {{plot_files: [], report: false}}\n"
    )
    reference = neckopt.run_study(study, output=tmp_path / "ref")
    log.unlink()
    flag.touch()
    out = tmp_path / "out"
    neckopt.run_study(study, output=out)
    failed = pd.read_csv(out / "runs.csv").query("status == 'failed'")
    assert len(failed) > 0
    flag.unlink()
    n_calls = len(log.read_text().splitlines())
    neckopt.run_study(study, output=out, resume=True)  # reuses the failures
    assert len(log.read_text().splitlines()) == n_calls
    r = run_cli("run", study, "--output", out, "--retry-failed")
    assert r.returncode == 2 and "add --resume" in r.stderr and "Traceback" not in r.stderr
    r = run_cli("run", study, "--output", out, "--resume", "--retry-failed")
    assert r.returncode == 0, r.stderr
    retried = int(r.stdout.split("retried ")[1].split()[0])
    assert 0 < retried <= len(failed) and f"retried {retried} failed runs: {retried} ok now" in r.stdout
    calls = log.read_text().splitlines()[n_calls:]
    point = [f"{x!r} {y!r}" for x, y in failed[["x", "y"]].itertuples(index=False)]
    # the failures the replay meets, each once, in the order it met them first (run ids); new points
    # of the path that leaves the old one from the first success may come between them
    again = [c for c in calls if c in point]
    assert len(again) == retried and again == [p for p in point if p in again]
    runs = pd.read_csv(out / "runs.csv")
    ok_before = {
        f"{x!r} {y!r}"
        for x, y in runs.query("status == 'ok' and run < @failed.run.max()")[["x", "y"]].itertuples(index=False)
    } - set(point)
    assert not ok_before & set(calls) and len(set(calls)) == len(calls)  # no ok run again, none twice
    summary, ref = (json.loads((d / "summary.json").read_text()) for d in (out, tmp_path / "ref"))
    assert {**summary["best"], "run": 0} == {**ref["best"], "run": 0} and summary["iterations"] == ref["iterations"]
    pd.testing.assert_frame_equal(
        *(pd.read_csv(d / "iterations.csv").drop(columns="verify_run") for d in (out, tmp_path / "ref"))
    )
    assert reference.best.objective < 1e-9


def test_one_process_running_studies_from_two_folders_uses_each_folders_module_and_sees_edits(tmp_path, monkeypatch):
    """A notebook: two studies whose function modules share a name, and an edit between runs of
    the same size within the same second as the first version (a ``.pyc`` written for that
    version passes Python's own check: mtime in seconds and size)."""
    monkeypatch.setattr(sys, "dont_write_bytecode", False)  # the .pyc as a user's Python writes it
    bodies = {
        "a": "def f(p):\n    return {'scalars': {'y': 1.0}}\n",
        "b": "def f(p):\n    return {'scalars': {'y': 2.0}}\n",
    }
    for d, body in bodies.items():
        (tmp_path / d).mkdir()
        (tmp_path / d / "model_fn.py").write_text(body)
        _python_study(tmp_path / d, points=3)
    got = {
        d: neckopt.run_study(tmp_path / d / "s.yaml", output=tmp_path / f"out-{d}").runs["y"].unique().tolist()
        for d in "ab"
    }
    assert got == {"a": [1.0], "b": [2.0]}
    first = (tmp_path / "a" / "model_fn.py").stat()
    assert Path(importlib.util.cache_from_source(str(tmp_path / "a" / "model_fn.py"))).exists()
    (tmp_path / "a" / "model_fn.py").write_text(bodies["a"].replace("1.0", "3.0"))  # same size, same second
    second = first.st_mtime_ns // 10**9 * 10**9 + (first.st_mtime_ns % 10**9 + 1) % 10**9
    os.utime(tmp_path / "a" / "model_fn.py", ns=(second, second))
    res = neckopt.run_study(tmp_path / "a" / "s.yaml", output=tmp_path / "out-a2")
    assert res.runs["y"].unique().tolist() == [3.0]
