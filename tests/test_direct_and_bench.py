"""The ``direct`` strategy (optuna samplers through ask/tell) and ``neckopt bench``."""

import json

import numpy as np
import optuna
import pandas as pd
import pytest

import neckopt
from conftest import STUDIES, kill_repeatedly, recorded_points, resume_matches_reference, run_cli, variant
from neckopt.examples.analytic import hartmann3_f
from neckopt.strategy.direct import make_sampler


def _direct(tmp_path, sampler, budget, batch, name="h3-direct", **extra):
    return variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        name=name,
        strategy={"type": "direct", "sampler": sampler, "budget": budget, "batch": batch},
        **extra,
    )


@pytest.mark.parametrize("sampler", ["tpe", "cmaes", "random", "qmc"])
def test_direct_strategy_evaluates_exactly_the_points_optuna_asks_for(tmp_path, sampler):
    """Second method: optuna's own ask/tell loop on the same function, with the sampler seeded the
    way the strategy seeds it, proposes the same sequence of points."""
    res = neckopt.run_study(_direct(tmp_path, sampler, 24, 4), output=tmp_path / "out")
    runs = res.runs.sort_values("run")
    seed = int(np.random.default_rng([1, 0, 2000]).integers(2**31))  # the study's seed is 1
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(sampler=make_sampler(sampler, seed, 4))
    dists = {n: optuna.distributions.FloatDistribution(0.0, 1.0) for n in ("x1", "x2", "x3")}
    study.enqueue_trial({"x1": 0.5, "x2": 0.5, "x3": 0.5})
    expected = []
    for _ in range(6):
        trials = [study.ask(dists) for _ in range(4)]
        for t in trials:
            x = [t.params[n] for n in ("x1", "x2", "x3")]
            expected.append(x)
            study.tell(t, float(hartmann3_f(np.array(x))))
    assert runs[["x1", "x2", "x3"]].to_numpy() == pytest.approx(np.array(expected), abs=1e-12)
    assert len(res.iterations) == 6 and res.best.objective == pytest.approx(study.best_value, abs=1e-12)


def test_direct_cmaes_reaches_the_hartmann3_minimum(tmp_path):
    res = neckopt.run_study(_direct(tmp_path, "cmaes", 200, 8), output=tmp_path / "out")
    assert res.best.objective < -3.86278 * 0.99


@pytest.mark.slow
def test_direct_strategy_needs_a_budget(tmp_path):
    study = variant(STUDIES / "hartmann3.yaml", tmp_path, name="nb", strategy={"type": "direct", "sampler": "tpe"})
    r = run_cli("run", study, "--output", tmp_path / "out")
    assert r.returncode == 2 and "budget" in r.stderr and "Traceback" not in r.stderr


def test_direct_strategy_gives_the_same_result_with_two_workers(tmp_path):
    one = neckopt.run_study(_direct(tmp_path, "tpe", 20, 4), output=tmp_path / "one")
    two = neckopt.run_study(_direct(tmp_path, "tpe", 20, 4), output=tmp_path / "two", jobs=2)
    assert one.runs[["x1", "x2", "x3", "objective"]].equals(two.runs[["x1", "x2", "x3", "objective"]])


@pytest.mark.slow
def test_direct_strategy_resumes_after_sigkill_without_running_a_point_twice(tmp_path):
    log, ref_log = tmp_path / "killed.log", tmp_path / "ref.log"
    (tmp_path / "ref").mkdir()
    ref = _direct(tmp_path / "ref", "tpe", 40, 4, name="h3-dk", evaluator__options={"delay": 0.05, "log": str(ref_log)})
    study = _direct(tmp_path, "tpe", 40, 4, name="h3-dk", evaluator__options={"delay": 0.05, "log": str(log)})
    neckopt.run_study(ref, output=tmp_path / "ref-out")
    reference = json.loads((tmp_path / "ref-out" / "summary.json").read_text())
    out = tmp_path / "out"
    in_flight = kill_repeatedly(study, out, log, (7, 12))
    assert 0 < len(recorded_points(out)) < reference["evaluations"]
    resume_matches_reference(study, out, log, reference, in_flight)


@pytest.mark.slow
def test_bench_compares_methods_on_the_same_budget_and_scores_noise_free(tmp_path):
    r = run_cli(
        "bench",
        STUDIES / "hartmann3.yaml",
        "--budget",
        33,
        "--seeds",
        2,
        "--noise",
        0.05,
        "--against",
        "optuna-tpe,scipy-dual-annealing,bayes-opt-sdr",
        "--output",
        tmp_path / "b",
    )
    assert r.returncode == 0, r.stderr
    summary = pd.read_csv(tmp_path / "b" / "bench.csv")
    runs = pd.read_csv(tmp_path / "b" / "bench_runs.csv")
    assert list(summary["method"]) == ["neckopt", "optuna-tpe", "scipy-dual-annealing", "bayes-opt-sdr"]
    assert {"evals_to_1pct", "evals_to_10pct", "rounds", "evaluator_s", "overhead_s"} <= set(summary.columns)
    assert (runs["evaluations"] <= 33).all()
    # SRSM: 2 iterations of 16 runs + the start point, in 3 rounds (the start point with the first
    # design, the first verification with the second design, the last verification alone); one
    # fewer when the last verification point is one already run
    srsm = runs[runs["method"] == "neckopt"]
    assert srsm["evaluations"].between(31, 33).all() and srsm["rounds"].between(2, 3).all()
    assert (runs.loc[runs["method"] == "optuna-tpe", "rounds"] == 3).all()  # batches of 16
    da = runs[runs["method"] == "scipy-dual-annealing"]
    assert (da["rounds"] == da["evaluations"]).all()  # one run at a time
    # the score is the noise-free function at the point each method returned
    for _, row in runs.iterrows():
        assert row["best"] == pytest.approx(hartmann3_f(row[["x1", "x2", "x3"]].to_numpy(float)), abs=1e-9)
    # and the noise was seen: the stored objectives differ from the function by the noise term
    import sqlite3

    db = sqlite3.connect(tmp_path / "b" / "optuna-tpe" / "seed-0" / "neckopt.db")
    rows = db.execute("SELECT params, objective FROM runs").fetchall()
    diffs = [obj - hartmann3_f(np.array(list(json.loads(p).values()))) for p, obj in rows]
    assert 0.02 < np.std(diffs) < 0.1
    html = (tmp_path / "b" / "report.html").read_text()
    assert html.count("data:image/png;base64") == 2 and "-3.86278" in html


def test_bench_rejects_an_unknown_method(tmp_path):
    r = run_cli("bench", STUDIES / "hartmann3.yaml", "--against", "optuna-tpe,nevergrad", "--output", tmp_path / "b")
    assert r.returncode == 2 and "nevergrad" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_bench_noise_and_evaluator_time_reach_worker_processes(tmp_path, caplog):
    """The workers rebuilt the evaluator from the study file, so the noise and the evaluator
    timer were lost on ``workers: processes``, Dask and Slurm; and a budget the strategy's
    iterations cannot fill was cut without a word."""
    import sqlite3

    from neckopt.bench import bench

    study = variant(
        STUDIES / "hartmann3.yaml",
        tmp_path,
        name="h3-procs",
        execution={"workers": "processes", "jobs": 2},
        strategy__asa={"limit_acceptances": 200},
    )
    with caplog.at_level("WARNING", logger="neckopt"):
        res = bench(study, budget=30, seeds=1, against=("random",), noise=0.05, output=tmp_path / "b")
    assert "1 iterations use 17 of the budget of 30 evaluations" in caplog.text
    assert (res.runs["evaluator_s"] > 0).all()
    for method in ("neckopt", "random"):
        db = sqlite3.connect(tmp_path / "b" / method / "seed-0" / "neckopt.db")
        rows = db.execute("SELECT params, objective FROM runs WHERE status = 'ok'").fetchall()
        diffs = [obj - hartmann3_f(np.array(list(json.loads(p).values()))) for p, obj in rows]
        assert np.std(diffs) > 0.01, method  # the noise was added in the workers
