"""CORA and ISO/TS 18571 as study objectives, per-run ratings and the rating table."""

import pandas as pd
import pytest

import neckopt
from conftest import QUICK_ASA, STUDIES, run_cli, variant
from neckopt.examples.oscillator import TRUTH

RANGES = {"k": 2500.0, "c": 45.0, "k3": 2.0e6}


@pytest.mark.slow
def test_cora_objective_on_the_twin_converges_to_the_truth_and_every_response_is_rated(tmp_path):
    study = variant(
        STUDIES / "twin-oscillator-cora.yaml",
        tmp_path,
        analysis__report=True,  # PNG plots only
        **QUICK_ASA,
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    # CORA's rating is flat near the truth (the best run rates above 0.99): with ASA's quick budget
    # the parameters land within 3.5 % of their ranges on an AMD EPYC (k3; 2.1 % under the
    # foreign-CPU settings; with the full budget 2 % on an Intel Xeon, 3.3 % on the EPYC): 5 %
    errs = {n: abs(res.best.parameters[n] - TRUTH[n]) / RANGES[n] for n in TRUTH}
    assert max(errs.values()) < 0.05, errs
    runs = pd.read_csv(tmp_path / "out" / "runs.csv")
    for col in ("cora:disp", "cora:acc", "iso18571:disp", "iso18571:acc", "cora:mean", "iso18571:mean"):
        assert runs.loc[runs["status"] == "ok", col].between(0, 1).all(), col
    best = runs.set_index("run").loc[res.best.run]
    assert best["cora:mean"] > 0.99
    html = (tmp_path / "out" / "report.html").read_text()
    assert "Ratings of the best run" in html and ">disp<" in html and ">acc<" in html
    r = run_cli("rate", tmp_path / "out")
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(tmp_path / "out" / "ratings.csv")
    assert list(table["run"]) == [res.best.run]
    assert {"cora:disp", "cora:acc", "iso18571:disp", "iso18571:acc"} <= set(table.columns)


@pytest.mark.slow
def test_iso18571_objective_runs_and_improves(tmp_path):
    study = variant(
        STUDIES / "twin-oscillator.yaml",
        tmp_path,
        name="twin-iso",
        strategy__iterations=3,
        **QUICK_ASA,
        objective={
            "terms": [{"type": "iso18571", "response": "disp", "target": "truth.disp", "options": {"rate": 1000.0}}]
        },
    )
    res = neckopt.run_study(study, output=tmp_path / "out")
    its = res.iterations
    assert its["computed_objective"].iloc[-1] < 0.5 * res.runs["objective"].iloc[0]
    r = run_cli("rate", tmp_path / "out", STUDIES.parent / "nonexistent")
    assert r.returncode == 2 and "no neckopt.db" in r.stderr
